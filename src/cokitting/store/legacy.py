"""The events of a run written before the typed run log (schema 1), read as typed entries.

Until schema 2 an event was a free-text kind and detail, and a run's inputs were not
recorded. The kinds and details that version wrote are known, and are translated here once,
when a row without a source is read; the executor's inputs are then derived from its notes,
as that version's resume did. Nothing written since goes through this module.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from cokitting.execution import (
    BoxChangeDoneNote,
    Cause,
    Event,
    ExecutedPick,
    FallbackNote,
    HumanDone,
    InputRecord,
    KitDoneNote,
    KitStarted,
    KitStartedNote,
    PickDoneNote,
    ReplanNote,
    RobotDone,
    TimerFired,
    TimerNote,
)
from cokitting.model import Agent
from cokitting.store.codec import UnknownEntryError
from cokitting.store.runlog import (
    CoordinatorResumedNote,
    CoordinatorStartedNote,
    CoordinatorStoppedNote,
    FaultNote,
    InterlockHoldNote,
    LinkDownNote,
    LinkUpNote,
    Note,
    PressIgnoredNote,
    PressResult,
    PressSource,
    RobotJobNote,
    RobotUnexpectedNote,
)

_UNEXPECTED = re.compile(r"done with job (\d+) \((.*)\)")
_HELD = re.compile(r"robot (.*) held: worker at (.*)")


def legacy_note(
    kind: str,
    detail: str,
    *,
    time: float,
    kit: int,
    objects: Mapping[int, Sequence[str]],
) -> Note:
    """The typed note of a schema-1 event; ``objects`` are the objects of its run's kits."""
    try:
        note = _note(kind, detail, time, kit)
    except (ValueError, KeyError) as exc:
        raise UnknownEntryError(f"event {kind!r} ({detail!r}) does not read: {exc}") from None
    if isinstance(note, KitStartedNote) and kit in objects:  # the kit's own list, not split
        return KitStartedNote(time, kit, tuple(objects[kit]))
    return note


def _note(kind: str, detail: str, time: float, kit: int) -> Note:
    match kind:
        case "kit_started":
            return KitStartedNote(time, kit, tuple(detail.split(",")))
        case "box_change_done":
            return BoxChangeDoneNote(time, kit)
        case "human_pick_done":
            return PickDoneNote(time, kit, Agent.HUMAN, detail)
        case "robot_pick_done":
            return PickDoneNote(time, kit, Agent.ROBOT, detail)
        case "timer":
            return TimerNote(time, kit)
        case "replan":
            return ReplanNote(time, kit, Cause(detail))
        case "fallback":
            return FallbackNote(time, kit, detail)
        case "kit_done":
            return KitDoneNote(time, kit)
        case "coordinator_started":  # "run N"
            return CoordinatorStartedNote(time, kit, int(detail.rsplit(maxsplit=1)[-1]))
        case "coordinator_resumed":  # "N recorded picks kept"
            return CoordinatorResumedNote(time, kit, int(detail.split(maxsplit=1)[0]))
        case "coordinator_stopped":
            return CoordinatorStoppedNote(time, kit)
        case "press_ignored":  # "screen: too_soon"
            source, result = detail.split(": ")
            return PressIgnoredNote(time, kit, PressSource(source), PressResult(result))
        case "robot_job":  # "JOB OBJECT", a pick sent or renumbered
            job, object_id = detail.split(" ", 1)
            return RobotJobNote(time, kit, int(job), object_id)
        case "robot_unexpected":
            job, object_id = _match(_UNEXPECTED, detail)
            return RobotUnexpectedNote(time, kit, int(job), object_id)
        case "link_up":
            return LinkUpNote(time, kit, detail)
        case "link_down":
            return LinkDownNote(time, kit, detail)
        case "interlock_hold":
            object_id, x = _match(_HELD, detail)
            return InterlockHoldNote(time, kit, object_id, float(x))
        case "fault":
            return FaultNote(time, kit, detail)
    raise ValueError("no such kind in schema 1")


def _match(pattern: re.Pattern[str], detail: str) -> tuple[str, ...]:
    found = pattern.fullmatch(detail)
    if found is None:
        raise ValueError(f"expected {pattern.pattern!r}")
    return found.groups()


def legacy_inputs(notes: Sequence[Note], picks: Sequence[ExecutedPick]) -> tuple[InputRecord, ...]:
    """The events a schema-1 run's executor was fed, in order, from the notes it made on
    each of them; a stored pick whose end was not noted (the coordinator stopped between
    the two writes) ends the list with its end."""
    inputs: list[InputRecord] = []
    noted = set()
    for note in notes:
        event: Event | None = None
        match note:
            case KitStartedNote():
                event = KitStarted(note.time)
            case BoxChangeDoneNote():
                event = HumanDone(note.time)
            case PickDoneNote(agent=agent):
                event = HumanDone(note.time) if agent == Agent.HUMAN else RobotDone(note.time)
                noted.add((note.kit, note.object))
            case TimerNote():
                event = TimerFired(note.time)
        if event is not None:
            inputs.append(InputRecord(note.kit, event))
    unnoted = sorted((p for p in picks if (p.kit, p.object) not in noted), key=lambda p: p.end)
    for pick in unnoted:
        end = HumanDone(pick.end) if pick.agent == Agent.HUMAN else RobotDone(pick.end)
        inputs.append(InputRecord(pick.kit, end))
    return tuple(inputs)
