"""What the executor records of a run, and the interface it records through.

The executor reports every step of a run to a `Recorder`, one typed record at a time:
each input it was fed (`InputRecord`, so that a run can be replayed from its inputs), the
start of each kit, each plan with what triggered it, each executed pick with its actual
times, a note of what it did (`ExecutorNote`, one class per `ExecutorEvent`, each with its
own fields) and the end of each kit. The run store implements the interface to write a
run as it happens; `MemoryRecorder` keeps a run in memory for studies and tests, and can
replay it into another recorder later.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import ClassVar, Protocol

from cokitting.execution.events import Event
from cokitting.model import Agent, Instance, Schedule


class Cause(StrEnum):
    """Why a plan was made (thesis 4.4)."""

    KIT_START = "kit_start"  # the first schedule of a kit, F = 1
    BOX_CHANGE_DONE = "box_change_done"  # the human ended the box change
    HUMAN_DONE = "human_done"  # the human ended a pick
    ROBOT_BLOCKED = "robot_blocked"  # the robot's next pick would cross the late human
    ROBOT_UNAVAILABLE = "robot_unavailable"  # the robot cannot be reached: plan without it
    ROBOT_AVAILABLE = "robot_available"  # the robot is back: plan with it again
    ROBOT_PICK_LOST = "robot_pick_lost"  # the robot's pick did not reach the box
    WORKER_CHOICE = "worker_choice"  # the worker gave a pick to the robot, or took one


class ExecutorEvent(StrEnum):
    """What the executor notes it did, as the run store names it."""

    KIT_STARTED = "kit_started"
    BOX_CHANGE_DONE = "box_change_done"
    HUMAN_PICK_DONE = "human_pick_done"
    ROBOT_PICK_DONE = "robot_pick_done"
    TIMER = "timer"
    REPLAN = "replan"
    FALLBACK = "fallback"
    KIT_DONE = "kit_done"


@dataclass(frozen=True)
class InputRecord:
    """An event the executor was fed, as it was fed; ``kit`` is the kit it concerns.

    Replaying a run's inputs in order, with its recorded plans, brings a new executor to
    the same state (`cell.resume`). Of the robot's position reports only the last one before
    each other input is recorded: a position changes nothing until the executor decides,
    and it decides only on another input.
    """

    kit: int
    event: Event

    @property
    def time(self) -> float:
        return self.event.time


@dataclass(frozen=True)
class KitStart:
    """A kit begins: the human starts changing the box at ``time``."""

    kit: int
    objects: tuple[str, ...]
    time: float


@dataclass(frozen=True)
class PlanRecord:
    """One plan: the instance given to the planner at ``time``, and the schedule it returned.

    ``fallback`` is true when the planner returned no plan and the human-only plan was used.
    The schedule's times are relative to ``time``.
    """

    kit: int
    number: int  # 0 for the kit's first plan, then 1, 2, ... for its re-plans
    time: float
    cause: Cause
    instance: Instance
    schedule: Schedule
    fallback: bool = False


@dataclass(frozen=True)
class ExecutedPick:
    """A pick as it happened, on the run's clock."""

    kit: int
    object: str
    agent: Agent
    start: float
    end: float
    x: float
    strain: float  # the object's s_i; it loads the worker only when the human picks it
    nominal_duration: float


@dataclass(frozen=True)
class KitStartedNote:
    kind: ClassVar[ExecutorEvent] = ExecutorEvent.KIT_STARTED
    time: float
    kit: int
    objects: tuple[str, ...]


@dataclass(frozen=True)
class BoxChangeDoneNote:
    kind: ClassVar[ExecutorEvent] = ExecutorEvent.BOX_CHANGE_DONE
    time: float
    kit: int


@dataclass(frozen=True)
class PickDoneNote:
    """A pick ended; its kind says by whom."""

    kinds: ClassVar[tuple[ExecutorEvent, ...]] = (
        ExecutorEvent.HUMAN_PICK_DONE,
        ExecutorEvent.ROBOT_PICK_DONE,
    )
    time: float
    kit: int
    agent: Agent
    object: str

    @property
    def kind(self) -> ExecutorEvent:
        if self.agent == Agent.HUMAN:
            return ExecutorEvent.HUMAN_PICK_DONE
        return ExecutorEvent.ROBOT_PICK_DONE


@dataclass(frozen=True)
class TimerNote:
    """The executor looked again at a time it had asked for (a human late over a pick)."""

    kind: ClassVar[ExecutorEvent] = ExecutorEvent.TIMER
    time: float
    kit: int


@dataclass(frozen=True)
class ReplanNote:
    kind: ClassVar[ExecutorEvent] = ExecutorEvent.REPLAN
    time: float
    kit: int
    cause: Cause


@dataclass(frozen=True)
class FallbackNote:
    """The planner's answer could not be followed (``reason``): the human-only plan is."""

    kind: ClassVar[ExecutorEvent] = ExecutorEvent.FALLBACK
    time: float
    kit: int
    reason: str


@dataclass(frozen=True)
class KitDoneNote:
    kind: ClassVar[ExecutorEvent] = ExecutorEvent.KIT_DONE
    time: float
    kit: int


ExecutorNote = (
    KitStartedNote
    | BoxChangeDoneNote
    | PickDoneNote
    | TimerNote
    | ReplanNote
    | FallbackNote
    | KitDoneNote
)


@dataclass(frozen=True)
class KitRecord:
    """A finished kit: its box change start, its last pick's end, its picks and first bounds."""

    kit: int
    objects: tuple[str, ...]
    start: float
    end: float
    box_change_end: float
    picks: tuple[ExecutedPick, ...]
    alpha: float
    t_max: float  # T_max of the kit's first schedule
    s_max: float  # S_max of the kit's first schedule
    plans: int

    @property
    def duration(self) -> float:
        return self.end - self.start


Record = InputRecord | KitStart | PlanRecord | ExecutedPick | ExecutorNote | KitRecord


class Recorder(Protocol):
    """Where the executor reports a run; each call is one thing that has just happened."""

    def record(self, record: Record, /) -> None: ...


class RecordsView:
    """The kits, plans, picks and inputs among a run's records, in the order they came."""

    records: Sequence[Record]

    @property
    def kits(self) -> list[KitRecord]:
        return [r for r in self.records if isinstance(r, KitRecord)]

    @property
    def plans(self) -> list[PlanRecord]:
        return [r for r in self.records if isinstance(r, PlanRecord)]

    @property
    def picks(self) -> list[ExecutedPick]:
        return [r for r in self.records if isinstance(r, ExecutedPick)]

    @property
    def inputs(self) -> list[InputRecord]:
        return [r for r in self.records if isinstance(r, InputRecord)]

    @property
    def notes(self) -> list[ExecutorNote]:
        return [r for r in self.records if isinstance(r, ExecutorNote)]


@dataclass
class MemoryRecorder(RecordsView):
    """Keeps every record in the order it came, to read back or replay into another recorder."""

    records: list[Record] = field(default_factory=list)

    def record(self, record: Record, /) -> None:
        self.records.append(record)


def replay(records: Iterable[Record], recorder: Recorder) -> None:
    """Send recorded items to ``recorder`` in their original order."""
    for record in records:
        recorder.record(record)


@dataclass
class Fanout:
    """One recorder that forwards every record to several."""

    recorders: tuple[Recorder, ...]

    def record(self, record: Record, /) -> None:
        for recorder in self.recorders:
            recorder.record(record)
