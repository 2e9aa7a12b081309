"""The coordinator's state at one moment, frozen: what the screens and the chart are made of.

`Coordinator.snapshot` takes one; `views.worker_view`, `views.supervisor_view` and
`gantt.kit_so_far` are pure functions of it, so that what a screen shows can be tested (and
drawn) without a running cell.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum

from cokitting.cell.rack import RackLayout
from cokitting.execution import ExecutedPick, KitRecord, Mode, PlanRecord
from cokitting.model import Agent, KitObject


class RobotActivity(StrEnum):
    """What the robot is doing, as the screens say it."""

    OFFLINE = "offline"  # the link is down
    IDLE = "idle"
    PICKING = "picking"


@dataclass(frozen=True)
class HumanTask:
    """The worker's instruction on the screen: a pick, or (``object`` None) the box change.

    A press of "done" names its ``token``; ``shown_at`` is when it appeared (run clock).
    """

    token: int
    object: str | None
    x: float
    start: float
    shown_at: float
    nominal: float = 0.0  # the planned duration [s]


@dataclass(frozen=True)
class RobotTask:
    """The robot's pick under way; ``job`` is set once it is handed to the link,
    ``accepted`` once its controller took it (``start`` is then when it did)."""

    object: str
    x: float
    kit: int
    start: float
    nominal: float = 0.0
    job: int | None = None
    accepted: bool = False


@dataclass(frozen=True)
class RobotQuestion:
    """The robot's pick whose end the link cannot tell: the supervisor is to say whether
    its object is in the box (``required``: the robot forgot it; else offered while the
    robot has been offline for longer than the robot timeout)."""

    job: int
    object: str
    reason: str
    required: bool


@dataclass(frozen=True)
class LinkState:
    connected: bool
    activity: RobotActivity
    x: float | None  # the flange's last reported position
    problem: str  # why the link is not up ("" when it is)
    refused: int  # lines refused so far
    last_refused: tuple[str, ...]
    version: int = 0  # the protocol version spoken (0 while down)
    holding: bool = False  # the robot waits above the box
    declined: int = 0  # picks the controller refused for now (BUSY, NOT_READY), retries too
    declining: str = ""  # the pick it refuses now, and why ("" once taken)


@dataclass(frozen=True)
class LearnedObject:
    """One of the kit's objects as the plans see the worker: nominal against learned D^h."""

    object: str
    nominal: float
    learned: float
    picks: int  # the worker's picks of it the model rests on


@dataclass(frozen=True)
class LearnedWorker:
    """How far the worker is from nominal, as the learned durations have it so far."""

    worker: str
    picks: int
    speed: float  # mean duration / nominal over the objects (1.1: 10 % slower)
    drift_per_hour: float  # the relative change of every duration per hour of the shift
    objects: tuple[LearnedObject, ...]  # the kit's


@dataclass(frozen=True)
class CellSnapshot:
    """Everything the screens show, as of ``now`` (seconds on the run clock)."""

    version: int  # grows with every change the worker's screen is sent
    run: int | None  # None until the run is created (or resumed)
    station: str
    mode: Mode
    alpha: float
    rack: RackLayout
    kits: int  # in the run
    started: bool  # the executor runs (a run was begun or resumed)
    kit: int  # the kit under way (or the last one done); -1 before the first
    finished: bool  # every kit is done
    objects: tuple[KitObject, ...]  # the kit's
    plan: PlanRecord | None  # being followed
    next_human_pick: str | None  # the worker's next pick by that plan
    human: HumanTask | None
    robot: RobotTask | None
    held: bool  # the robot's pick is held back by the coordinator's last check
    done: Mapping[str, Agent]  # the kit's objects picked, and by whom
    fault: str  # why the run stopped ("" while it runs)
    link: LinkState
    kit_start: float
    now: float
    picks: tuple[ExecutedPick, ...]  # the kit's picks done
    finished_kits: tuple[KitRecord, ...]
    events: tuple[str, ...]  # the latest lines of the supervisor's event list
    learned: LearnedWorker | None = None  # None when the plans use nominal durations
    awaiting_start: bool = False  # the kit waits for the worker's START
    start_token: int | None = None  # what a press of START names
    box_change_end: float | None = None  # of the kit under way
    robot_available: bool = True  # the plans count on the robot
    question: RobotQuestion | None = None
    may_give: str | None = None  # the worker's pick the robot may take ("Robot, take it")
    may_take: str | None = None  # the robot's pick not started the worker may take
    owner: str = ""  # the coordinator driving the run (its lease)
    store_delayed: float = 0.0  # seconds the store has refused the run's writes (0: it takes them)
