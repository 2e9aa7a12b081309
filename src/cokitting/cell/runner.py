"""The whole live cell in one process: the coordinator, its web server, the robot link, and,
with the embedded simulator, the robot controller too. `cokit cell` runs it; the tests and
the benchmark run the same thing.

It starts in an order that leaves nothing behind when it cannot: the web port is bound,
the run to resume is looked up (and refused if another coordinator drives it), the robot
is reached, and only then is a run created (or resumed) and the screens served. A failed
start raises `CellStartError`, one sentence.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
import time
from dataclasses import dataclass, field

import uvicorn

from cokitting.cell.coordinator import Coordinator, interrupt, latest_live_run
from cokitting.cell.driver import DriverTiming, RobotDriver
from cokitting.cell.link import RobotLink
from cokitting.cell.resume import ResumeError
from cokitting.cell.robot_sim import Reachable, RobotSimulator
from cokitting.cell.setup import CellSetup
from cokitting.cell.web.app import create_app
from cokitting.cell.web.charts import ChartDrawer
from cokitting.cell.web.guard import WebAccess
from cokitting.execution import Planner
from cokitting.store import LeaseHeldError, Owner, RunStore, StoreError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RobotAddress:
    host: str
    port: int


@dataclass(frozen=True)
class EmbeddedRobot:
    """Start the controller simulator in the cell's process; ``speed`` divides pick times."""

    reachable: dict[str, Reachable]
    home_x: float
    speed: float = 1.0
    status_period: float = 0.1


@dataclass(frozen=True)
class CellOptions:
    """Where the cell serves its screens, where its robot is, and how it starts."""

    robot: RobotAddress | EmbeddedRobot
    host: str = "127.0.0.1"
    port: int = 8000
    fresh: bool = False  # do not resume the station's unfinished live run
    timing: DriverTiming = field(default_factory=DriverTiming)
    allowed_hosts: tuple[str, ...] = ()  # host names the screens are reached by, besides
    # the loopback's and ``host``


