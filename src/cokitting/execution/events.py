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
    ROBOT_STARTED = "robot_started"
    ROBOT_PICK_LOST = "robot_pick_lost"
    ROBOT_UNAVAILABLE = "robot_unavailable"
    ROBOT_AVAILABLE = "robot_available"
    WORKER_CHOSE = "worker_chose"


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


@dataclass(frozen=True)
class RobotStarted:
    """The robot's controller took the pick under way: the pick starts now (the live cell;
    without it a pick starts when it is decided, as in the simulator)."""

    kind: ClassVar[EventKind] = EventKind.ROBOT_STARTED
    time: float


@dataclass(frozen=True)
class RobotPickLost:
    """The robot's pick under way did not put its object in the box (its controller
    restarted mid-pick, and the supervisor says so): the object is to be picked again."""

    kind: ClassVar[EventKind] = EventKind.ROBOT_PICK_LOST
    time: float


@dataclass(frozen=True)
class RobotUnavailable:
    """The robot cannot be reached: plan the rest without it (a pick it was given and never
    took goes back to be planned)."""

    kind: ClassVar[EventKind] = EventKind.ROBOT_UNAVAILABLE
    time: float


@dataclass(frozen=True)
class RobotAvailable:
    """The robot can be reached again: plan the rest with it."""

    kind: ClassVar[EventKind] = EventKind.ROBOT_AVAILABLE
    time: float


@dataclass(frozen=True)
class WorkerChose:
    """The worker's say: ``object`` is to be picked by ``agent`` (pinned for the kit's
    plans from now on); the worker's pick shown, or the robot's pick not started, is given
    up for it."""

    kind: ClassVar[EventKind] = EventKind.WORKER_CHOSE
    time: float
    object: str
    agent: Agent


Event = (
    KitStarted
    | HumanDone
    | RobotDone
    | RobotMoved
    | TimerFired
    | RobotStarted
    | RobotPickLost
    | RobotUnavailable
    | RobotAvailable
    | WorkerChose
)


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
