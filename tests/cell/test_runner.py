"""The cell's start-up order: a start that cannot be leaves no run behind, and says why."""

from __future__ import annotations

import socket
from pathlib import Path
from typing import Any

import pytest

from cokitting.cell.driver import DriverTiming
from cokitting.cell.runner import CellOptions, CellStartError, EmbeddedRobot, LiveCell, RobotAddress
from cokitting.cell.setup import cell_setup, reachable
from cokitting.execution import Mode, SolverPlanner
from cokitting.station import Station
from cokitting.store import Owner, RunStatus, RunStore

PLANNER = SolverPlanner("cpsat", 2.0)


def embedded(station: Station, timing: DriverTiming, port: int = 0) -> CellOptions:
    robot = EmbeddedRobot(reachable(station), station.rack.length, speed=4.0, status_period=0.02)
    return CellOptions(robot=robot, port=port, timing=timing)


@pytest.fixture
def store(tmp_path: Path) -> RunStore:
    return RunStore(f"sqlite:///{tmp_path / 'runs.db'}")


def test_a_port_in_use_leaves_no_run(
    run: Any, station: Station, store: RunStore, fast_timing: DriverTiming
) -> None:
    setup = cell_setup(station, Mode.ONLINE)
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        cell = LiveCell(
            setup, embedded(station, fast_timing, taken.getsockname()[1]), store, PLANNER
        )
        with pytest.raises(CellStartError, match=r"--host/--port: cannot serve on 127\.0\.0\.1:"):
            run(cell.start())
    assert store.runs() == []
    assert cell.simulator is None  # nothing was started before the port was had


def test_a_robot_not_reached_leaves_no_run(
    run: Any, station: Station, store: RunStore, fast_timing: DriverTiming
) -> None:
    with socket.socket() as closed:  # a port nobody listens on
        closed.bind(("127.0.0.1", 0))
        port = closed.getsockname()[1]
    setup = cell_setup(station, Mode.ONLINE, robot_timeout=0.3)
    options = CellOptions(robot=RobotAddress("127.0.0.1", port), port=0, timing=fast_timing)
    cell = LiveCell(setup, options, store, PLANNER)
    with pytest.raises(
        CellStartError, match=r"--robot: cannot reach the robot at .* within 0\.3 s"
    ):
        run(cell.start())
    assert store.runs() == []


def test_a_run_driven_by_another_coordinator_is_not_taken(
    run: Any, station: Station, store: RunStore, fast_timing: DriverTiming
) -> None:
    setup = cell_setup(station, Mode.ONLINE)

    async def scenario() -> int:
        first = LiveCell(setup, embedded(station, fast_timing), store, PLANNER)
        await first.start()
        try:
            assert first.coordinator is not None
            for fresh in (False, True):  # neither resumed nor interrupted for a fresh run
                options = embedded(station, fast_timing)
                options = CellOptions(options.robot, port=0, fresh=fresh, timing=fast_timing)
                second = LiveCell(setup, options, store, PLANNER, Owner.this_process("second"))
                with pytest.raises(CellStartError, match="is driven by cokit cell on"):
                    await second.start()
            return first.coordinator.run_id or 0
        finally:
            await first.close()

    run_id = run(scenario())
    [summary] = store.runs()
    assert summary.id == run_id and summary.status == RunStatus.RUNNING
    assert store.lease(run_id) is None  # given up when the first one stopped


def test_a_resumed_run_goes_on_without_a_robot_out_of_reach(
    run: Any, station: Station, store: RunStore, fast_timing: DriverTiming
) -> None:
    setup = cell_setup(station, Mode.ONLINE, robot_timeout=0.3, autostart=True)

    async def scenario() -> None:
        first = LiveCell(setup, embedded(station, fast_timing), store, PLANNER)
        await first.start()
        await first.close()
        with socket.socket() as closed:
            closed.bind(("127.0.0.1", 0))
            port = closed.getsockname()[1]
        options = CellOptions(robot=RobotAddress("127.0.0.1", port), port=0, timing=fast_timing)
        second = LiveCell(setup, options, store, PLANNER)
        await second.start()
        try:
            assert second.resumed is not None and second.coordinator is not None
            assert not second.coordinator.link.connected
        finally:
            await second.close()

    run(scenario())
