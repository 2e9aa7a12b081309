"""The coordinator's logic, on a fake robot link and a clock moved by hand: deterministic,
no sleeps; and a few runs end to end against the simulated controller over real sockets."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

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
    InputRecord,
    MemoryRecorder,
    Mode,
    PlanDurations,
    RobotMoved,
    SolverPlanner,
    crosses,
    run_violations,
)
from cokitting.model import Agent, Instance, Schedule
from cokitting.report import run_report
from cokitting.scheduling import solve
from cokitting.station import Station, parse_station
from cokitting.store import (
    CellEvent,
    InterlockHoldNote,
    PressIgnoredNote,
    PressResult,
    PressSource,
    RobotJobNote,
    RunKind,
    RunStatus,
    RunStore,
    StoredRun,
)

PLANNER = SolverPlanner("cpsat", 2.0)


def setup_of(station: Station, mode: Mode = Mode.ONLINE, **kwargs: Any) -> CellSetup:
    return cell_setup(station, mode, press_guard=0.0, **kwargs)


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
    setup = cell_setup(station, Mode.ONLINE, press_guard=60.0)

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
