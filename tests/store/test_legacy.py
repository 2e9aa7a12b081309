"""A store written by cokit before the typed run log (commit 299591e, schema 1): listed,
loaded, reported as it is, and its unfinished live run resumed.

``store-299591e.db`` was made with that commit's ``cokit simulate --kits 2`` (runs 1 and 2:
a human-only baseline and an online run) and a ``cokit cell --kits 2`` killed with SIGKILL
mid-kit (run 3: the box change and three picks confirmed, a stale press ignored, the robot
picking object 32 as job 2 while the worker was shown object 16).
"""

from __future__ import annotations

import asyncio
import hashlib
import shutil
from pathlib import Path

import pytest
from sqlalchemy import create_engine, inspect
from typer.testing import CliRunner

from cokitting.cell.clock import ManualTime
from cokitting.cell.coordinator import Coordinator
from cokitting.cell.link import FakeRobotLink
from cokitting.cell.setup import cell_setup
from cokitting.cli import app
from cokitting.execution import (
    FallbackNote,
    HumanDone,
    KitStarted,
    KitStartedNote,
    Mode,
    PickDoneNote,
    RobotDone,
    SolverPlanner,
    TimerNote,
    run_violations,
)
from cokitting.model import Agent
from cokitting.report import run_report, write_run_report
from cokitting.station import default_station
from cokitting.store import (
    SCHEMA_VERSION,
    CoordinatorResumedNote,
    CoordinatorStartedNote,
    CoordinatorStoppedNote,
    FaultNote,
    InterlockHoldNote,
    LinkDownNote,
    LinkUpNote,
    Note,
    OpenMode,
    PressIgnoredNote,
    PressResult,
    PressSource,
    RobotJobNote,
    RobotUnexpectedNote,
    RunKind,
    RunStatus,
    RunStore,
)
from cokitting.store.codec import UnknownEntryError
from cokitting.store.legacy import legacy_note

FIXTURE = Path(__file__).with_name("store-299591e.db")
LIVE_RUN = 3


@pytest.fixture
def old_store(tmp_path: Path) -> Path:
    """A copy of the old store (SQLite writes its journal beside the file it opens)."""
    path = tmp_path / "old.db"
    shutil.copyfile(FIXTURE, path)
    return path


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_an_old_store_is_listed_and_loaded_as_it_is(old_store: Path) -> None:
    before = digest(old_store)
    with RunStore(f"sqlite:///{old_store}", mode=OpenMode.READ) as store:
        assert store.version == 1
        runs = store.runs()
        stored = {run.id: store.load(run.id) for run in runs}
    assert digest(old_store) == before  # read, never upgraded
    assert [(r.id, r.kind, r.mode, r.status) for r in runs] == [
        (3, RunKind.LIVE, Mode.ONLINE, RunStatus.RUNNING),
        (2, RunKind.SIMULATION, Mode.ONLINE, RunStatus.FINISHED),
        (1, RunKind.SIMULATION, Mode.HUMAN, RunStatus.FINISHED),
    ]
    assert runs[1].baseline_id == 1 and runs[1].config.seed == 0
    assert runs[0].config.epoch is not None and len(runs[0].config.orders) == 2
    for run in (stored[1], stored[2]):
        assert len(run.kits) == 2 and run_violations(list(run.kits)) == []
        assert run.inputs_derived and run.inputs
        assert isinstance(run.notes[0], KitStartedNote)
        assert [type(i.event) for i in run.inputs].count(KitStarted) == 2
    live = stored[LIVE_RUN]
    assert live.notes[0] == CoordinatorStartedNote(live.notes[0].time, 0, run=LIVE_RUN)
    assert [(n.job, n.object) for n in live.notes if isinstance(n, RobotJobNote)] == [
        (1, "9"),
        (2, "32"),
    ]
    [ignored] = [n for n in live.notes if isinstance(n, PressIgnoredNote)]
    assert (ignored.source, ignored.result) == (PressSource.SCREEN, PressResult.ALREADY_CONFIRMED)
    assert any(isinstance(n, LinkUpNote) and n.controller == "cokit-robot-sim" for n in live.notes)
    done = [n for n in live.notes if isinstance(n, PickDoneNote)]
    assert [(n.agent, n.object) for n in done] == [
        (Agent.HUMAN, "1"),
        (Agent.HUMAN, "2"),
        (Agent.ROBOT, "9"),
        (Agent.HUMAN, "15"),
    ]
    events = [type(i.event) for i in live.inputs]
    assert events == [KitStarted, HumanDone, HumanDone, HumanDone, RobotDone, HumanDone]


@pytest.mark.slow
def test_an_old_store_is_reported(old_store: Path, tmp_path: Path) -> None:
    with RunStore(f"sqlite:///{old_store}", mode=OpenMode.READ) as store:
        page = write_run_report(store, 2, tmp_path / "run-2.html").read_text()
        live = run_report(store.load(LIVE_RUN))
    assert "no agent overlaps itself, no crossing" in page
    assert "<td class=text>run 1</td>" in page  # its baseline
    assert "0 of 1 started" in live and "No kit was finished" in live
    assert "<td>kit_done</td><td>kit 2 done</td>" in page  # its events, in words


