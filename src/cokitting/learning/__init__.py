"""Durations learned from recorded picks, per worker and object (thesis chapter 6).

`LearnedDurations` holds one worker's model and the robot's; it is fed executed picks (from
the run store, then from the run under way) and gives each object's planning duration and
the distribution of its duration for the expected remaining time. It imports only the
model's and the executor's types: no store, no I/O.
"""

from cokitting.learning.document import DocumentError, WorkerDocument, document, read_document
from cokitting.learning.durations import (
    HOUR,
    PLANNING_STEP,
    ROBOT_PRIOR,
    AgentDurations,
    LearnedDurations,
    ObjectEstimate,
    Prior,
    fit,
    starting_model,
)

__all__ = [
    "HOUR",
    "PLANNING_STEP",
    "ROBOT_PRIOR",
    "AgentDurations",
    "DocumentError",
    "LearnedDurations",
    "ObjectEstimate",
    "Prior",
    "WorkerDocument",
    "document",
    "fit",
    "read_document",
    "starting_model",
]
