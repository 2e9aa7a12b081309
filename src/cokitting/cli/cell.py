"""`cokit cell` (the live cell: coordinator, worker's screen, robot link) and `cokit robot-sim`
(the robot controller simulator on its own)."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import signal
import sys
import threading
from collections.abc import Coroutine
from typing import TYPE_CHECKING, Annotated, Any

import typer

from cokitting.bounds import (
    MAX_KITS,
    MAX_PICK_SECONDS,
    MAX_PRESS_GUARD_SECONDS,
    MAX_SPEED_FACTOR,
    MAX_TIME_LIMIT_SECONDS,
)
from cokitting.cell.defaults import (
    DEFAULT_PRESS_GUARD,
    DEFAULT_ROBOT_TIMEOUT,
    DEFAULT_STORE_PATIENCE,
)
from cokitting.cli.app import DbOption, StationArgument, commands, fail, number_in, station_of
from cokitting.cli.console import err, out
from cokitting.cli.worker import DurationsOption, WorkerModelOption
from cokitting.execution import Mode

if TYPE_CHECKING:
    from cokitting.cell.coordinator import Coordinator
    from cokitting.cell.robot_sim import RobotSimulator
    from cokitting.cell.runner import CellOptions, RobotAddress
    from cokitting.cell.setup import CellSetup
    from cokitting.execution import Planner
    from cokitting.store import RunStore

#: The robot protocol's default port (docs/robot-protocol.md).
ROBOT_PORT = 7000
#: The solver's time limit per plan in the live cell: the worker waits for it.
LIVE_TIME_LIMIT = 0.5


def _log_to_stderr(verbose: bool) -> None:
    from rich.logging import RichHandler

    handler = RichHandler(console=err, show_path=False, markup=False)
    logging.basicConfig(
        level=logging.INFO if verbose else logging.WARNING,
        format="%(message)s",
        handlers=[handler],
        force=True,
    )
    logging.getLogger("cokitting.cell").setLevel(logging.INFO)
    if not verbose:
        logging.getLogger("cokitting.cell.robot_sim").setLevel(logging.WARNING)


def parse_robot(text: str) -> RobotAddress | None:
    """``sim`` (None) or ``HOST:PORT``; `ValueError` for anything else."""
    from cokitting.cell.runner import RobotAddress

    if text == "sim":
        return None
    host, sep, port = text.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"--robot: expected sim or HOST:PORT, got {text!r}")
    return RobotAddress(host.strip("[]"), int(port))


@commands.command("cell")
def cell_command(
    station_file: StationArgument = None,
    *,
    robot: Annotated[
        str, typer.Option(help="sim (the embedded controller simulator) or HOST:PORT.")
    ] = "sim",
    host: Annotated[str, typer.Option(help="Address the screens are served on.")] = "127.0.0.1",
    allow_host: Annotated[
        list[str] | None,
        typer.Option(
            metavar="NAME",
            help="A host name the screens are reached by, besides 127.0.0.1, localhost and "
            "--host (repeatable); requests naming any other are refused.",
        ),
    ] = None,
    port: Annotated[
        int, typer.Option(min=0, max=65535, help="Port the screens are served on.")
    ] = 8000,
    mode: Annotated[Mode, typer.Option(help="human, offline or online.")] = Mode.ONLINE,
    kits: Annotated[
        int | None,
        typer.Option(min=1, max=MAX_KITS, help="How many kits (default: the station's)."),
    ] = None,
    seed: Annotated[int, typer.Option(help="Seed of the random kit orders.")] = 0,
    db: DbOption = None,
    time_limit: Annotated[
        float,
        typer.Option(
            parser=number_in(0, MAX_TIME_LIMIT_SECONDS, above=True),
            metavar="SECONDS",
            help="Solver seconds per plan.",
        ),
    ] = LIVE_TIME_LIMIT,
    speed: Annotated[
        float,
        typer.Option(
            parser=number_in(0, MAX_SPEED_FACTOR, above=True),
            metavar="FACTOR",
            help="With --robot sim: how many times faster the robot picks.",
        ),
    ] = 1.0,
    press_guard: Annotated[
        float,
        typer.Option(
            min=0,
            max=MAX_PRESS_GUARD_SECONDS,
            help="Seconds after an instruction appears in which a press is ignored.",
        ),
    ] = DEFAULT_PRESS_GUARD,
    robot_timeout: Annotated[
        float,
        typer.Option(
            parser=number_in(0, MAX_PICK_SECONDS, above=True),
            metavar="SECONDS",
            help="How long the robot may be out of reach: before a new run starts, and in a "
            "run before the kit is planned without it.",
        ),
    ] = DEFAULT_ROBOT_TIMEOUT,
    store_patience: Annotated[
        float,
        typer.Option(
            parser=number_in(0, MAX_PICK_SECONDS, above=True),
            metavar="SECONDS",
            help="How long the run store may refuse to record (locked, busy) before the run "
            "is failed; meanwhile the run goes on and its records are held in order.",
        ),
    ] = DEFAULT_STORE_PATIENCE,
    autostart: Annotated[
        bool,
        typer.Option(
            "--autostart", help="Start the first kit at once, not when the worker presses START."
        ),
    ] = False,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="Start a new run instead of resuming the last one.")
    ] = False,
    exit_when_done: Annotated[
        bool, typer.Option("--exit-when-done", help="Stop when every kit is done.")
    ] = False,
    verbose: Annotated[bool, typer.Option("--verbose", "-v", help="Log every event.")] = False,
    durations: DurationsOption = None,
    worker_model: WorkerModelOption = None,
) -> None:
    """Run the live cell: the worker's screen and "done" button, the robot, the online plan."""
    from cokitting.cell.runner import CellOptions, EmbeddedRobot
    from cokitting.cell.setup import cell_setup, reachable
    from cokitting.cli.worker import chosen_durations, read_worker_model
    from cokitting.execution import SolverPlanner
    from cokitting.signals import status_of
    from cokitting.station import StationError
    from cokitting.store import RunStore, StoreError

    try:
        address = parse_robot(robot)
    except ValueError as exc:
        fail(str(exc))
    station = station_of(station_file)
    plans = chosen_durations(station, durations, worker_model)
    start = None if worker_model is None else read_worker_model(worker_model)
    try:
        setup = cell_setup(
            station,
            mode,
            kits=kits,
            seed=seed,
            press_guard=press_guard,
            durations=plans,
            worker_model=start,
            robot_timeout=robot_timeout,
            autostart=autostart,
            store_patience=store_patience,
        )
    except (StationError, ValueError) as exc:
        fail(str(exc))
    try:
        store = RunStore(db)
    except StoreError as exc:
        fail(str(exc))
    robot_option = address or EmbeddedRobot(reachable(station), station.rack.length, speed)
    options = CellOptions(
        robot=robot_option,
        host=host,
        port=port,
        fresh=fresh,
        allowed_hosts=tuple(allow_host or ()),
    )
    planner = SolverPlanner(station.simulation.solver, time_limit)
    _log_to_stderr(verbose)
    try:
        stopped = asyncio.run(_serve(setup, options, store, planner, exit_when_done))
    finally:
        store.close()
    if stopped is not None:
        raise typer.Exit(status_of(stopped))


