"""The coordinator's logic, on a fake robot link and a clock moved by hand: deterministic,
no sleeps; and a few runs end to end against the simulated controller over real sockets."""

from __future__ import annotations

import asyncio
import contextlib
import sqlite3
import sys
from asyncio.subprocess import PIPE
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy.exc import IntegrityError

from cokitting.cell.clock import ManualTime
from cokitting.cell.coordinator import Coordinator
from cokitting.cell.driver import DriverTiming, RobotDriver
from cokitting.cell.interlock import Interlock
from cokitting.cell.link import FakeRobotLink, RobotFinished
from cokitting.cell.protocol import RobotState
from cokitting.cell.resume import ReplayPlanner
from cokitting.cell.robot_sim import RobotSimulator
from cokitting.cell.setup import CellSetup, cell_setup, reachable
from cokitting.cell.snapshot import HumanTask, RobotActivity, RobotTask
from cokitting.cell.views import Instruction, WorkerView
from cokitting.execution import (
    Cause,
    ExecutedPick,
    Executor,
    ExecutorEvent,
    HumanDone,
    InputRecord,
    MemoryRecorder,
    Mode,
    PlanDurations,
    RobotDone,
    RobotMoved,
    RobotPickLost,
    RobotStarted,
    RobotUnavailable,
    SolverPlanner,
    WorkerChose,
    crosses,
    run_violations,
)
from cokitting.model import Agent, Instance, Schedule
from cokitting.report import run_report
from cokitting.scheduling import solve
from cokitting.station import Station, parse_station
from cokitting.store import (
    LEASE_SECONDS,
    RENEW_SECONDS,
    CellEvent,
    CoordinatorResumedNote,
    FaultNote,
    InterlockHoldNote,
    LeaseHeldError,
    Owner,
    PressIgnoredNote,
    PressResult,
    PressSource,
    RobotDeclinedNote,
    RobotJobNote,
    RobotPickResolvedNote,
    RunKind,
    RunStatus,
    RunStore,
    RunWriter,
    StoredRun,
)

PLANNER = SolverPlanner("cpsat", 2.0)


def setup_of(station: Station, mode: Mode = Mode.ONLINE, **kwargs: Any) -> CellSetup:
    return cell_setup(station, mode, press_guard=0.0, autostart=True, **kwargs)


def solve_first(setup: CellSetup) -> Schedule:
    instance = Instance(
        objects=setup.kits[0].objects,
        alpha=setup.settings.alpha,
        box_change_time=setup.settings.box_change_time,
    )
    return solve(instance)


# ---- on the fake link ------------------------------------------------------------------


@dataclass
class FakeCell:
    """A coordinator on a `FakeRobotLink` and a `ManualTime`, played by `play`."""

    coordinator: Coordinator
    link: FakeRobotLink
    time: ManualTime
    store: RunStore
    shown: list[tuple[str, str | None]] = field(default_factory=list)  # what was confirmed
    accepted: set[int] = field(default_factory=set)  # the jobs the robot has taken

    @property
    def view(self) -> WorkerView:
        return self.coordinator.worker_views.value

    async def confirm(self) -> PressResult:
        """The worker presses "done" on the instruction shown now."""
        view = self.view
        result = await self.coordinator.press(PressSource.SCREEN, view.token)
        await self.coordinator.settled()
        if result == PressResult.ACCEPTED:
            self.shown.append((view.instruction.value, view.object))
        return result

    async def wait(self, seconds: float) -> None:
        """Let ``seconds`` pass, the coordinator's timers running as they fall due."""
        end = self.time.time() + seconds
        while True:
            due = self.time.next_due
            step = end if due is None or due > end else due
            self.time.advance(max(step - self.time.time(), 0.0))
            await self.coordinator.settled()
            if step >= end:
                return

    async def robot_step(self) -> None:
        """The controller takes a pick that went out: its flange leaves for the object."""
        snapshot = self.coordinator.snapshot()
        pending = self.link.pending
        if pending is None or pending[0] in self.accepted or snapshot.robot is None:
            return
        human = snapshot.human
        assert human is None or not crosses(snapshot.robot.x, human.x), "a crossing pick went out"
        self.accepted.add(pending[0])
        self.link.accept()
        self.link.move(snapshot.robot.x + 0.05)  # on its way, right of the object
        await self.coordinator.settled()


def nominal(task: HumanTask) -> float:
    return task.nominal


async def play(
    cell: FakeCell,
    human: Callable[[HumanTask], float] = nominal,
    until: Callable[[FakeCell], bool] = lambda cell: False,
) -> None:
    """Play the worker and the robot to the end of the run (or ``until`` it says so): the
    robot ends each pick after its planned duration, the worker after ``human(task)``."""
    coordinator = cell.coordinator
    await coordinator.settled()
    while not coordinator.finished.is_set():
        await cell.robot_step()
        if until(cell):
            return
        snapshot = coordinator.snapshot()
        ends: list[tuple[float, str]] = []
        if snapshot.human is not None:
            ends.append((snapshot.human.shown_at + human(snapshot.human), "human"))
        if snapshot.robot is not None and snapshot.robot.job in cell.accepted:
            ends.append((snapshot.robot.start + snapshot.robot.nominal, "robot"))
        assert ends, f"the run stalls: {snapshot}"
        at, who = min(ends)
        await cell.wait(max(at - snapshot.now, 0.0))
        if who == "human":
            if cell.view.token == snapshot.human.token:  # type: ignore[union-attr]
                assert await cell.confirm() == PressResult.ACCEPTED
        else:
            cell.link.finish()
            await coordinator.settled()


@contextlib.asynccontextmanager
async def fake_cell(
    setup: CellSetup,
    store: RunStore,
    *,
    resume: int | None = None,
    link: FakeRobotLink | None = None,
    time: ManualTime | None = None,
) -> AsyncIterator[FakeCell]:
    link = link or FakeRobotLink()
    time = time or ManualTime()
    coordinator = Coordinator(setup, link, store, PLANNER, resume=resume, time_source=time)
    await coordinator.start()
    await coordinator.settled()
    try:
        yield FakeCell(coordinator, link, time, store)
    finally:
        await coordinator.close()


@pytest.fixture
def store(tmp_path: Path) -> RunStore:
    return RunStore(f"sqlite:///{tmp_path / 'runs.db'}")


