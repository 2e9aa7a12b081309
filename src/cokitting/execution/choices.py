"""The executor's choices that commands offer as options: how a run plans, what a re-plan
assumes of the human, what plans assume of durations.

Plain enums with no imports of their own, so that a command's options (and its ``--help``)
can name them without importing the executor, numpy or the scheduler.
"""

from __future__ import annotations

from enum import StrEnum


class Mode(StrEnum):
    """How a run plans: the human alone, one plan per kit, or a re-plan at every event."""

    HUMAN = "human"
    OFFLINE = "offline"
    ONLINE = "online"


class HumanRemaining(StrEnum):
    """The human's remaining time assumed at a robot-triggered re-plan."""

    ZERO = "zero"  # the thesis's assumption
    EXPECTED = "expected"  # E[D - e | D > e] of the human's duration distribution


class PlanDurations(StrEnum):
    """What the plans assume of each pick's duration."""

    NOMINAL = "nominal"  # the station's D^h and D^r
    LEARNED = "learned"  # learned from the worker's recorded picks (cokitting.learning)