async def _serve(
    setup: CellSetup,
    options: CellOptions,
    store: RunStore,
    planner: Planner,
    exit_when_done: bool,
) -> signal.Signals | None:
    """Serve until every kit is done (and then, unless told to exit, until stopped); the
    signal that stopped the cell, if one did. Ctrl-C and SIGTERM stop it cleanly: an
    unfinished run stays in the store, its stop noted with the signal and its lease given
    up, for the next `cokit cell` to resume at once. A start that cannot be (the port taken,
    the robot out of reach, the run driven by another coordinator) says why in one line and
    leaves no run behind."""
    from cokitting.cell.runner import CellStartError, EmbeddedRobot, LiveCell
    from cokitting.signals import LoopStop

    with LoopStop() as signals:
        stop = signals.stopped
        cell = LiveCell(setup, options, store, planner)
        if not isinstance(options.robot, EmbeddedRobot):
            address = options.robot
            wait = f"for at most {setup.robot_timeout:g} s"
            err.print(f"reaching the robot at {address.host}:{address.port} ({wait})", markup=False)
        try:
            await cell.start(stop)
        except CellStartError as exc:
            if signals.signum is not None:
                err.print(f"{exc} (by {signals.name})", markup=False)
                return signals.signum
            fail(str(exc))
        assert cell.coordinator is not None
        coordinator = cell.coordinator
        what = f"resumed run {cell.resumed}" if cell.resumed else f"run {coordinator.run_id}"
        robot = cell.options.robot
        where = "the embedded simulator" if isinstance(robot, EmbeddedRobot) else robot
        err.print(f"live cell: {what}, {len(cell.setup.kits)} kits, robot: {where}")
        if coordinator.learned is not None:
            from cokitting.cli.worker import say_if_nominal

            say_if_nominal(coordinator.learned, cell.setup.worker, cell.setup.station)
        out.print(f"worker's screen: {cell.url}/")
        out.print(f"supervisor:      {cell.url}/supervisor")
        _import_the_solver(planner)
        if coordinator.snapshot().awaiting_start:
            err.print("the kit starts when the worker presses START on the screen")
        try:
            await _until(stop, cell.wait())
            if coordinator.finished.is_set() and not stop.is_set():
                _summary(coordinator)
                if not exit_when_done:
                    err.print("the run is over; the screens stay up until Ctrl-C")
                    await _until(stop, cell.serve_forever())
        finally:
            await cell.close(signals.name)
        if signals.signum is not None:
            left = (
                f": run {coordinator.run_id} stays in the store, the next `cokit cell` resumes it"
            )
            done = coordinator.finished.is_set()
            err.print(f"stopped by {signals.name}{'' if done else left}", markup=False)
        return signals.signum