@pytest.mark.slow
@pytest.mark.parametrize("mode", list(Mode))
def test_a_whole_run_is_made_and_stored(
    run: Any, station: Station, store: RunStore, mode: Mode
) -> None:
    setup = setup_of(station, mode)

    async def scenario() -> FakeCell:
        async with fake_cell(setup, store) as cell:
            await play(cell)
            assert cell.view.instruction == Instruction.FINISHED
            said = " | ".join(cell.coordinator.supervisor_view().events)
            assert "worker picked" in said and "kit 3 done" in said and "plan 0" in said
            return cell

    cell = run(scenario())
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    assert stored.summary.kind == RunKind.LIVE
    assert len(stored.kits) == len(setup.kits)
    assert run_violations(list(stored.kits)) == []
    for kit, record in zip(setup.kits, stored.kits, strict=True):
        assert sorted(p.object for p in record.picks) == sorted(kit.ids)
    human = [p.object for p in stored.picks if p.agent == Agent.HUMAN]
    assert [o for kind, o in cell.shown if kind == "pick"] == human  # what the screen showed
    assert [kind for kind, _ in cell.shown].count("box") == len(setup.kits)
    robot = [p.object for p in stored.picks if p.agent == Agent.ROBOT]
    assert len(cell.link.sent) == len(robot)
    assert bool(robot) == (mode != Mode.HUMAN)  # the robot took part, unless left out
    assert "1" not in robot  # the robot cannot pick object 1
    assert {"productivity", "strain", "cost"} <= set(stored.summary.metrics)
    causes = {p.cause for p in stored.plans}
    assert (len(causes) > 1) == (mode == Mode.ONLINE)  # only online re-plans
    for plan in stored.plans:  # a re-plan sees the robot no further right than its pick
        under_way = [
            p
            for p in stored.picks
            if p.agent == Agent.ROBOT and p.kit == plan.kit and p.start <= plan.time < p.end
        ]
        if not plan.instance.first and under_way:
            assert plan.instance.robot_x is not None
            assert plan.instance.robot_x <= under_way[0].x
    sent = [(n.job, n.object) for n in stored.notes if isinstance(n, RobotJobNote)]
    assert sent == cell.link.sent  # every pick noted as it went out
    moved = [r for r in stored.inputs if isinstance(r.event, RobotMoved)]
    assert len(moved) <= len(robot)  # only the last position before another input is kept
    assert "<html" in run_report(stored)  # reported like a simulated run


#: One kit where the robot's second pick (2, at x = 0.2) is planned after the worker's pick
#: of 5 (x = 1.4), which it would cross: a worker late with 5 holds the robot up.
LATE_STATION = """
name: late-worker
rack: {length: 1.6}
worker: {height: 180}
box_change_time: 0.2
alpha: 0.5
kits: {orders: [["2", "5", "9"]]}
objects:
  - {id: "2", x: 0.2, height: 60, weight: 6, human_duration: 3.0, robot_duration: 0.5, strain: 11}
  - {id: "5", x: 1.4, height: 90, weight: 1, human_duration: 0.5, robot_can_pick: false, strain: 1}
  - {id: "9", x: 1.5, height: 90, weight: 6, human_duration: 3.0, robot_duration: 1.0, strain: 11}
"""


def test_a_late_worker_makes_the_blocked_robot_replan(run: Any, store: RunStore) -> None:
    """Section 4.4's second trigger, on the wall clock: the worker takes longer than planned
    over a pick the robot's next pick would cross, and the idle robot's executor re-plans."""
    station = parse_station(LATE_STATION)
    setup = setup_of(station)
    plan = solve_first(setup)
    robot = [p.object for p in plan.picks_of(Agent.ROBOT)]
    assert robot == ["9", "2"] and plan.pick("2").start >= plan.pick("5").end

    def slow(task: HumanTask) -> float:
        return 0.05 if task.object is None else 1.5  # three times slower than planned

    async def scenario() -> int:
        async with fake_cell(setup, store) as cell:
            await play(cell, slow)
            return cell.coordinator.run_id or 0

    stored = store.load(run(scenario()))
    assert stored.summary.status == RunStatus.FINISHED
    assert Cause.ROBOT_BLOCKED in {p.cause for p in stored.plans}
    assert run_violations(list(stored.kits)) == []
    pick_5 = next(p for p in stored.picks if p.object == "5")
    pick_2 = next(p for p in stored.picks if p.object == "2")
    assert pick_2.agent == Agent.HUMAN or pick_2.start >= pick_5.end  # never crossed


def test_presses_that_confirm_nothing_are_ignored(
    run: Any, station: Station, store: RunStore
) -> None:
    async def scenario() -> None:
        async with fake_cell(setup_of(station), store) as cell:
            coordinator = cell.coordinator
            view = cell.view
            assert view.instruction == Instruction.BOX
            assert await coordinator.press(PressSource.SCREEN, view.token) == PressResult.ACCEPTED
            again = await coordinator.press(PressSource.SCREEN, view.token)  # a double press
            assert again in (PressResult.ALREADY_CONFIRMED, PressResult.NOTHING_TO_CONFIRM)
            stale = await coordinator.press(PressSource.SCREEN, -5)
            assert stale in (PressResult.ALREADY_CONFIRMED, PressResult.NOTHING_TO_CONFIRM)
            await coordinator.settled()
            notes = store.load(coordinator.run_id or 0).notes
            assert [n.kind for n in notes].count(ExecutorEvent.BOX_CHANGE_DONE) == 1
            ignored = [n for n in notes if isinstance(n, PressIgnoredNote)]
            assert [(n.source, n.result) for n in ignored] == [
                (PressSource.SCREEN, again),
                (PressSource.SCREEN, stale),
            ]

    run(scenario())


def test_a_second_press_right_after_an_instruction_is_a_bounce(
    run: Any, station: Station, store: RunStore
) -> None:
    setup = cell_setup(station, Mode.ONLINE, press_guard=60.0, autostart=True)

    async def scenario() -> None:
        async with fake_cell(setup, store) as cell:
            assert cell.view.instruction == Instruction.BOX
            result = await cell.coordinator.press(PressSource.BUTTON)
            assert result == PressResult.TOO_SOON
            await cell.wait(59.0)
            assert await cell.coordinator.press(PressSource.BUTTON) == PressResult.TOO_SOON
            assert cell.view.instruction == Instruction.BOX
            await cell.wait(1.0)
            assert await cell.confirm() == PressResult.ACCEPTED  # past the guard

    run(scenario())


def test_the_button_on_the_robot_confirms_too(run: Any, station: Station, store: RunStore) -> None:
    async def scenario() -> None:
        async with fake_cell(setup_of(station), store) as cell:
            assert cell.view.instruction == Instruction.BOX
            cell.link.press_button()
            await cell.coordinator.settled()
            assert cell.view.instruction != Instruction.BOX
            notes = store.load(cell.coordinator.run_id or 0).notes
            assert ExecutorEvent.BOX_CHANGE_DONE in [n.kind for n in notes]

    run(scenario())


def assert_resumed_without_loss(
    stored: StoredRun, before: list[ExecutedPick], setup: CellSetup
) -> list[ExecutedPick]:
    """The resumed run finished, kept every pick recorded before the stop and recorded
    none twice; its robot picks, to count against the picks the robot made."""
    assert stored.summary.status == RunStatus.FINISHED
    assert before, "picks were recorded before the stop"
    for pick in before:
        assert pick in stored.picks  # kept, with their times
    keys = [(p.kit, p.object) for p in stored.picks]
    assert len(keys) == len(set(keys))  # nothing recorded twice
    assert len(stored.kits) == len(setup.kits)
    assert run_violations(list(stored.kits)) == []
    kinds = [n.kind for n in stored.notes]
    assert CellEvent.COORDINATOR_RESUMED in kinds
    assert CellEvent.COORDINATOR_STOPPED in kinds
    return [p for p in stored.picks if p.agent == Agent.ROBOT]


def mid_kit(cell: FakeCell) -> bool:
    """Three picks and the box change confirmed, and the robot mid-pick."""
    pending = cell.link.pending
    return len(cell.shown) >= 4 and pending is not None and pending[0] in cell.accepted


