"""The run log: every kind of entry a stored run keeps, typed, and the one wording of each.

A run's log is the executor's records (`execution.Record`: its inputs, plans, picks, kits
and notes) and, for a live run, the cell's notes: what the coordinator did besides feeding
the executor (`CellNote`, one class per `CellEvent`, each with its own fields). Every entry
is stored as its kind's text and its fields as JSON; `describe` words an entry for people
(the supervisor's event list, the run report) and nothing ever reads that wording back.

To add a kind of note: a `CellEvent` (or `ExecutorEvent`) member, a frozen dataclass with
``kind`` and its fields, a place in the `CellNote` (or `ExecutorNote`) union, and a case in
`describe`; the store needs no change.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import ClassVar

from cokitting.execution import (
    BoxChangeDoneNote,
    ExecutedPick,
    ExecutorNote,
    FallbackNote,
    HumanDone,
    InputRecord,
    KitDoneNote,
    KitRecord,
    KitStart,
    KitStarted,
    KitStartedNote,
    PickDoneNote,
    PlanRecord,
    Record,
    ReplanNote,
    RobotAvailable,
    RobotDone,
    RobotMoved,
    RobotPickLost,
    RobotStarted,
    RobotUnavailable,
    TimerFired,
    TimerNote,
    WorkerChose,
)
from cokitting.model import Agent


class CellEvent(StrEnum):
    """What the live cell's coordinator notes it did, as the run store names it."""

    COORDINATOR_STARTED = "coordinator_started"
    COORDINATOR_RESUMED = "coordinator_resumed"
    COORDINATOR_STOPPED = "coordinator_stopped"
    PRESS_IGNORED = "press_ignored"
    ROBOT_JOB = "robot_job"
    ROBOT_RENUMBERED = "robot_renumbered"
    ROBOT_UNEXPECTED = "robot_unexpected"
    ROBOT_DECLINED = "robot_declined"
    LINK_UP = "link_up"
    LINK_DOWN = "link_down"
    INTERLOCK_HOLD = "interlock_hold"
    BOX_HOLD = "box_hold"
    ROBOT_HOLDING = "robot_holding"
    ROBOT_PICK_UNKNOWN = "robot_pick_unknown"
    ROBOT_PICK_RESOLVED = "robot_pick_resolved"
    FAULT = "fault"


class PressSource(StrEnum):
    """Where the worker pressed "done"."""

    SCREEN = "screen"
    BUTTON = "button"  # the button wired to the robot controller


class PressResult(StrEnum):
    ACCEPTED = "accepted"
    NOTHING_TO_CONFIRM = "nothing_to_confirm"
    ALREADY_CONFIRMED = "already_confirmed"
    TOO_SOON = "too_soon"  # a second press right after the instruction appeared


@dataclass(frozen=True)
class CoordinatorStartedNote:
    kind: ClassVar[CellEvent] = CellEvent.COORDINATOR_STARTED
    time: float
    kit: int
    run: int


@dataclass(frozen=True)
class CoordinatorResumedNote:
    """The run resumed; ``taken_from``: the coordinator whose lease had run out, if any."""

    kind: ClassVar[CellEvent] = CellEvent.COORDINATOR_RESUMED
    time: float
    kit: int
    picks: int  # the recorded picks kept
    taken_from: str = ""


@dataclass(frozen=True)
class CoordinatorStoppedNote:
    """The coordinator stopped with the run unfinished: it can be resumed. ``signal`` names
    the signal that stopped it (SIGINT, SIGTERM), if one did."""

    kind: ClassVar[CellEvent] = CellEvent.COORDINATOR_STOPPED
    time: float
    kit: int
    signal: str = ""


@dataclass(frozen=True)
class PressIgnoredNote:
    kind: ClassVar[CellEvent] = CellEvent.PRESS_IGNORED
    time: float
    kit: int
    source: PressSource
    result: PressResult


@dataclass(frozen=True)
class RobotJobNote:
    """The robot's pick of ``object`` goes out as job ``job`` (noted before it is sent)."""

    kind: ClassVar[CellEvent] = CellEvent.ROBOT_JOB
    time: float
    kit: int
    job: int
    object: str


@dataclass(frozen=True)
class RobotRenumberedNote:
    """The pick of ``object`` went out as another job than noted: ``job``."""

    kind: ClassVar[CellEvent] = CellEvent.ROBOT_RENUMBERED
    time: float
    kit: int
    job: int
    object: str