def _import_the_solver(planner: Planner) -> None:
    """Import the planner's backend on a thread of its own, now that the screens are up.

    OR-Tools (and the pandas it imports) take a quarter of a second of CPU, more than a
    second on a loaded machine; the worker's instruction does not wait for them, and by
    the time the worker confirms it the first plan finds them imported. (A failed import
    is tried again by that plan, which says why.) Not a daemon: a cell stopped at once
    waits for the import to end rather than stop the interpreter under it."""
    from cokitting.execution import SolverPlanner
    from cokitting.scheduling import backend

    if not isinstance(planner, SolverPlanner):
        return

    def load() -> None:
        with contextlib.suppress(Exception):
            backend(planner.solver)

    threading.Thread(target=load, name="import the solver").start()


async def _until(stop: asyncio.Event, awaitable: Coroutine[Any, Any, None]) -> None:
    """Wait for ``awaitable``, or for ``stop``, whichever comes first."""
    tasks = {asyncio.create_task(awaitable), asyncio.create_task(stop.wait())}
    _, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    for task in pending:
        task.cancel()


def _summary(coordinator: Coordinator) -> None:
    from cokitting.cell.views import Instruction

    view = coordinator.supervisor_view()
    if view.worker.instruction == Instruction.FAULT:
        err.print(f"[bold red]the run stopped:[/] {view.worker.message}")
        return
    out.print(f"run {coordinator.run_id}: {len(view.kits_done)} kits done")
    if view.productivity is not None:
        out.print(
            f"productivity Λ {view.productivity:.3f} objects/s "
            f"({60 * view.productivity:.1f}/min), strain E {view.strain:.2f}, "
            f"cost Δ {view.cost:.4f}; `cokit report {coordinator.run_id}` writes its report"
        )


@commands.command("robot-sim")
def robot_sim_command(
    station_file: StationArgument = None,
    host: Annotated[str, typer.Option(help="Address to listen on.")] = "127.0.0.1",
    port: Annotated[int, typer.Option(min=0, max=65535, help="Port to listen on.")] = ROBOT_PORT,
    speed: Annotated[
        float,
        typer.Option(
            parser=number_in(0, MAX_SPEED_FACTOR, above=True),
            metavar="FACTOR",
            help="How many times faster the robot picks.",
        ),
    ] = 1.0,
) -> None:
    """Run the robot controller simulator. Type Enter to press the worker's button; drop,
    garbage, mute, deaf, unmute, hold (refuse every pick NOT_READY), release to rehearse
    faults; status; quit."""
    from cokitting.cell.robot_sim import RobotSimulator
    from cokitting.cell.setup import reachable
    from cokitting.signals import status_of

    station = station_of(station_file)
    simulator = RobotSimulator(reachable(station), station.rack.length, time_scale=1 / speed)
    _log_to_stderr(True)
    stopped = asyncio.run(_robot_console(simulator, host, port))
    if stopped is not None:
        err.print(f"stopped by {stopped.name}", markup=False)
        raise typer.Exit(status_of(stopped))


async def _robot_console(simulator: RobotSimulator, host: str, port: int) -> signal.Signals | None:
    """Listen and take console commands until ``quit`` or a signal (Ctrl-C, SIGTERM),
    which closes the link first; the signal, if one stopped it."""
    from cokitting.signals import LoopStop

    with LoopStop() as signals:
        await _console(simulator, host, port, signals.stopped)
    return signals.signum


async def _console(simulator: RobotSimulator, host: str, port: int, stop: asyncio.Event) -> None:
    try:
        address = await simulator.start(host, port)
    except OSError as exc:
        fail(f"--host/--port: cannot listen on {host}:{port}: {exc.strerror or exc}")
    out.print(f"robot controller simulator on {address[0]}:{address[1]}", markup=False)
    err.print(
        "Enter: press the button · drop · garbage · mute · deaf · unmute · hold · release · "
        "status · quit"
    )
    loop = asyncio.get_running_loop()

    def command() -> None:
        line = sys.stdin.readline()
        if not line:
            loop.remove_reader(sys.stdin.fileno())  # no console: run until interrupted
            return
        match line.strip().lower():
            case "" | "b" | "button":
                simulator.press_button()
                err.print(f"button pressed ({simulator.presses})")
            case "drop":
                simulator.drop_client()
            case "garbage":
                simulator.send_raw("GARBAGE !!! 42")
            case "mute":
                simulator.stop_answering()
                err.print("not answering")
            case "deaf":
                simulator.stop_reading()
                err.print("not reading, still reporting")
            case "unmute":
                simulator.resume_answering()
                err.print("answering again")
            case "hold":
                simulator.refuse_picks()
                err.print("refusing every pick: NOT_READY")
            case "release":
                simulator.refuse_picks(None)
                err.print("taking picks again")
            case "status" | "s":
                err.print(simulator.status().encode(), markup=False)
            case "quit" | "q" | "exit":
                stop.set()
            case other:
                err.print(f"unknown command {other!r}", markup=False)

    with contextlib.suppress(OSError, ValueError, NotImplementedError):
        loop.add_reader(sys.stdin.fileno(), command)  # else: run until interrupted
    try:
        await stop.wait()
    finally:
        with contextlib.suppress(OSError, ValueError):
            loop.remove_reader(sys.stdin.fileno())
        await simulator.close()