def test_a_restarted_coordinator_resumes_without_losing_a_pick(
    run: Any, station: Station, store: RunStore
) -> None:
    setup = setup_of(station)

    async def scenario() -> tuple[int, list[ExecutedPick], FakeCell, FakeCell]:
        time = ManualTime()
        async with fake_cell(setup, store, time=time) as first:
            await play(first, until=mid_kit)  # the box change and three picks
            run_id = first.coordinator.run_id or 0
            robot = first.coordinator.snapshot().robot
            assert robot is not None and robot.job in first.accepted  # the robot mid-pick
        before = list(store.load(run_id).picks)  # the coordinator is gone, the robot goes on
        link = FakeRobotLink()
        async with fake_cell(setup, store, resume=run_id, link=link, time=time) as second:
            assert second.coordinator.run_id == run_id
            assert link.adopted == [(robot.job, robot.object)]  # taken over, not sent again
            second.accepted.add(robot.job)
            await play(second)
        return run_id, before, first, second

    run_id, before, first, second = run(scenario())
    stored = store.load(run_id)
    robot = assert_resumed_without_loss(stored, before, setup)
    assert len(first.link.sent) + len(second.link.sent) == len(robot)  # none made twice
    inputs = [(r.kit, r.event) for r in stored.inputs]
    assert len(inputs) == len(set(inputs))  # the replay wrote no input twice


def test_a_pick_decided_while_the_link_is_down_goes_out_when_it_is_back(
    run: Any, station: Station, store: RunStore
) -> None:
    async def scenario() -> None:
        link = FakeRobotLink(reachable=False)
        async with fake_cell(setup_of(station), store, link=link) as cell:
            snapshot = cell.coordinator.snapshot()
            assert snapshot.robot is not None and snapshot.robot.job is None  # decided, held
            assert link.sent == []
            assert "The robot is offline; reconnecting." in cell.view.message
            assert cell.view.robot.state == RobotActivity.OFFLINE
            link.reconnect()
            await cell.coordinator.settled()
            assert link.sent == [(1, snapshot.robot.object)]
            assert cell.view.robot.state == RobotActivity.IDLE
            link.accept()
            await cell.coordinator.settled()
            assert cell.view.robot.state == RobotActivity.PICKING
            link.drop("cable pulled")
            await cell.coordinator.settled()
            view = cell.view
            assert view.robot.state == RobotActivity.OFFLINE and "offline" in view.message
            notes = store.load(cell.coordinator.run_id or 0).notes
            assert [n.kind for n in notes if n.kind.startswith("link")] == [
                CellEvent.LINK_UP,
                CellEvent.LINK_DOWN,
            ]

    run(scenario())


def test_a_report_of_another_job_changes_nothing(
    run: Any, station: Station, store: RunStore
) -> None:
    async def scenario() -> None:
        async with fake_cell(setup_of(station), store) as cell:
            await cell.robot_step()
            before = cell.coordinator.snapshot()
            link = cell.link
            assert link.pending is not None
            job, object_id = link.pending
            link.events.put_nowait(RobotFinished(job + 7, object_id))  # a stale report
            await cell.coordinator.settled()
            after = cell.coordinator.snapshot()
            assert after.robot == before.robot and after.done == before.done
            notes = store.load(cell.coordinator.run_id or 0).notes
            assert CellEvent.ROBOT_UNEXPECTED in [n.kind for n in notes]

    run(scenario())


def test_a_pick_the_controller_refuses_stops_the_run_safely(
    run: Any, station: Station, store: RunStore
) -> None:
    async def scenario() -> FakeCell:
        async with fake_cell(setup_of(station), store) as cell:
            cell.link.refuse("UNKNOWN_OBJECT")
            await cell.coordinator.settled()
            assert await cell.coordinator.press(PressSource.SCREEN, cell.view.token) == (
                PressResult.NOTHING_TO_CONFIRM
            )
            return cell

    cell = run(scenario())
    view = cell.view
    assert view.instruction == Instruction.FAULT
    assert "UNKNOWN_OBJECT" in view.message
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FAILED
    assert CellEvent.FAULT in [n.kind for n in stored.notes]


def test_picks_the_controller_refuses_for_now_are_shown_and_noted(
    run: Any, station: Station, store: RunStore
) -> None:
    """A controller that answers every pick NOT_READY (its drives off): the supervisor sees
    the refusals and why, the store keeps a note of them; the run goes on once it takes."""

    async def scenario() -> FakeCell:
        async with fake_cell(setup_of(station), store) as cell:
            assert cell.link.pending is not None  # the robot's first pick went out
            for _ in range(3):
                cell.link.decline("NOT_READY")
            await cell.coordinator.settled()
            link = cell.coordinator.link_views.value
            job, object_id = cell.link.pending
            assert link.declining == f"job {job} ({object_id}): NOT_READY"
            assert link.declined_picks == 3
            said = " ".join(cell.coordinator.supervisor_view().events)
            assert "drives off, emergency stop or hold" in said
            await cell.robot_step()  # it takes the pick at last
            assert cell.coordinator.link_views.value.declining == ""
            await play(cell)
            return cell

    cell = run(scenario())
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    assert len([n for n in stored.notes if isinstance(n, RobotDeclinedNote)]) == 3


def test_the_interlock_holds_a_pick_that_would_cross_the_worker() -> None:
    """The coordinator's own last check, whatever the executor decided: a robot pick at or
    left of the worker's task under way is not sent until the worker is done."""
    interlock = Interlock()
    robot = RobotTask("4", 0.7, 0, 1.0)
    worker_right = HumanTask(1, "8", 1.5, 0.0, 0.0)
    clear, note = interlock.clear(robot, worker_right, time=1.0, kit=0)
    assert not clear and note == InterlockHoldNote(1.0, 0, "4", 1.5)
    clear, note = interlock.clear(robot, worker_right, time=1.2, kit=0)
    assert not clear and note is None  # noted once, when the hold begins
    assert interlock.holding
    worker_left = HumanTask(2, "1", 0.1, 0.0, 0.0)  # the worker moved left
    assert interlock.clear(robot, worker_left, time=1.5, kit=0) == (True, None)
    assert not interlock.holding
    assert interlock.clear(robot, None, time=1.6, kit=0) == (True, None)  # no task: clear


#: The robot starts 9 (x = 1.0) during the box change, and the worker picks 2 (left of it)
#: first; done early with both, the worker waits for the robot: 4 and 5 are right of 9.
WAIT_STATION = """
name: wait-for-the-robot
rack: {length: 1.6}
worker: {height: 180}
box_change_time: 1.0
alpha: 0.5
kits: {orders: [["4", "9", "5", "2"]]}
objects:
  - {id: "2", x: 0.2, height: 90, weight: 1, human_duration: 0.5, robot_can_pick: false, strain: 2}
  - {id: "4", x: 1.2, height: 90, weight: 1, human_duration: 0.5, robot_can_pick: false, strain: 2}
  - {id: "5", x: 1.1, height: 90, weight: 1, human_duration: 0.3, robot_can_pick: false, strain: 2}
  - {id: "9", x: 1.0, height: 30, weight: 6, human_duration: 5.0, robot_duration: 1.5, strain: 11}
"""