def test_the_commands_list_and_report_an_old_store(old_store: Path, tmp_path: Path) -> None:
    url = f"sqlite:///{old_store}"
    before = digest(old_store)
    listed = CliRunner().invoke(app, ["runs", "--db", url, "--json"])
    assert listed.exit_code == 0, listed.stderr
    assert len(listed.stdout.splitlines()) == 3
    out = tmp_path / "live.html"
    reported = CliRunner().invoke(app, ["report", str(LIVE_RUN), "--db", url, "--out", str(out)])
    assert reported.exit_code == 0, reported.stderr
    assert "No kit was finished" in out.read_text()
    assert digest(old_store) == before


def test_the_old_live_run_resumes_where_it_stopped(old_store: Path) -> None:
    url = f"sqlite:///{old_store}"
    store = RunStore(url)  # to write: upgraded first
    assert store.version == SCHEMA_VERSION
    before = store.load(LIVE_RUN)
    assert before.inputs_derived
    setup = cell_setup(default_station(), Mode.ONLINE, kits=2, seed=0, press_guard=0.0)
    epoch = before.summary.config.epoch
    assert epoch is not None
    time = ManualTime(epoch + 20.0)
    link = FakeRobotLink()

    async def scenario() -> None:
        coordinator = Coordinator(
            setup, link, store, SolverPlanner("cpsat", 2.0), resume=LIVE_RUN, time_source=time
        )
        await coordinator.start()
        await coordinator.settled()
        try:
            snapshot = coordinator.snapshot()
            assert snapshot.human is not None and snapshot.human.object == "16"
            assert snapshot.robot is not None and snapshot.robot.object == "32"
            assert link.adopted == [(2, "32")] and link.sent == []  # taken over, not sent
            while not coordinator.finished.is_set():
                await coordinator.settled()
                if link.pending is not None:  # the robot ends its pick at once
                    if link.pending[1] != "32":
                        link.accept()
                    link.finish()
                    await coordinator.settled()
                    continue
                view = coordinator.worker_views.value
                if view.token is not None:
                    time.advance(1.0)
                    await coordinator.press(PressSource.SCREEN, view.token)
                    continue
                time.advance(1.0)  # a timer, if the worker is waiting for one
        finally:
            await coordinator.close()

    asyncio.run(asyncio.wait_for(scenario(), 60))
    after = store.load(LIVE_RUN)
    store.close()
    assert after.summary.status == RunStatus.FINISHED
    assert not after.inputs_derived  # recorded once at the resume, and since
    assert after.inputs[: len(before.inputs)] == before.inputs
    for pick in before.picks:
        assert pick in after.picks
    keys = [(p.kit, p.object) for p in after.picks]
    assert len(keys) == len(set(keys))
    assert len(after.kits) == 2 and run_violations(list(after.kits)) == []
    engine = create_engine(url)
    columns = {c["name"] for c in inspect(engine).get_columns("events")}
    engine.dispose()
    assert {"source", "data"} <= columns


@pytest.mark.parametrize(
    ("kind", "detail", "note"),
    [  # the events 299591e wrote that the fixture's runs have none of, as it wrote them
        ("timer", "", TimerNote(1.0, 0)),
        ("fallback", "no plan", FallbackNote(1.0, 0, "no plan")),
        ("coordinator_resumed", "5 recorded picks kept", CoordinatorResumedNote(1.0, 0, 5)),
        ("coordinator_stopped", "the run can be resumed", CoordinatorStoppedNote(1.0, 0)),
        ("robot_unexpected", "done with job 5 (bin-3)", RobotUnexpectedNote(1.0, 0, 5, "bin-3")),
        ("link_down", "no answer for 2 s", LinkDownNote(1.0, 0, "no answer for 2 s")),
        ("interlock_hold", "robot 4 held: worker at 1.5", InterlockHoldNote(1.0, 0, "4", 1.5)),
        ("fault", "the robot refused 9: X", FaultNote(1.0, 0, "the robot refused 9: X")),
        ("press_ignored", "button: too_soon",
         PressIgnoredNote(1.0, 0, PressSource.BUTTON, PressResult.TOO_SOON)),
    ],
)  # fmt: skip
def test_every_kind_of_schema_1_event_reads(kind: str, detail: str, note: Note) -> None:
    assert legacy_note(kind, detail, time=1.0, kit=0, objects={}) == note


def test_a_schema_1_event_that_does_not_read_is_named() -> None:
    with pytest.raises(UnknownEntryError, match="'robot_job'"):
        legacy_note("robot_job", "nine", time=1.0, kit=0, objects={})
    with pytest.raises(UnknownEntryError, match="'teleported'"):
        legacy_note("teleported", "", time=1.0, kit=0, objects={})