def listening_socket(host: str, port: int) -> socket.socket:
    """A bound TCP socket for the web server; `OSError` says why when it cannot be had."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
    except OSError:
        sock.close()
        raise
    sock.set_inheritable(True)
    return sock


class CellStartError(RuntimeError):
    """The cell cannot start; the message says why in one sentence, naming the option."""


async def reach(link: RobotLink, seconds: float, stop: asyncio.Event | None = None) -> bool:
    """Whether the link comes up within ``seconds`` (and before ``stop`` is set)."""
    deadline = time.monotonic() + seconds
    while not link.connected:
        if time.monotonic() >= deadline or (stop is not None and stop.is_set()):
            return False
        await asyncio.sleep(0.02)
    return True


def _held(error: LeaseHeldError) -> str:
    return f"{error}: stop that coordinator, or start again once its lease has run out"


def _not_begun(error: StoreError | ResumeError, resume: int | None) -> str:
    """Why the run (``resume``: the one to resume, if any) could not be begun or resumed."""
    if isinstance(error, LeaseHeldError):
        return _held(error)
    if isinstance(error, ResumeError):
        return f"cannot resume the station's last run: {error}; start anew with --fresh"
    if resume is None:
        return f"--db: {error}; no run was started"
    return f"--db: {error}; run {resume} stays in the store (--fresh starts anew without it)"


class LiveCell:
    """Start with `start`, then `close`; `url` is where the worker's screen is."""

    def __init__(
        self,
        setup: CellSetup,
        options: CellOptions,
        store: RunStore,
        planner: Planner,
        owner: Owner | None = None,
    ) -> None:
        self.setup = setup
        self.options = options
        self.store = store
        self.planner = planner
        self.owner = owner or Owner.this_process()
        self.simulator: RobotSimulator | None = None
        self.driver: RobotDriver | None = None
        self.coordinator: Coordinator | None = None
        self.server: uvicorn.Server | None = None
        self.resumed: int | None = None
        self.charts = ChartDrawer()
        self._serving: asyncio.Task[None] | None = None

    @property
    def url(self) -> str:
        assert self.server is not None and self.server.servers
        host, port = self.server.servers[0].sockets[0].getsockname()[:2]
        return f"http://{host}:{port}"

    async def start(self, stop: asyncio.Event | None = None) -> None:
        """Bind the port, look up the run, reach the robot, then begin (or resume) the run
        and serve; `CellStartError` (nothing left behind) when one of them cannot be, or
        when ``stop`` is set (Ctrl-C, SIGTERM) while the robot is waited for."""
        options = self.options
        try:
            sock = listening_socket(options.host, options.port)
        except OSError as exc:
            reason = exc.strerror or str(exc)
            raise CellStartError(
                f"--host/--port: cannot serve on {options.host}:{options.port}: {reason}"
            ) from None
        try:
            await self._start(sock, stop)
        except BaseException:
            sock.close()
            await self.close()
            raise

    async def _start(self, sock: socket.socket, stop: asyncio.Event | None) -> None:
        address = await self._robot_address()
        try:
            resume = await asyncio.to_thread(self._run_to_resume)
        except LeaseHeldError as exc:
            raise CellStartError(_held(exc)) from None
        except StoreError as exc:
            raise CellStartError(f"--db: {exc}") from None
        self.resumed = resume
        self.driver = RobotDriver(address.host, address.port, self.options.timing)
        self.driver.start()
        wait = self.setup.robot_timeout
        if resume is not None:  # a run under way goes on, with the robot or without
            wait = min(wait, self.options.timing.connect_timeout)
        reached = await reach(self.driver, wait, stop)
        if stop is not None and stop.is_set():
            kept = "no run was started" if resume is None else f"run {resume} stays in the store"
            raise CellStartError(f"stopped while the robot was waited for; {kept}")
        if not reached and resume is None:
            raise CellStartError(
                f"--robot: cannot reach the robot at {address.host}:{address.port} within "
                f"{wait:g} s ({self.driver.stats.problem}); no run was started"
            )
        self.coordinator = Coordinator(
            self.setup, self.driver, self.store, self.planner, resume=resume, owner=self.owner
        )
        try:
            await self.coordinator.start()
        except (StoreError, ResumeError) as exc:
            self.coordinator = None
            raise CellStartError(_not_begun(exc, resume)) from None
        access = WebAccess(self.options.host, self.options.allowed_hosts)
        config = uvicorn.Config(
            create_app(self.coordinator, access, self.charts),
            host=self.options.host,
            port=self.options.port,
            log_level="warning",
            timeout_graceful_shutdown=1,
            lifespan="off",
        )
        self.server = uvicorn.Server(config)
        self.charts.start()  # in the background, at a lower priority
        self._serving = asyncio.create_task(self.server.serve(sockets=[sock]), name="web")
        while not self.server.started:
            if self._serving.done():
                await self._serving  # it failed: raise its error
                raise CellStartError(
                    f"--host/--port: the web server on {self.options.host}:"
                    f"{self.options.port} stopped"
                )
            await asyncio.sleep(0.02)

    async def _robot_address(self) -> RobotAddress:
        robot = self.options.robot
        if not isinstance(robot, EmbeddedRobot):
            return robot
        self.simulator = RobotSimulator(
            robot.reachable,
            robot.home_x,
            time_scale=1 / robot.speed,
            status_period=robot.status_period,
        )
        host, port = await self.simulator.start("127.0.0.1", 0)
        return RobotAddress(host, port)

    def _run_to_resume(self) -> int | None:
        """The station's unfinished live run, unless a fresh one is asked for (which marks
        it interrupted); `LeaseHeldError` when another coordinator drives it."""
        run = latest_live_run(self.store, self.setup.station)
        if run is None:
            return None
        now = time.time()
        lease = self.store.lease(run, now)
        if lease is not None and not lease.held_by(self.owner):
            raise LeaseHeldError(run, lease, now)
        if self.options.fresh:
            interrupt(self.store, run, "a fresh run was started instead", self.owner, now)
            return None
        return run

    async def wait(self) -> None:
        """Until every kit is done (or the run stopped on a fault), or the server stops."""
        assert self.coordinator is not None and self._serving is not None
        finished = asyncio.create_task(self.coordinator.finished.wait())
        await asyncio.wait({finished, self._serving}, return_when=asyncio.FIRST_COMPLETED)
        finished.cancel()

    async def serve_forever(self) -> None:
        assert self._serving is not None
        await asyncio.shield(self._serving)

    async def close(self, stopped_by: str = "") -> None:
        """Stop serving, then the coordinator (``stopped_by``: the signal that stopped the
        cell, for its note), the link and the simulator."""
        if self.server is not None:
            self.server.should_exit = True
        if self._serving is not None:
            with contextlib.suppress(asyncio.CancelledError):
                await self._serving
        if self.coordinator is not None:
            await self.coordinator.close(stopped_by)
        elif self.driver is not None:
            await self.driver.close()
        if self.simulator is not None:
            await self.simulator.close()
        self.charts.close()