def test_a_waiting_worker_is_shown_the_plans_next_pick(run: Any, store: RunStore) -> None:
    station = parse_station(WAIT_STATION)

    async def scenario() -> None:
        async with fake_cell(setup_of(station), store) as cell:
            await cell.robot_step()
            for instruction in (Instruction.BOX, Instruction.PICK):
                assert cell.view.instruction == instruction
                await cell.wait(0.1)
                assert await cell.confirm() == PressResult.ACCEPTED
            assert cell.shown[-1] == ("pick", "2")
            view = cell.view
            assert view.instruction == Instruction.WAIT
            executor = cell.coordinator.executor
            assert executor is not None and executor.plan is not None
            human = executor.plan.schedule.picks_of(Agent.HUMAN)
            assert view.object == human[0].object  # the plan's next pick, not the kit's first
            assert view.message == f"Wait: the robot is picking 9; then pick {view.object}."
            await cell.wait(1.5)
            cell.link.finish()
            await cell.coordinator.settled()
            assert cell.view.instruction == Instruction.PICK  # only once the robot is clear
            assert cell.view.object == view.object

    run(scenario())


def test_the_inputs_replay_to_the_same_state(run: Any, station: Station, store: RunStore) -> None:
    """What resume relies on: the recorded inputs, fed again with the recorded plans, make
    the same records the run made."""
    setup = setup_of(station)

    async def scenario() -> int:
        async with fake_cell(setup, store) as cell:
            await play(cell)
            return cell.coordinator.run_id or 0

    stored = store.load(run(scenario()))
    copy = MemoryRecorder()
    executor = Executor(
        setup.kits, setup.settings, planner=ReplayPlanner(stored.plans, PLANNER), recorder=copy
    )
    for record in stored.inputs:
        executor.feed(record.event)
    assert executor.finished
    assert copy.picks == list(stored.picks)
    assert copy.notes == list(n for n in stored.notes if not isinstance(n.kind, CellEvent))
    assert copy.inputs == list(stored.inputs)
    assert all(isinstance(r, InputRecord) for r in copy.inputs)


# ---- end to end, against the simulated controller over real sockets --------------------


@dataclass
class Cell:
    """A coordinator wired to a simulated controller and a store, for one test."""

    coordinator: Coordinator
    simulator: RobotSimulator
    store: RunStore
    shown: list[tuple[str, str | None]] = field(default_factory=list)


@contextlib.asynccontextmanager
async def live_cell(
    setup: CellSetup,
    station: Station,
    store: RunStore,
    timing: DriverTiming,
    *,
    resume: int | None = None,
    simulator: tuple[RobotSimulator, tuple[str, int]] | None = None,
    speed: float = 2.0,
) -> AsyncIterator[Cell]:
    """A coordinator on a controller simulator of its own, or on ``simulator`` (one
    started already, and its address)."""
    if simulator is None:
        sim = RobotSimulator(
            reachable(station), station.rack.length, time_scale=1 / speed, status_period=0.02
        )
        address = await sim.start()
    else:
        sim, address = simulator
    driver = RobotDriver(*address, timing=timing)
    coordinator = Coordinator(setup, driver, store, PLANNER, resume=resume)
    await coordinator.start()
    try:
        yield Cell(coordinator, sim, store)
    finally:
        await coordinator.close()
        if simulator is None:
            await sim.close()


async def work(cell: Cell, *, stop_after: int | None = None, delay: float = 0.02) -> None:
    """Play the worker: confirm each instruction ``delay`` seconds after it appears, and
    note what was confirmed."""
    coordinator = cell.coordinator
    seen, confirmed = -1, set()
    while not coordinator.finished.is_set():
        if stop_after is not None and len(cell.shown) >= stop_after:
            return
        change = await coordinator.worker_views.next_after(seen, 0.2)
        if change is None:
            continue
        seen, view = change
        if view.token is None or view.token in confirmed:
            continue
        await asyncio.sleep(delay)
        if await coordinator.press(PressSource.SCREEN, view.token) == PressResult.ACCEPTED:
            confirmed.add(view.token)
            cell.shown.append((view.instruction.value, view.object))