@dataclass(frozen=True)
class RobotUnexpectedNote:
    """The robot reported job ``job`` done, which is not the pick under way."""

    kind: ClassVar[CellEvent] = CellEvent.ROBOT_UNEXPECTED
    time: float
    kit: int
    job: int
    object: str


@dataclass(frozen=True)
class RobotDeclinedNote:
    """The controller refused the robot's pick for now (``reason``: BUSY, NOT_READY), and
    is asked again; noted on the first refusal of a pick and when its reason changes."""

    kind: ClassVar[CellEvent] = CellEvent.ROBOT_DECLINED
    time: float
    kit: int
    job: int
    object: str
    reason: str


@dataclass(frozen=True)
class LinkUpNote:
    kind: ClassVar[CellEvent] = CellEvent.LINK_UP
    time: float
    kit: int
    controller: str


@dataclass(frozen=True)
class LinkDownNote:
    kind: ClassVar[CellEvent] = CellEvent.LINK_DOWN
    time: float
    kit: int
    reason: str


@dataclass(frozen=True)
class InterlockHoldNote:
    """The robot's pick of ``object`` is held back: it would cross the worker at
    ``worker_x``."""

    kind: ClassVar[CellEvent] = CellEvent.INTERLOCK_HOLD
    time: float
    kit: int
    object: str
    worker_x: float


@dataclass(frozen=True)
class BoxHoldNote:
    """The robot's pick of ``object`` is held back until the box is changed: its controller
    cannot wait above the box (protocol version 1)."""

    kind: ClassVar[CellEvent] = CellEvent.BOX_HOLD
    time: float
    kit: int
    object: str


@dataclass(frozen=True)
class RobotHoldingNote:
    """The robot waits above the box with ``object`` until the box is changed."""

    kind: ClassVar[CellEvent] = CellEvent.ROBOT_HOLDING
    time: float
    kit: int
    job: int
    object: str


@dataclass(frozen=True)
class RobotPickUnknownNote:
    """Whether the robot's pick of ``object`` (job ``job``) reached the box cannot be known
    (``reason``): the supervisor is to say."""

    kind: ClassVar[CellEvent] = CellEvent.ROBOT_PICK_UNKNOWN
    time: float
    kit: int
    job: int
    object: str
    reason: str


@dataclass(frozen=True)
class RobotPickResolvedNote:
    """The supervisor said whether the robot's pick of ``object`` is in the box."""

    kind: ClassVar[CellEvent] = CellEvent.ROBOT_PICK_RESOLVED
    time: float
    kit: int
    job: int
    object: str
    placed: bool


@dataclass(frozen=True)
class FaultNote:
    """The run stopped: ``reason`` in plain words (the worker's screen), ``detail`` the
    error behind it, if any (the log and the supervisor)."""

    kind: ClassVar[CellEvent] = CellEvent.FAULT
    time: float
    kit: int
    reason: str
    detail: str = ""


CellNote = (
    CoordinatorStartedNote
    | CoordinatorResumedNote
    | CoordinatorStoppedNote
    | PressIgnoredNote
    | RobotJobNote
    | RobotRenumberedNote
    | RobotUnexpectedNote
    | RobotDeclinedNote
    | LinkUpNote
    | LinkDownNote
    | InterlockHoldNote
    | BoxHoldNote
    | RobotHoldingNote
    | RobotPickUnknownNote
    | RobotPickResolvedNote
    | FaultNote
)
#: A note of either: what the run's log lists as its events.
Note = ExecutorNote | CellNote
#: Anything a stored run's log holds.
LogEntry = Record | CellNote

_PRESS_RESULTS = {
    PressResult.ACCEPTED: "accepted",
    PressResult.NOTHING_TO_CONFIRM: "nothing to confirm",
    PressResult.ALREADY_CONFIRMED: "already confirmed",
    PressResult.TOO_SOON: "too soon after the instruction appeared",
}
_WHO = {Agent.HUMAN: "worker", Agent.ROBOT: "robot"}
#: What a controller's refusal of a pick for now means (docs/robot-protocol.md).
_REFUSALS = {"BUSY": "a pick is under way", "NOT_READY": "drives off, emergency stop or hold"}


