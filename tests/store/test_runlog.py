"""The typed run log: every kind has its class, every entry round-trips through the store
with its fields, and every entry has its words."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, get_args

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cokitting.execution import (
    BoxChangeDoneNote,
    Cause,
    Event,
    EventKind,
    ExecutorEvent,
    ExecutorNote,
    FallbackNote,
    HumanDone,
    InputRecord,
    KitDoneNote,
    KitStarted,
    KitStartedNote,
    Mode,
    PickDoneNote,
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
from cokitting.store import (
    BoxHoldNote,
    CellEvent,
    CellNote,
    CoordinatorResumedNote,
    CoordinatorStartedNote,
    CoordinatorStoppedNote,
    FaultNote,
    InterlockHoldNote,
    LinkDownNote,
    LinkUpNote,
    PressIgnoredNote,
    PressResult,
    PressSource,
    RobotDeclinedNote,
    RobotHoldingNote,
    RobotJobNote,
    RobotPickResolvedNote,
    RobotPickUnknownNote,
    RobotRenumberedNote,
    RobotUnexpectedNote,
    RunConfig,
    RunKind,
    RunStore,
    describe,
)
from cokitting.store.codec import EntrySource, UnknownEntryError, entry_of, fields_of, kind_of

EXAMPLES: list[Any] = [
    KitStartedNote(0.5, 0, ("1", "12", "bin-7")),
    BoxChangeDoneNote(10.25, 0),
    PickDoneNote(14.0, 0, Agent.HUMAN, "12"),
    PickDoneNote(15.5, 0, Agent.ROBOT, "bin-7"),
    TimerNote(16.0, 0),
    ReplanNote(14.0, 0, Cause.HUMAN_DONE),
    FallbackNote(0.5, 0, "the planner returned no_solution"),
    KitDoneNote(20.0, 0),
    CoordinatorStartedNote(0.01, 0, run=7),
    CoordinatorResumedNote(30.0, 1, picks=9),
    CoordinatorStoppedNote(29.0, 1),
    CoordinatorStoppedNote(29.5, 1, signal="SIGTERM"),
    PressIgnoredNote(3.0, 0, PressSource.BUTTON, PressResult.TOO_SOON),
    RobotJobNote(0.6, 0, 3, "bin-7"),
    RobotRenumberedNote(0.7, 0, 42, "bin-7"),
    RobotUnexpectedNote(5.0, 0, 8, "3"),
    RobotDeclinedNote(5.5, 0, 9, "3", "NOT_READY"),
    LinkUpNote(0.4, 0, "cokit-robot-sim"),
    LinkDownNote(4.0, 0, "no answer for 2 s"),
    InterlockHoldNote(6.0, 0, "4", 1.5),
    FaultNote(7.0, 0, "the robot refused object 9: UNKNOWN_OBJECT"),
    FaultNote(7.5, 0, "the run store failed", "IntegrityError: UNIQUE constraint failed"),
    CoordinatorResumedNote(31.0, 1, picks=9, taken_from="cokit cell on h, pid 7"),
    BoxHoldNote(0.8, 0, "bin-7"),
    RobotHoldingNote(1.2, 0, 3, "bin-7"),
    RobotPickUnknownNote(8.0, 0, 4, "12", "the controller restarted mid-pick"),
    RobotPickResolvedNote(9.0, 0, 4, "12", placed=False),
    InputRecord(0, KitStarted(0.5)),
    InputRecord(0, HumanDone(10.25)),
    InputRecord(0, RobotDone(15.5)),
    InputRecord(0, RobotMoved(15.4, 0.83)),
    InputRecord(1, TimerFired(16.0)),
    InputRecord(1, RobotStarted(16.5)),
    InputRecord(1, RobotPickLost(17.0)),
    InputRecord(1, RobotUnavailable(18.0)),
    InputRecord(1, RobotAvailable(19.0)),
    InputRecord(1, WorkerChose(20.0, "12", Agent.ROBOT)),
    InputRecord(1, WorkerChose(21.0, "3", Agent.HUMAN)),
]


def test_every_kind_has_its_class_and_an_example() -> None:
    notes = {type(e) for e in EXAMPLES if not isinstance(e, InputRecord)}
    assert notes == set(get_args(ExecutorNote)) | set(get_args(CellNote))
    inputs = {type(e.event) for e in EXAMPLES if isinstance(e, InputRecord)}
    assert inputs == set(get_args(Event))
    kinds = {e.kind for e in EXAMPLES if not isinstance(e, InputRecord)}
    assert kinds == set(ExecutorEvent) | set(CellEvent)
    assert {e.event.kind for e in EXAMPLES if isinstance(e, InputRecord)} == set(EventKind)


@pytest.mark.parametrize("entry", EXAMPLES, ids=lambda e: type(e).__name__)
def test_every_entry_has_words(entry: Any) -> None:
    words = describe(entry)
    assert words and "{" not in words and "None" not in words


def test_every_entry_round_trips_through_the_store(tmp_path: Path) -> None:
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        writer = store.begin(kind=RunKind.LIVE, mode=Mode.ONLINE, station="s", config=RunConfig())
        for entry in EXAMPLES:
            writer.record(entry)
        stored = store.load(writer.run_id)
    assert list(stored.notes) == [e for e in EXAMPLES if not isinstance(e, InputRecord)]
    assert list(stored.inputs) == [e for e in EXAMPLES if isinstance(e, InputRecord)]
    assert not stored.inputs_derived


def _entries() -> st.SearchStrategy[Any]:
    """Any note or input, with finite times and positions (the executor's are)."""
    finite = st.floats(min_value=-1e9, max_value=1e9, allow_nan=False)

    def build(cls: type[Any]) -> st.SearchStrategy[Any]:
        floats = {f.name: finite for f in dataclasses.fields(cls) if f.type == "float"}
        return st.builds(cls, **floats)

    notes = [build(cls) for cls in (*get_args(ExecutorNote), *get_args(CellNote))]
    inputs = [st.builds(InputRecord, st.integers(0, 10**6), build(cls)) for cls in get_args(Event)]
    return st.one_of(*notes, *inputs)


@settings(max_examples=200, deadline=None)
@given(entry=_entries())
def test_the_codec_gives_back_what_it_was_given(entry: Any) -> None:
    source = (
        EntrySource.INPUT
        if isinstance(entry, InputRecord)
        else EntrySource.EXECUTOR
        if isinstance(entry, get_args(ExecutorNote))
        else EntrySource.CELL
    )
    data = fields_of(entry)
    assert "time" not in data and "kit" not in data
    assert entry_of(source, kind_of(entry), entry.time, entry.kit, data) == entry


def test_a_row_of_a_kind_unknown_or_ill_formed_is_named() -> None:
    with pytest.raises(UnknownEntryError, match="'teleported' is unknown"):
        entry_of(EntrySource.CELL, "teleported", 1.0, 0, {})
    with pytest.raises(UnknownEntryError, match="robot_job"):
        entry_of(EntrySource.CELL, "robot_job", 1.0, 0, {"job": "three", "object": "9"})
