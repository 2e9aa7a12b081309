"""What the executor is told (events) and what it answers (commands).

Every event and command carries its time on the run's clock, in seconds. The executor
never reads a clock: a driver (the simulator's event loop, or the live cell's wall-clock
loop) stamps the events it feeds in and carries out the commands it gets back.

Each event class names its `EventKind`: the text under which the run store keeps the
executor's inputs, so that a run can be replayed from them (a class may be renamed, its
kind may not).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import ClassVar

from cokitting.model import Agent


class EventKind(StrEnum):
    """What the executor was fed, as the run store names it."""

    KIT_STARTED = "kit_started"
    HUMAN_DONE = "human_done"
    ROBOT_DONE = "robot_done"
    ROBOT_MOVED = "robot_moved"
    TIMER_FIRED = "timer_fired"


@dataclass(frozen=True)
class KitStarted:
    """The next kit begins: the human starts changing the box."""

    kind: ClassVar[EventKind] = EventKind.KIT_STARTED
    time: float


@dataclass(frozen=True)
class HumanDone:
    """The human ended the task under way: a pick, or the box change."""

    kind: ClassVar[EventKind] = EventKind.HUMAN_DONE
    time: float


@dataclass(frozen=True)
class RobotDone:
    """The robot ended its pick under way."""

    kind: ClassVar[EventKind] = EventKind.ROBOT_DONE
    time: float


@dataclass(frozen=True)
class RobotMoved:
    """The robot reports where its flange is along the rack (the live cell's position feed)."""

    kind: ClassVar[EventKind] = EventKind.ROBOT_MOVED
    time: float
    x: float


@dataclass(frozen=True)
class TimerFired:
    """A timer the executor asked for (`SetTimer`) has run out."""

    kind: ClassVar[EventKind] = EventKind.TIMER_FIRED
    time: float


Event = KitStarted | HumanDone | RobotDone | RobotMoved | TimerFired


@dataclass(frozen=True)
class ChangeBox:
    """Tell the human to change the kit box."""

    time: float
    kit: int
    nominal_duration: float


@dataclass(frozen=True)
class StartPick:
    """Tell ``agent`` to pick ``object`` (at rack position ``x``) now."""

    time: float
    kit: int
    agent: Agent
    object: str
    x: float
    nominal_duration: float


@dataclass(frozen=True)
class SetTimer:
    """Feed a `TimerFired` back at ``at`` (the executor wants to look again then)."""

    time: float
    at: float


@dataclass(frozen=True)
class KitDone:
    """The kit's last pick has ended; ``last`` is true when it was the run's last kit."""

    time: float
    kit: int
    last: bool


Command = ChangeBox | StartPick | SetTimer | KitDone