def describe(entry: LogEntry) -> str:
    """The entry in words, for people; kits are counted from 1."""
    match entry:
        case PlanRecord(schedule=schedule, fallback=fallback):
            text = (
                f"kit {entry.kit + 1} plan {entry.number} ({entry.cause.value}): "
                f"{schedule.status.value}, {1000 * schedule.solve_seconds:.0f} ms"
            )
            return text + (", replaced by the human alone" if fallback else "")
        case KitStartedNote(kit=kit, objects=objects):
            return f"kit {kit + 1} started: {' '.join(objects)}"
        case BoxChangeDoneNote():
            return "worker changed the box"
        case PickDoneNote(agent=agent, object=object_id):
            return f"{_WHO[agent]} picked {object_id}"
        case TimerNote():
            return "looked again at the worker's planned end"
        case ReplanNote(cause=cause):
            return f"re-plan ({cause.value})"
        case FallbackNote(reason=reason):
            return f"the plan cannot be followed: {reason}"
        case KitDoneNote(kit=kit):
            return f"kit {kit + 1} done"
        case CoordinatorStartedNote(run=run):
            return f"coordinator started run {run}"
        case CoordinatorResumedNote(picks=picks, taken_from=taken_from):
            taken = f", taken over from {taken_from}" if taken_from else ""
            return f"coordinator resumed the run: {picks} recorded picks kept{taken}"
        case CoordinatorStoppedNote(signal=signal):
            by = f" by {signal}" if signal else ""
            return f"coordinator stopped{by}: the run can be resumed"
        case PressIgnoredNote(source=source, result=result):
            return f"{source.value} press ignored: {_PRESS_RESULTS[result]}"
        case RobotJobNote(job=job, object=object_id):
            return f"robot sent to {object_id} (job {job})"
        case RobotRenumberedNote(job=job, object=object_id):
            return f"robot's pick of {object_id} renumbered {job}"
        case RobotUnexpectedNote(job=job, object=object_id):
            return f"robot reported job {job} ({object_id}) done: not the pick under way"
        case RobotDeclinedNote(job=job, object=object_id, reason=reason):
            meaning = _REFUSALS.get(reason, "")
            why = f"{reason} ({meaning})" if meaning else reason
            return (
                f"robot's controller refuses {object_id} (job {job}) for now: {why}; asking again"
            )
        case LinkUpNote(controller=controller):
            return f"robot link up: {controller}"
        case LinkDownNote(reason=reason):
            return f"robot link down: {reason}"
        case InterlockHoldNote(object=object_id, worker_x=x):
            return f"robot's pick of {object_id} held back: it would cross the worker's at {x:g} m"
        case BoxHoldNote(object=object_id):
            return (
                f"robot's pick of {object_id} held back until the box is changed "
                "(its controller cannot wait above the box)"
            )
        case RobotHoldingNote(object=object_id):
            return f"robot waits above the box with {object_id} until the box is changed"
        case RobotPickUnknownNote(job=job, object=object_id, reason=reason):
            return (
                f"robot's pick of {object_id} (job {job}) unknown: {reason}; "
                "the supervisor is to say whether it is in the box"
            )
        case RobotPickResolvedNote(object=object_id, placed=placed):
            return f"supervisor: {object_id} is {'' if placed else 'not '}in the box"
        case FaultNote(reason=reason, detail=detail):
            return f"fault: {reason}" + (f" ({detail})" if detail else "")
        case KitStart(kit=kit):
            return f"kit {kit + 1} begins"
        case ExecutedPick(agent=agent, object=object_id, start=start, end=end):
            return f"{_WHO[agent]} picked {object_id} from {start:.2f} s to {end:.2f} s"
        case KitRecord(kit=kit):
            return f"kit {kit + 1} finished in {entry.duration:.1f} s"
        case InputRecord(event=event):
            return f"fed: {what_happened(event)}"
    raise TypeError(f"not a run log entry: {entry!r}")


def what_happened(event: object) -> str:
    """An executor input in words, as the worker's screen and the report say it."""
    match event:
        case KitStarted():
            return "the kit starts"
        case HumanDone():
            return "the worker is done"
        case RobotDone():
            return "the robot is done"
        case RobotMoved(x=x):
            return f"the robot is at {x:g} m"
        case TimerFired():
            return "a timer ran out"
        case RobotStarted():
            return "the robot's controller took its pick"
        case RobotPickLost():
            return "the robot's pick did not reach the box"
        case RobotUnavailable():
            return "the robot is unavailable"
        case RobotAvailable():
            return "the robot is available again"
        case WorkerChose(object=object_id, agent=agent):
            if agent == Agent.ROBOT:
                return f"the worker gave {object_id} to the robot"
            return f"the worker took {object_id} from the robot"
    raise TypeError(f"not an executor input: {event!r}")
