"""CoKitting: human-robot collaborative kitting.

The scheduling API in four names: build an `Instance`, `solve` it into a `Schedule`,
`check` the schedule, draw it with `cokitting.plots.gantt`.
"""

from cokitting.model import (
    Agent,
    Instance,
    InstanceError,
    KitObject,
    Pick,
    Schedule,
    Status,
    parse_instance,
    parse_schedule,
)
from cokitting.scheduling import Check, SolverName, check, human_only_plan, solve

__version__ = "0.1.0"

__all__ = [
    "Agent",
    "Check",
    "Instance",
    "InstanceError",
    "KitObject",
    "Pick",
    "Schedule",
    "SolverName",
    "Status",
    "check",
    "human_only_plan",
    "parse_instance",
    "parse_schedule",
    "solve",
]
