"""A robot controller simulator that speaks the robot protocol: the cell without hardware.

It plays the controller's PDL2 programs: a TCP server that takes one client, answers its
heartbeats, accepts a pick when idle and then moves the flange for ``D^r`` seconds (reach
the object, grasp, come back to the home end of the rack, place the object), and reports
its state, the flange's position and the worker's button. In a version 2 session it holds
the object before placing it until the client's ``PLACE`` (the box is ready); a version 1
controller (``versions=(1,)``) places at once. Picks are never interrupted, not even by a
lost connection. Faults can be injected on purpose (drop the client, send garbage, stop
answering, stop reading only) to rehearse them; a restart is a new simulator on the port.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Coroutine, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from cokitting.cell.lines import STREAM_LIMIT, read_line, send_line
from cokitting.cell.protocol import (
    NO_OBJECT,
    VERSIONS,
    Error,
    Hello,
    PickCommand,
    Ping,
    PlaceCommand,
    Pong,
    ProtocolError,
    Refusal,
    Refused,
    RobotState,
    Status,
    Welcome,
    parse_client,
)
from cokitting.cell.protocol import Accepted as AcceptedMessage

log = logging.getLogger(__name__)

#: Shares of a pick: reaching the object, grasping it, the way back (to the box, at the
#: home end), and placing the object; a hold before the place comes on top.
REACH, GRASP, BACK, PLACE = 0.45, 0.10, 0.35, 0.10
#: How long the simulated button stays down when pressed.
PRESS_SECONDS = 0.2


@dataclass(frozen=True)
class Reachable:
    """An object the simulated robot has a trajectory for: where it is, how long a pick takes."""

    x: float
    duration: float


@dataclass(frozen=True)
class Motion:
    """A pick under way: from ``start_x`` to the object at ``x`` and back home."""

    job: int
    object: str
    start_x: float
    x: float
    home_x: float
    started: float
    duration: float

    def position(self, now: float) -> float:
        """The flange's longitudinal position ``now`` seconds (loop time) into the pick."""
        share = min(max((now - self.started) / self.duration, 0.0), 1.0)
        if share < REACH:
            return self.start_x + (self.x - self.start_x) * share / REACH
        if share < REACH + GRASP:
            return self.x
        back = min((share - REACH - GRASP) / BACK, 1.0)
        return self.x + (self.home_x - self.x) * back


