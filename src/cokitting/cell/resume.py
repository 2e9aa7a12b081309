"""Resuming a live run from the run store after the coordinator stopped mid-kit.

The executor is deterministic: the same inputs and the same plans bring it to the same
state. The store holds both: every event the executor was fed (`InputRecord`, recorded
before the executor acts on it) and every plan it followed. So a new executor is fed the
recorded inputs again, at their recorded times, with a planner that returns the recorded
plans in order (and asks the real planner only for a plan the store lacks). Its records go
through `MissingOnly`, which writes to the store only what the store does not hold yet, so
no recorded pick is lost or written twice.

A run written before the inputs were recorded (schema 1) has its inputs derived from its
notes when it is read (`store.legacy`); the coordinator records them once before it
replays, so that from then on the run is like any other.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

from cokitting.execution import (
    ExecutedPick,
    InputRecord,
    KitRecord,
    KitStart,
    Planner,
    PlanRecord,
    Record,
    Recorder,
)
from cokitting.model import Instance, Schedule
from cokitting.store import Note, StoredRun

_Key = tuple[object, ...]


class ResumeError(RuntimeError):
    """A stored run that cannot be resumed: its records do not replay."""


@dataclass
class ReplayPlanner:
    """Hands out the recorded plans in order; once they run out, asks ``live``."""

    plans: Sequence[PlanRecord]
    live: Planner
    used: int = 0

    def __call__(self, instance: Instance, hint: Schedule | None) -> Schedule:
        if self.used >= len(self.plans):
            return self.live(instance, hint)
        record = self.plans[self.used]
        self.used += 1
        wanted = sorted(o.id for o in instance.objects)
        recorded = sorted(o.id for o in record.instance.objects)
        if wanted != recorded:
            raise ResumeError(
                f"kit {record.kit + 1}, plan {record.number}: the replay asks a plan for "
                f"{wanted}, the store holds one for {recorded}"
            )
        return record.schedule


@dataclass
class MissingOnly:
    """A recorder that passes on to ``target`` only the records the store does not hold."""

    target: Recorder
    stored: Counter[_Key] = field(default_factory=Counter)
    picks: set[tuple[int, str]] = field(default_factory=set)  # the stored picks not made yet

    @classmethod
    def over(cls, target: Recorder, stored: StoredRun) -> MissingOnly:
        """Pass on to ``target`` what ``stored`` lacks."""
        held: Sequence[Record | Note] = (
            *stored.inputs,
            *stored.kit_starts,
            *stored.plans,
            *stored.notes,
            *stored.kits,
        )
        picks = {(p.kit, p.object) for p in stored.picks}
        return cls(target, Counter(_key(record) for record in held), picks)

    def record(self, record: Record, /) -> None:
        if isinstance(record, ExecutedPick):
            key = (record.kit, record.object)
            if key in self.picks:
                self.picks.discard(key)
            else:
                self.target.record(record)
            return
        key_ = _key(record)
        if self.stored[key_] > 0:
            self.stored[key_] -= 1
        else:
            self.target.record(record)

    @property
    def unmatched_picks(self) -> set[tuple[int, str]]:
        """Stored picks the replay did not make again (a sign that it went astray)."""
        return set(self.picks)


def _key(record: Record | Note) -> _Key:
    """What makes a record the same as one in the store (times to the microsecond)."""
    match record:
        case KitStart(kit=kit) | KitRecord(kit=kit):
            return (type(record), kit)
        case PlanRecord(kit=kit, number=number):
            return (PlanRecord, kit, number)
        case InputRecord(kit=kit, event=event):
            return (InputRecord, kit, *_fields(event))
    return _fields(record)


def _fields(value: object) -> _Key:
    """A dataclass's type and fields, its time rounded to the microsecond."""
    return (
        type(value),
        *((name, round(v, 6) if name == "time" else v) for name, v in vars(value).items()),
    )