@pytest.mark.slow
def test_a_whole_run_over_sockets(
    run: Any, station: Station, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    setup = setup_of(station)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")

    async def scenario() -> Cell:
        async with live_cell(setup, station, store, fast_timing) as cell:
            await work(cell)
            assert cell.coordinator.worker_views.value.instruction == Instruction.FINISHED
            return cell

    cell = run(scenario())
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    assert len(stored.kits) == len(setup.kits)
    assert run_violations(list(stored.kits)) == []
    robot = [p.object for p in stored.picks if p.agent == Agent.ROBOT]
    assert robot and cell.simulator.picks_started == len(robot)
    human = [p.object for p in stored.picks if p.agent == Agent.HUMAN]
    assert [o for kind, o in cell.shown if kind == "pick"] == human


@pytest.mark.slow
def test_a_restarted_coordinator_resumes_over_sockets_without_losing_a_pick(
    run: Any, station: Station, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    setup = setup_of(station)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")

    async def scenario() -> tuple[int, list[ExecutedPick], Cell]:
        sim = RobotSimulator(reachable(station), 1.6, time_scale=0.5, status_period=0.02)
        started = (sim, await sim.start())
        async with live_cell(setup, station, store, fast_timing, simulator=started) as first:
            await work(first, stop_after=4)  # the box change and three picks, mid-kit
            run_id = first.coordinator.run_id or 0
            assert first.coordinator.snapshot().robot is not None  # and the robot mid-pick
        before = list(store.load(run_id).picks)  # the coordinator is gone, the robot goes on
        async with live_cell(
            setup, station, store, fast_timing, resume=run_id, simulator=started
        ) as second:
            assert second.coordinator.run_id == run_id
            await work(second)
        await sim.close()
        return run_id, before, second

    run_id, before, second = run(scenario())
    stored = store.load(run_id)
    robot = assert_resumed_without_loss(stored, before, setup)
    assert second.simulator.picks_started == len(robot)  # no robot pick made twice


@pytest.mark.slow
def test_the_robot_dropping_and_sending_garbage_does_not_stop_the_run(
    run: Any, station: Station, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")

    async def scenario() -> Cell:
        async with live_cell(setup_of(station), station, store, fast_timing, speed=1.0) as cell:

            async def faults() -> None:
                while cell.simulator.state.value != "PICKING":
                    await asyncio.sleep(0.01)
                for line in ("GARBAGE", "STATUS DONE 999 8 1.6 0 0", "ACCEPTED 77 3", "\x07"):
                    cell.simulator.send_raw(line)
                cell.simulator.drop_client()  # mid-pick

            chaos = asyncio.create_task(faults())
            await work(cell)
            await chaos
            return cell

    cell = run(scenario())
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    assert run_violations(list(stored.kits)) == []
    assert cell.coordinator.link.stats.refused >= 3
    assert CellEvent.LINK_DOWN in [n.kind for n in stored.notes]
    robot = [p for p in stored.picks if p.agent == Agent.ROBOT]
    assert cell.simulator.picks_started == len(robot)


def test_a_pick_the_controller_refuses_over_sockets_stops_the_run(
    run: Any, station: Station, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")

    async def scenario() -> Cell:
        sim = RobotSimulator({}, 1.6, status_period=0.02)  # it knows no trajectory
        started = (sim, await sim.start())
        async with live_cell(
            setup_of(station), station, store, fast_timing, simulator=started
        ) as cell:
            await work(cell)
        await sim.close()
        return cell

    cell = run(scenario())
    view = cell.coordinator.worker_views.value
    assert view.instruction == Instruction.FAULT
    assert "UNKNOWN_OBJECT" in view.message
    assert store.load(cell.coordinator.run_id or 0).summary.status == RunStatus.FAILED
    assert cell.simulator.picks_started == 0


def test_a_new_run_against_a_controller_that_made_picks_before(
    run: Any, station: Station, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    """The controller outlives runs: its job counter is past the new coordinator's. A pick
    decided while the link is still down is numbered after the controller's last job, and
    followed to its end."""
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    setup = setup_of(station, kits=1)

    async def scenario() -> tuple[Coordinator, RobotSimulator]:
        sim = RobotSimulator(reachable(station), 1.6, time_scale=0.5, status_period=0.02)
        host, port = await sim.start()
        await sim.close()  # not listening yet when the run begins
        sim.job, sim.object, sim.state = 41, "3", RobotState.DONE  # an earlier run's last job
        coordinator = Coordinator(
            setup, RobotDriver(host, port, timing=fast_timing), store, PLANNER
        )
        await coordinator.start()
        while coordinator.snapshot().robot is None:  # the robot's first pick is decided
            await asyncio.sleep(0.01)
        await sim.start(host, port)
        try:
            await work(Cell(coordinator, sim, store))
        finally:
            await coordinator.close()
            await sim.close()
        return coordinator, sim

    coordinator, sim = run(scenario())
    stored = store.load(coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    robot = [p for p in stored.picks if p.agent == Agent.ROBOT]
    assert robot and sim.picks_started == len(robot)
    jobs = [n.job for n in stored.notes if isinstance(n, RobotJobNote)]
    assert jobs and min(jobs) > 41
    assert CellEvent.ROBOT_UNEXPECTED not in [n.kind for n in stored.notes]


def slow_worker(task: HumanTask) -> float:
    """A worker who takes half as long again as the plans said, every time."""
    return 1.5 * task.nominal


def test_a_live_run_learns_the_worker_and_a_resumed_one_rebuilds_what_it_knew(
    run: Any, station: Station, store: RunStore
) -> None:
    setup = setup_of(station, durations=PlanDurations.LEARNED)
    nominal = {o.id: o.human_duration for o in station.objects}

    async def scenario() -> tuple[dict[str, Any], dict[str, Any], float]:
        async with fake_cell(setup, store) as learning:  # a whole run: the store has picks
            await play(learning, human=lambda task: 1.5 * nominal.get(task.object or "", 0.3))
            assert learning.coordinator.learned is not None
        time = ManualTime()
        async with fake_cell(setup, store, time=time) as first:
            plan = first.coordinator.snapshot().plan
            assert plan is not None
            ratio = plan.instance.objects[0].human_duration / nominal[plan.instance.objects[0].id]
            await play(first, human=slow_worker, until=mid_kit)
            run_id = first.coordinator.run_id or 0
            assert first.coordinator.learned is not None
            model = first.coordinator.learned
            at_stop = {"human": model.human.state(), "robot": model.robot.state()}
        async with fake_cell(setup, store, resume=run_id, time=time) as second:
            model = second.coordinator.learned
            assert model is not None
            resumed = {"human": model.human.state(), "robot": model.robot.state()}
        return at_stop, resumed, ratio

    at_stop, resumed, ratio = run(scenario())
    assert ratio == pytest.approx(1.5, rel=0.1)  # the second run plans with the first's picks
    assert resumed == at_stop
    summary = store.summary(store.runs()[0].id)
    assert (summary.worker, summary.config.durations) == ("worker", PlanDurations.LEARNED)


# ---- the live cell under real conditions, on the fake link ------------------------------


def test_the_first_kit_starts_when_the_worker_presses_start(
    run: Any, station: Station, store: RunStore
) -> None:
    setup = cell_setup(station, Mode.ONLINE, press_guard=0.0, kits=1)

    async def scenario() -> int:
        async with fake_cell(setup, store) as cell:
            view = cell.view
            assert view.instruction == Instruction.START and view.token is not None
            assert view.kit == 0 and cell.link.sent == []  # nothing happens before START
            await cell.wait(30.0)  # nobody at the screen yet
            assert cell.link.sent == []
            assert await cell.confirm() == PressResult.ACCEPTED
            assert cell.view.instruction == Instruction.BOX and cell.view.kit == 1
            return cell.coordinator.run_id or 0

    stored = store.load(run(scenario()))
    assert [k.time for k in stored.kit_starts] == [pytest.approx(30.0)]  # from the press
    assert stored.summary.seed == 0  # a live run records its seed


def test_a_second_coordinator_refuses_a_driven_run_and_takes_it_over_once_its_lease_ran_out(
    run: Any, station: Station, store: RunStore
) -> None:
    setup = setup_of(station)

    async def scenario() -> None:
        hung = ManualTime()  # the first coordinator's clock, which will stand still
        async with fake_cell(setup, store, time=hung) as first:
            await first.confirm()
            run_id = first.coordinator.run_id or 0
            later = ManualTime(hung.time() + 1.0)
            second = Coordinator(
                setup,
                FakeRobotLink(),
                store,
                PLANNER,
                resume=run_id,
                time_source=later,
                owner=Owner.this_process("second"),
            )
            with pytest.raises(LeaseHeldError, match="driven by cokit cell on"):
                await second.start()
            assert store.summary(run_id).status == RunStatus.RUNNING  # untouched
            later.advance(LEASE_SECONDS + 1.0)  # the first one has not renewed its lease
            await second.start()
            await second.settled()
            assert second.run_id == run_id
            assert second.worker_views.value.instruction == Instruction.PICK
            first.time.advance(RENEW_SECONDS)  # the first one wakes up and renews
            await first.coordinator.settled()
            view = first.view
            assert view.instruction == Instruction.FAULT
            assert (
                view.message == "Stop: another coordinator took this run over. Call the supervisor."
            )
            assert store.summary(run_id).status == RunStatus.RUNNING  # the second drives it
            await second.close()
        notes = store.load(run_id).notes
        resumed = [n for n in notes if isinstance(n, CoordinatorResumedNote)]
        assert [n.taken_from.split(" on ")[0] for n in resumed] == ["cokit cell"]
        assert CellEvent.FAULT not in [n.kind for n in notes]  # the first one wrote nothing

    run(scenario())


def test_a_database_error_is_a_plain_sentence_on_the_screen(
    run: Any, station: Station, store: RunStore, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = RunWriter.record_all

    def breaks_on_a_pick(writer: RunWriter, entries: Any) -> None:
        entries = list(entries)
        if any(isinstance(e, ExecutedPick) for e in entries):
            error = sqlite3.IntegrityError("UNIQUE constraint failed: picks.id")
            raise IntegrityError("INSERT INTO picks (run_id, kit) VALUES (?, ?)", {}, error)
        real(writer, entries)

    async def scenario() -> FakeCell:
        async with fake_cell(setup_of(station), store) as cell:
            monkeypatch.setattr(RunWriter, "record_all", breaks_on_a_pick)
            await cell.confirm()  # the box change
            await cell.confirm()  # the first pick: its record fails
            monkeypatch.setattr(RunWriter, "record_all", real)
            return cell

    cell = run(scenario())
    view = cell.view
    assert view.instruction == Instruction.FAULT
    assert (
        view.message == "Stop: the run store could not record what happened. Call the supervisor."
    )
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FAILED
    assert "IntegrityError" in stored.summary.note  # the detail, in the store
    [fault] = [n for n in stored.notes if isinstance(n, FaultNote)]
    assert "INSERT INTO picks" in fault.detail and "INSERT" not in fault.reason
    said = " ".join(cell.coordinator.supervisor_view().events)
    assert "UNIQUE constraint failed" in said  # and for the supervisor


async def until_robot_picking(cell: FakeCell) -> RobotTask:
    """Play the worker until the robot's controller has taken a pick."""
    await play(cell, until=lambda c: c.link.pending is not None and c.link.pending[0] in c.accepted)
    robot = cell.coordinator.snapshot().robot
    assert robot is not None and robot.accepted and robot.job is not None
    return robot


@pytest.mark.parametrize("placed", [True, False])
def test_a_pick_the_restarted_controller_forgot_is_the_supervisors_to_resolve(
    run: Any, station: Station, store: RunStore, placed: bool
) -> None:
    setup = setup_of(station)

    async def scenario() -> tuple[int, RobotTask]:
        time = ManualTime()
        async with fake_cell(setup, store, time=time) as cell:
            robot = await until_robot_picking(cell)
            sent = list(cell.link.sent)
            cell.link.restart()  # mid-pick: the controller forgot the pick
            await cell.coordinator.settled()
            question = cell.coordinator.supervisor_view().question
            assert question is not None and question.required
            assert (question.job, question.object) == (robot.job, robot.object)
            assert cell.link.sent == sent  # never sent a second time
            await cell.wait(5.0)
            assert cell.link.sent == sent and cell.coordinator.snapshot().robot == robot
            run_id = cell.coordinator.run_id or 0
        # the coordinator restarts before the supervisor answered: the question is back
        async with fake_cell(setup, store, resume=run_id, time=time) as again:
            question = again.coordinator.supervisor_view().question
            assert question is not None and question.object == robot.object
            assert again.link.adopted == []  # nothing to take over: the robot forgot it
            assert "no robot pick" in await again.coordinator.resolve(question.job + 1, placed)
            assert await again.coordinator.resolve(question.job, placed) == ""
            await again.coordinator.settled()
            assert again.coordinator.supervisor_view().question is None
            await play(again)
            return run_id, robot

    run_id, robot = run(scenario())
    stored = store.load(run_id)
    assert stored.summary.status == RunStatus.FINISHED
    assert run_violations(list(stored.kits)) == []
    [resolved] = [n for n in stored.notes if isinstance(n, RobotPickResolvedNote)]
    assert (resolved.job, resolved.object, resolved.placed) == (robot.job, robot.object, placed)
    fed = [type(r.event) for r in stored.inputs]
    assert (RobotDone if placed else RobotPickLost) in fed
    picks = [p for p in stored.picks if p.object == robot.object and p.kit == robot.kit]
    assert len(picks) == 1  # in the box once: by the robot's pick, or picked again
    if placed:
        assert picks[0].agent == Agent.ROBOT
    else:
        assert Cause.ROBOT_PICK_LOST in {p.cause for p in stored.plans}


def test_a_robot_never_reached_is_planned_without_and_taken_back_when_it_comes(
    run: Any, station: Station, store: RunStore
) -> None:
    setup = setup_of(station, kits=1)

    async def scenario() -> FakeCell:
        link = FakeRobotLink(reachable=False)
        async with fake_cell(setup, store, link=link) as cell:
            robot = cell.coordinator.snapshot().robot
            assert robot is not None and robot.job is None and link.sent == []
            assert cell.view.robot.state == RobotActivity.OFFLINE
            await cell.confirm()  # the box change
            view = cell.view
            if view.instruction == Instruction.WAIT:  # nothing was sent: not "picking"
                assert f"the robot is to pick {robot.object}" in view.message
            await cell.wait(setup.robot_timeout)
            snapshot = cell.coordinator.snapshot()
            assert not snapshot.robot_available and snapshot.robot is None  # given back
            assert cell.view.instruction == Instruction.PICK
            assert cell.view.message.endswith("Its picks are planned for you meanwhile.")
            await cell.wait(0.1)
            assert await cell.confirm() == PressResult.ACCEPTED  # the worker goes on alone
            link.reconnect()  # the robot is back
            await cell.coordinator.settled()
            assert cell.coordinator.snapshot().robot_available
            await play(cell)
            return cell

    cell = run(scenario())
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    assert run_violations(list(stored.kits)) == []
    causes = [p.cause for p in stored.plans]
    assert Cause.ROBOT_UNAVAILABLE in causes and Cause.ROBOT_AVAILABLE in causes
    unavailable = next(p for p in stored.plans if p.cause == Cause.ROBOT_UNAVAILABLE)
    assert all(p.agent == Agent.HUMAN for p in unavailable.schedule.picks)
    assert [type(r.event) for r in stored.inputs].count(RobotUnavailable) == 1
    robot = [p for p in stored.picks if p.agent == Agent.ROBOT]
    assert len(robot) == len(cell.link.sent)  # each robot pick recorded was sent


def test_a_robot_pick_starts_when_its_controller_takes_it(
    run: Any, station: Station, store: RunStore
) -> None:
    async def scenario() -> int:
        async with fake_cell(setup_of(station, kits=1), store) as cell:
            decided = cell.coordinator.snapshot().robot
            assert decided is not None and cell.link.pending is not None
            await cell.wait(0.25)
            cell.link.accept()  # a quarter of a second after it was sent
            await cell.coordinator.settled()
            cell.accepted.add(cell.link.pending[0])
            await play(cell)
            return cell.coordinator.run_id or 0

    stored = store.load(run(scenario()))
    first = next(p for p in stored.picks if p.agent == Agent.ROBOT)
    started = next(r for r in stored.inputs if isinstance(r.event, RobotStarted))
    assert first.start == pytest.approx(started.time) and first.start == pytest.approx(0.25)


def test_a_robot_offline_mid_pick_leaves_its_pick_to_the_supervisor(
    run: Any, station: Station, store: RunStore
) -> None:
    setup = setup_of(station, kits=1)

    async def scenario() -> int:
        async with fake_cell(setup, store) as cell:
            robot = await until_robot_picking(cell)
            cell.link.drop("cable pulled")
            await cell.coordinator.settled()
            assert cell.coordinator.supervisor_view().question is None  # it may come back
            await cell.wait(setup.robot_timeout)
            question = cell.coordinator.supervisor_view().question
            assert question is not None and not question.required
            assert cell.coordinator.snapshot().robot == robot  # still the robot's
            while cell.view.token is not None:  # the worker does what is left to them
                await cell.wait(0.1)
                assert await cell.confirm() == PressResult.ACCEPTED
            assert await cell.coordinator.resolve(question.job, placed=True) == ""
            await cell.coordinator.settled()
            while cell.view.token is not None:
                await cell.wait(0.1)
                await cell.confirm()
            assert cell.coordinator.finished.is_set()
            return cell.coordinator.run_id or 0

    stored = store.load(run(scenario()))
    assert stored.summary.status == RunStatus.FINISHED
    assert run_violations(list(stored.kits)) == []


@pytest.mark.parametrize("holds", [True, False])
def test_a_robot_pick_does_not_reach_the_box_before_it_is_changed(
    run: Any, store: RunStore, holds: bool
) -> None:
    """The robot's first pick goes during the box change: held above the box until the box
    is changed (a controller of version 2), or not sent until then (version 1)."""
    station = parse_station(WAIT_STATION)  # 9 is the robot's during the box change

    async def scenario() -> FakeCell:
        link = FakeRobotLink(holds=holds)
        async with fake_cell(setup_of(station), store, link=link) as cell:
            assert cell.view.instruction == Instruction.BOX
            if holds:
                assert link.sent == [(1, "9")] and link.placed == []  # on its way, to wait
                link.accept()
                link.hold()
            else:
                assert link.sent == []
            await cell.coordinator.settled()
            await cell.wait(0.5)
            assert await cell.confirm() == PressResult.ACCEPTED  # the box is changed
            assert link.placed == [1] if holds else link.sent == [(1, "9")]
            return cell

    cell = run(scenario())
    notes = store.load(cell.coordinator.run_id or 0).notes
    kinds = [n.kind for n in notes]
    assert (CellEvent.ROBOT_HOLDING in kinds) == holds
    assert (CellEvent.BOX_HOLD in kinds) == (not holds)


# ---- restarts and the box, against the simulated controller over real sockets ----------


def test_a_controller_restarted_mid_pick_over_sockets_is_resolved_by_the_supervisor(
    run: Any, station: Station, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    setup = setup_of(station, kits=1)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")

    async def scenario() -> tuple[int, str, RobotSimulator]:
        sim = RobotSimulator(reachable(station), 1.6, time_scale=2.0, status_period=0.02)
        address = await sim.start()
        async with live_cell(setup, station, store, fast_timing, simulator=(sim, address)) as cell:
            worker = asyncio.create_task(work(cell))
            while sim.state != RobotState.PICKING:
                await asyncio.sleep(0.01)
            job, object_id = sim.job, sim.object
            await sim.close()  # the controller restarts mid-pick
            sim = RobotSimulator(reachable(station), 1.6, time_scale=0.5, status_period=0.02)
            await sim.start(*address)
            while (question := cell.coordinator.supervisor_view().question) is None:
                await asyncio.sleep(0.01)
            assert (question.job, question.object, question.required) == (job, object_id, True)
            await asyncio.sleep(0.3)
            assert sim.picks_started == 0  # nothing sent while the question is open
            assert await cell.coordinator.resolve(job, placed=False) == ""
            await worker
            run_id = cell.coordinator.run_id or 0
        await sim.close()
        return run_id, object_id, sim

    run_id, object_id, sim = run(scenario())
    stored = store.load(run_id)
    assert stored.summary.status == RunStatus.FINISHED
    assert run_violations(list(stored.kits)) == []
    assert [p.object for p in stored.picks].count(object_id) == 1  # picked again, once
    robot = [p for p in stored.picks if p.agent == Agent.ROBOT]
    assert sim.picks_started == len(robot)  # the restarted controller made only these


@pytest.mark.slow  # a whole kit over sockets in real time at speed 8
def test_at_speed_8_the_robot_waits_above_the_box_until_it_is_changed(
    run: Any, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    station = parse_station(WAIT_STATION)  # the robot's 9 is sent during the box change
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")

    async def scenario() -> tuple[Cell, float]:
        async with live_cell(setup_of(station), station, store, fast_timing, speed=8.0) as cell:
            await work(cell, delay=0.6)  # 9 takes 1.5 s / 8: it is at the box long before
            return cell, cell.coordinator.clock.epoch

    cell, epoch = run(scenario())
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    [kit] = stored.kits
    [job] = cell.simulator.held  # the pick of 9 waited above the box
    assert cell.simulator.placed_at[job] >= epoch + kit.box_change_end
    assert CellEvent.ROBOT_HOLDING in [n.kind for n in stored.notes]


@pytest.mark.slow  # a whole kit over sockets in real time at speed 8
def test_a_controller_of_version_1_gets_no_pick_before_the_box_is_changed(
    run: Any, fast_timing: DriverTiming, tmp_path: Path
) -> None:
    station = parse_station(WAIT_STATION)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")

    async def scenario() -> tuple[Cell, float]:
        sim = RobotSimulator(
            reachable(station), 1.6, time_scale=1 / 8, status_period=0.02, versions=(1,)
        )
        started = (sim, await sim.start())
        async with live_cell(
            setup_of(station), station, store, fast_timing, simulator=started
        ) as cell:
            await work(cell, delay=0.6)
            epoch = cell.coordinator.clock.epoch
        await sim.close()
        return cell, epoch

    cell, epoch = run(scenario())
    stored = store.load(cell.coordinator.run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    [kit] = stored.kits
    assert cell.simulator.held == [] and cell.simulator.session_version == 1
    first = min(cell.simulator.placed_at.values())
    assert first >= epoch + kit.box_change_end
    robot = [p for p in stored.picks if p.agent == Agent.ROBOT]
    assert robot and all(p.start >= kit.box_change_end for p in robot)
    assert CellEvent.BOX_HOLD in [n.kind for n in stored.notes]


# ---- the worker's say -------------------------------------------------------------------


async def until_the_screen(cell: FakeCell, wanted: Callable[[WorkerView], bool]) -> None:
    """Play on until the worker's screen shows what ``wanted`` looks for."""
    await play(cell, until=lambda c: wanted(c.view))
    assert wanted(cell.view), "the run ended before the screen showed it"


@pytest.mark.parametrize("agent", [Agent.ROBOT, Agent.HUMAN])
def test_the_workers_say_re_plans_with_the_object_pinned_and_is_replayed(
    run: Any, station: Station, store: RunStore, agent: Agent
) -> None:
    setup = setup_of(station, kits=2)
    offered = (lambda v: v.give is not None) if agent == Agent.ROBOT else (lambda v: v.take)

    async def scenario() -> tuple[int, str]:
        time = ManualTime()
        async with fake_cell(setup, store, time=time) as cell:
            await until_the_screen(cell, offered)
            view = cell.view
            object_id = view.give if agent == Agent.ROBOT else view.take
            assert object_id is not None
            assert await cell.coordinator.choose(object_id, agent) == ""
            await cell.coordinator.settled()
            plan = cell.coordinator.snapshot().plan
            assert plan is not None and plan.cause == Cause.WORKER_CHOICE
            assert plan.schedule.pick(object_id).agent == agent  # pinned
            said = " | ".join(cell.coordinator.supervisor_view().events)
            assert f"the worker {'gave' if agent == Agent.ROBOT else 'took'} {object_id}" in said
            late = await cell.coordinator.choose(object_id, agent)
            assert late  # said once: a second time is refused, saying why
            await cell.wait(0.1)
            run_id = cell.coordinator.run_id or 0
        async with fake_cell(setup, store, resume=run_id, time=time) as again:
            again.accepted.update(job for job, _ in again.link.adopted)
            assert again.coordinator.executor is not None
            assert again.coordinator.executor.pins == {object_id: agent}  # replayed
            await play(again)
        return run_id, object_id

    run_id, object_id = run(scenario())
    stored = store.load(run_id)
    assert stored.summary.status == RunStatus.FINISHED
    assert run_violations(list(stored.kits)) == []
    [pick] = [p for p in stored.picks if p.object == object_id and p.kit == 0]
    assert pick.agent == agent
    chosen = [r.event for r in stored.inputs if isinstance(r.event, WorkerChose)]
    assert [(e.object, e.agent) for e in chosen] == [(object_id, agent)]
    assert "Decisions of the worker and the supervisor" in run_report(stored)


# ---- a store that stalls ---------------------------------------------------------------

#: Another process holding the SQLite store's write lock until it reads a line.
LOCKER = """
import sqlite3, sys
connection = sqlite3.connect(sys.argv[1], isolation_level=None)
connection.execute("BEGIN IMMEDIATE")
print("locked", flush=True)
sys.stdin.readline()
connection.execute("ROLLBACK")
print("released", flush=True)
"""
#: How long a coordinator may take to stop while the store is locked [s]: its patience
#: with the records held, then a lock wait for the lease, with room for a loaded machine.
SECONDS_TO_STOP = 20.0
#: PostgreSQL's: every table a run's records go to, for longer than a write waits for it.
PG_LOCKER = """
import psycopg, sys
with psycopg.connect(sys.argv[1]) as connection:
    connection.execute(
        "LOCK TABLE runs, kits, plans, picks, events, metrics IN ACCESS EXCLUSIVE MODE"
    )
    print("locked", flush=True)
    sys.stdin.readline()
    connection.rollback()
print("released", flush=True)
"""


@pytest.fixture(params=["sqlite", "postgresql"])
def locked_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """A run store another process can lock: SQLite's file, or a throw-away PostgreSQL."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'runs.db'}"
    url: str = request.getfixturevalue("postgres_url")
    return url


@pytest.mark.slow
def test_a_coordinator_stops_while_the_store_is_locked_without_waiting_for_it(
    run: Any, station: Station, locked_url: str
) -> None:
    """Stopped (Ctrl-C, SIGTERM) while another process holds the store's lock, the
    coordinator does not wait for the lock to clear (on PostgreSQL a write would wait for
    ever): its records are held for the patience, then counted lost, and its lease, that
    it cannot give up, runs out."""
    store = RunStore(locked_url)
    setup = setup_of(station, Mode.HUMAN, store_patience=0.5)

    async def scenario() -> int:
        link, time = FakeRobotLink(), ManualTime()
        coordinator = Coordinator(setup, link, store, PLANNER, time_source=time)
        await coordinator.start()
        await coordinator.settled()
        cell = FakeCell(coordinator, link, time, store)
        await cell.confirm()  # the box change, stored
        async with store_locked(locked_url):
            await worker_goes_on(cell, 1)
            await asyncio.wait_for(coordinator.close(), SECONDS_TO_STOP)
        assert coordinator.run_id is not None
        return coordinator.run_id

    stored = store.load(run(scenario()))
    assert stored.summary.status == RunStatus.RUNNING  # to resume
    assert [p.object for p in stored.picks] == []  # the pick made while locked was lost


def refusal(url: str) -> str:
    """What the database says of a write it refuses while the lock is held, in one line."""
    if url.startswith("sqlite"):
        return "database is locked"
    return "canceling statement due to lock timeout"  # the statement quoted after: not said


@contextlib.asynccontextmanager
async def store_locked(url: str) -> AsyncIterator[Callable[[], Any]]:
    """The store's write lock held by another process (SQLite's database lock; on
    PostgreSQL, every table of the runs ``IN ACCESS EXCLUSIVE MODE``); the block gets what
    releases it."""
    backend, _, rest = url.partition("://")
    if backend == "sqlite":
        locker, target = LOCKER, rest.removeprefix("/")
    else:
        locker, target = PG_LOCKER, f"postgresql://{rest}"  # the URL psycopg takes
    process = await asyncio.create_subprocess_exec(
        sys.executable, "-c", locker, target, stdin=PIPE, stdout=PIPE
    )
    assert process.stdin is not None and process.stdout is not None
    assert (await process.stdout.readline()).strip() == b"locked"

    async def release() -> None:
        assert process.stdin is not None and process.stdout is not None
        if process.returncode is None:
            process.stdin.write(b"\n")
            await process.stdin.drain()
            assert (await process.stdout.readline()).strip() == b"released"
            await process.wait()

    try:
        yield release
    finally:
        await release()


async def until_said(cell: FakeCell, words: str) -> None:
    """Until the worker's screen says ``words`` (the store's writer reports on its own
    thread, in real time)."""
    while words not in cell.view.message:
        await asyncio.sleep(0.02)


async def worker_goes_on(cell: FakeCell, presses: int) -> list[str | None]:
    """The worker confirms ``presses`` instructions without waiting for the store."""
    shown = []
    for _ in range(presses):
        view = cell.view
        if view.token is None:
            break
        shown.append(view.object)
        result = await cell.coordinator.press(PressSource.SCREEN, view.token)
        assert result == PressResult.ACCEPTED
        await cell.coordinator.settled(stored=False)
    return shown


@pytest.mark.slow
def test_a_store_locked_by_another_process_delays_the_records_and_loses_none(
    run: Any, station: Station, locked_url: str
) -> None:
    """The run goes on while another process holds the store's lock (the worker's screen
    says so in plain words); once it is released, every record is stored, once, in order."""
    store = RunStore(locked_url)
    setup = setup_of(station, Mode.HUMAN, kits=2)

    async def scenario() -> tuple[int, list[str | None]]:
        async with fake_cell(setup, store) as cell:
            await cell.confirm()  # the box change, stored
            async with store_locked(locked_url) as release:
                shown = await worker_goes_on(cell, 3)
                await until_said(cell, "Recording is delayed")
                assert cell.view.instruction == Instruction.PICK  # still at work
                shown += await worker_goes_on(cell, 1)
                await release()
            await cell.coordinator.settled()
            assert "Recording is delayed" not in cell.view.message
            await play(cell)
            said = " ".join(cell.coordinator.supervisor_view().events)
            assert f"the run store refuses to record for now ({refusal(locked_url)}):" in said
            assert "the run store records again" in said
            assert cell.coordinator.run_id is not None
            return cell.coordinator.run_id, shown

    run_id, shown = run(scenario())
    stored = store.load(run_id)
    assert stored.summary.status == RunStatus.FINISHED
    picks = [(p.kit, p.object) for p in stored.picks]
    assert len(picks) == len(set(picks)) == sum(len(kit.objects) for kit in setup.kits)
    assert [o for o in shown if o is not None] == [p.object for p in stored.picks][: len(shown)]
    times = [record.time for record in stored.inputs]
    assert times == sorted(times)
    presses = [r for r in stored.inputs if isinstance(r.event, HumanDone)]
    assert len(presses) == len(picks) + len(setup.kits)  # each pick and box change once


@pytest.mark.slow
def test_a_store_locked_for_longer_than_the_patience_fails_the_run_keeping_its_records(
    run: Any, station: Station, locked_url: str
) -> None:
    store = RunStore(locked_url)
    setup = setup_of(station, Mode.HUMAN, store_patience=0.5)

    async def scenario() -> int:
        async with fake_cell(setup, store) as cell:
            await cell.confirm()  # the box change, stored
            async with store_locked(locked_url):
                await worker_goes_on(cell, 1)
                await until_said(cell, "Stop: the run store could not record what happened.")
                assert cell.view.instruction == Instruction.FAULT
            assert cell.coordinator.run_id is not None
            return cell.coordinator.run_id  # closed: what was held is stored

    stored = store.load(run(scenario()))
    assert stored.summary.status == RunStatus.FAILED
    assert refusal(locked_url) in stored.summary.note and "\n" not in stored.summary.note
    assert "for more than 0.5 s" in stored.summary.note
    assert len(stored.picks) == 1  # the pick made while the store was locked, stored after
    [fault] = [n for n in stored.notes if isinstance(n, FaultNote)]
    assert fault.reason == "the run store could not record what happened"