class RobotSimulator:
    """The simulated controller. ``time_scale`` multiplies every pick's duration."""

    def __init__(
        self,
        objects: Mapping[str, Reachable],
        home_x: float,
        *,
        name: str = "cokit-robot-sim",
        status_period: float = 0.1,
        time_scale: float = 1.0,
        versions: Sequence[int] = VERSIONS,
    ) -> None:
        if time_scale <= 0:
            raise ValueError(f"time_scale must be positive, got {time_scale}")
        self.versions = tuple(versions)  # the protocol versions it speaks
        self.session_version = 0  # of the client's session, 0 before a greeting
        self.objects = dict(objects)
        self.home_x = home_x
        self.name = name
        self.status_period = status_period
        self.time_scale = time_scale
        self.state = RobotState.IDLE
        self.job = 0
        self.object = NO_OBJECT
        self.presses = 0
        self.button = False
        self.picks_started = 0
        self.refusing: Refusal | None = None  # every pick is refused so, while set
        self.held: list[int] = []  # the jobs that waited above the box for a PLACE
        self.placed_at: dict[int, float] = {}  # when each job's object went in (Unix time)
        self._may_place: int | None = None  # the job whose PLACE came
        self._place = asyncio.Event()
        self._x = home_x
        self._motion: Motion | None = None
        self._motion_task: asyncio.Task[None] | None = None
        self._server: asyncio.Server | None = None
        self._writer: asyncio.StreamWriter | None = None
        self._client_task: asyncio.Task[None] | None = None
        self._answering = asyncio.Event()
        self._answering.set()
        self._reading = asyncio.Event()
        self._reading.set()
        self._changed = asyncio.Event()
        self._tasks: set[asyncio.Task[None]] = set()

    # Life cycle.

    async def start(self, host: str = "127.0.0.1", port: int = 0) -> tuple[str, int]:
        """Listen on ``host:port`` (0 picks a free port); returns the address it listens on."""
        self._server = await asyncio.start_server(
            self._accept, host, port, limit=STREAM_LIMIT, reuse_address=True
        )
        address = self._server.sockets[0].getsockname()
        log.info("robot simulator listening on %s:%s", address[0], address[1])
        return str(address[0]), int(address[1])

    async def close(self) -> None:
        """Stop listening, close the client's connection and end every task."""
        if self._server is not None:
            self._server.close()
        self._drop_writer()
        self._answering.set()  # a hung program must see the connection close, too
        for task in [t for t in (self._motion_task, *self._tasks) if t]:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
        if self._client_task is not None:
            with contextlib.suppress(ConnectionError):
                await self._client_task
        if self._server is not None:
            await self._server.wait_closed()

    # What the controller reports.

    @property
    def x(self) -> float:
        if self._motion is not None:
            return self._motion.position(asyncio.get_running_loop().time())
        return self._x

    def status(self) -> Status:
        return Status(
            state=self.state,
            job=self.job,
            object=self.object,
            x=round(self.x, 4),
            button=self.button,
            presses=self.presses,
        )

    @property
    def connected(self) -> bool:
        return self._writer is not None and not self._writer.is_closing()

    # The worker's button and the faults one can inject.

    def press_button(self) -> None:
        """The worker presses the button wired to the controller."""
        self.presses += 1
        self.button = True
        self._changed.set()
        self._spawn(self._release_button())

    def drop_client(self) -> None:
        """Close the client's connection, as a cable pulled out would."""
        log.info("robot simulator: dropping the client")
        self._drop_writer()

    def send_raw(self, line: str) -> None:
        """Send any line, valid or not (to rehearse a controller that sends garbage)."""
        if self._writer is not None:
            self._writer.write(line.encode("ascii", "replace") + b"\n")

    def refuse_picks(self, reason: Refusal | None = Refusal.NOT_READY) -> None:
        """Refuse every new pick with ``reason`` (``NOT_READY``: the drives are off, an
        emergency stop, a hold), or, with None, take picks again."""
        self.refusing = reason

    def stop_answering(self) -> None:
        """Stop reading and writing, as a hung communication program would; picks go on."""
        self._answering.clear()

    def stop_reading(self) -> None:
        """Lose the client's lines but keep reporting the status, as a hung reader beside
        a live status task would: heartbeats and picks go unanswered."""
        self._reading.clear()

    def resume_answering(self) -> None:
        """Read and write again, after `stop_answering` or `stop_reading`."""
        self._answering.set()
        self._reading.set()
        self._changed.set()

    # The communication program.

    async def _accept(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self._drop_writer()  # a new client replaces the old one, whose handler then ends
        task = asyncio.current_task()
        assert task is not None
        self._client_task = task
        self._writer = writer
        log.info("robot simulator: client connected")
        reporters: list[asyncio.Task[None]] = []
        try:
            await self._serve(reader, writer, reporters)
        except (ConnectionError, asyncio.IncompleteReadError):
            pass
        finally:
            for reporter in reporters:
                reporter.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await reporter
            if self._writer is writer:
                self._drop_writer()
            if self._client_task is task:
                self._client_task = None
            log.info("robot simulator: client gone")

    async def _serve(
        self,
        reader: asyncio.StreamReader,
        writer: asyncio.StreamWriter,
        reporters: list[asyncio.Task[None]],
    ) -> None:
        """Answer the client's lines; once it is greeted, report the status (``reporters``
        gets the task that does, for the caller to end)."""
        greeted = False
        while True:
            await self._answering.wait()
            raw = await read_line(reader)
            if raw is None:
                return
            await self._answering.wait()
            if not self._reading.is_set():
                continue  # the hung reader: the line is lost
            try:
                message = parse_client(raw, self.session_version or max(self.versions))
            except ProtocolError as exc:
                log.warning("robot simulator: refused %s", exc)
                send_line(writer, Error(reason="BAD_LINE").encode())
                continue
            if isinstance(message, Hello):
                if message.version not in self.versions:
                    send_line(writer, Error(reason="VERSION").encode())
                    await writer.drain()
                    return
                self.session_version = message.version
                send_line(writer, Welcome(version=message.version, name=self.name).encode())
                send_line(writer, self.status().encode())
                if not greeted:  # nothing is reported before the greeting
                    greeted = True
                    reporters.append(asyncio.create_task(self._report(writer)))
            elif not greeted:
                send_line(writer, Error(reason="NO_HELLO").encode())
            elif isinstance(message, Ping):
                send_line(writer, Pong(nonce=message.nonce).encode())
            elif isinstance(message, PickCommand):
                send_line(writer, self._pick(message).encode())
                send_line(writer, self.status().encode())
            elif isinstance(message, PlaceCommand):
                self._allow_place(message.job)
            await writer.drain()

    async def _report(self, writer: asyncio.StreamWriter) -> None:
        """Send the status on every change and at least every ``status_period``."""
        self._changed.clear()  # what changed before the greeting is in its status
        while True:
            with contextlib.suppress(TimeoutError):
                async with asyncio.timeout(self.status_period):
                    await self._changed.wait()
            self._changed.clear()
            await self._answering.wait()
            send_line(writer, self.status().encode())

    def _pick(self, command: PickCommand) -> AcceptedMessage | Refused:
        if command.job == self.job and command.object == self.object:
            return AcceptedMessage(job=command.job, object=command.object)  # a resend
        if self.refusing is not None:
            return Refused(job=command.job, reason=self.refusing)
        if self.state == RobotState.PICKING:
            return Refused(job=command.job, reason=Refusal.BUSY)
        if command.job <= self.job:
            return Refused(job=command.job, reason=Refusal.STALE_JOB)
        target = self.objects.get(command.object)
        if target is None:
            return Refused(job=command.job, reason=Refusal.UNKNOWN_OBJECT)
        loop = asyncio.get_running_loop()
        self._motion = Motion(
            job=command.job,
            object=command.object,
            start_x=self.x,
            x=target.x,
            home_x=self.home_x,
            started=loop.time(),
            duration=target.duration * self.time_scale,
        )
        self.state, self.job, self.object = RobotState.PICKING, command.job, command.object
        self.picks_started += 1
        self._motion_task = asyncio.create_task(self._move(self._motion))
        log.info("robot simulator: job %d, picking %s", command.job, command.object)
        return AcceptedMessage(job=command.job, object=command.object)

    def _allow_place(self, job: int) -> None:
        """The client's PLACE: the object of ``job`` may go in (one of another job is stale)."""
        if job == self.job and self.state in (RobotState.PICKING, RobotState.HOLDING):
            self._may_place = job
            self._place.set()
        else:
            log.info("robot simulator: PLACE %d ignored, the pick is job %d", job, self.job)

    async def _move(self, motion: Motion) -> None:
        await asyncio.sleep(motion.duration * (REACH + GRASP + BACK))
        if self.session_version >= 2 and self._may_place != motion.job:
            self.state = RobotState.HOLDING
            self.held.append(motion.job)
            self._changed.set()
            log.info("robot simulator: job %d, holding %s above the box", motion.job, motion.object)
            while self._may_place != motion.job:
                self._place.clear()
                await self._place.wait()
            self.state = RobotState.PICKING
            self._changed.set()
        await asyncio.sleep(motion.duration * PLACE)
        self.placed_at[motion.job] = time.time()
        self._x = motion.home_x
        self._motion = None
        self.state = RobotState.DONE
        self._changed.set()
        log.info("robot simulator: job %d, done with %s", motion.job, motion.object)

    async def _release_button(self) -> None:
        await asyncio.sleep(PRESS_SECONDS)
        self.button = False
        self._changed.set()

    def _spawn(self, coroutine: Coroutine[Any, Any, None]) -> None:
        task = asyncio.create_task(coroutine)
        self._tasks.add(task)
        task.add_done_callback(self._tasks.discard)

    def _drop_writer(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
