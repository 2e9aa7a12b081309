"""The robot driver: CoKitting's TCP client of the robot controller.

It keeps the link up (heartbeats, a watchdog, reconnection with back-off), validates every
line the controller sends, and turns the controller's reports into events for the
coordinator (`link`): the robot accepted or finished a pick, the flange moved, the worker
pressed the button, the link went up or down. A malformed or unexpected line is logged and
refused: it changes nothing and never makes the robot move. The only line that moves the
robot is a `PickCommand`, sent when the coordinator asks for a pick (and sent again, with
the same job number, after a reconnection if the controller never got it).
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import logging
from dataclasses import dataclass

from cokitting.cell.lines import STREAM_LIMIT, read_line, send_line
from cokitting.cell.link import (
    ButtonPressed,
    FlangeMoved,
    LinkDown,
    LinkEvent,
    LinkStats,
    LinkUp,
    RefusedLine,
    RobotAccepted,
    RobotBusyError,
    RobotFinished,
    RobotRefused,
)
from cokitting.cell.protocol import (
    VERSION,
    Accepted,
    ControllerMessage,
    Error,
    Hello,
    PickCommand,
    Ping,
    Pong,
    ProtocolError,
    Refusal,
    Refused,
    RobotState,
    Status,
    Welcome,
    parse_controller,
    valid_object_id,
)

log = logging.getLogger(__name__)

#: Positions closer than this are the same position (half a millimetre).
X_RESOLUTION = 0.0005


@dataclass(frozen=True)
class DriverTiming:
    """Seconds. The link is dead when no valid line came for ``timeout``."""

    heartbeat: float = 0.5
    timeout: float = 2.0
    connect_timeout: float = 2.0
    reconnect_min: float = 0.2
    reconnect_max: float = 2.0
    retry: float = 0.5  # before asking again for a pick refused as BUSY or NOT_READY


@dataclass
class PendingPick:
    job: int
    object: str
    sent: bool = False
    accepted: bool = False


class LinkLostError(Exception):
    """The connection is to be dropped and made again."""


class RobotDriver:
    """The `RobotLink` over TCP: connects to ``host:port`` and keeps connecting until
    `close`; events go to ``events``."""

    def __init__(self, host: str, port: int, timing: DriverTiming | None = None) -> None:
        self.host = host
        self.port = port
        self.timing = timing or DriverTiming()
        self.events: asyncio.Queue[LinkEvent] = asyncio.Queue()
        self.stats = LinkStats()
        self.status: Status | None = None
        self.controller: str | None = None
        self._pending: PendingPick | None = None
        self._last_job = 0
        self._last_finished = 0
        self._presses: int | None = None
        self._x: float | None = None
        self._writer: asyncio.StreamWriter | None = None
        self._ready = False
        self._nonce = itertools.count(1)
        self._last_ping = 0
        self._last_pong = 0.0
        self._pick_sent_at: float | None = None
        self._task: asyncio.Task[None] | None = None
        self._retry_task: asyncio.Task[None] | None = None

    # The coordinator's side.

    def start(self) -> None:
        if self._task is None:
            self._task = asyncio.create_task(self._run(), name="robot-driver")

    async def close(self) -> None:
        for task in (self._task, self._retry_task):
            if task is not None:
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
        self._task = self._retry_task = None
        self._close_writer()

    @property
    def connected(self) -> bool:
        return self._ready

    @property
    def next_job(self) -> int:
        """The number the next `pick` gets while the link is up (final once synchronised
        with the controller's last job)."""
        return self._last_job + 1

    @property
    def pending(self) -> PendingPick | None:
        """The pick asked for and not finished yet."""
        return self._pending

    def pick(self, object_id: str) -> int:
        """Ask the robot to pick ``object_id``; the job number is returned at once.

        The pick is sent now if the link is up, otherwise as soon as it is.
        """
        if self._pending is not None:
            raise RobotBusyError(
                f"object {object_id}: job {self._pending.job} ({self._pending.object}) "
                "has not finished"
            )
        if not valid_object_id(object_id):
            raise ValueError(f"object id {object_id!r} cannot be sent to the robot")
        self._last_job += 1
        self._pending = PendingPick(self._last_job, object_id)
        if self._ready:
            self._send_pick()
        return self._pending.job

    def adopt(self, job: int, object_id: str) -> None:
        """Take over a pick asked for before a restart, so that its end is reported."""
        if self._pending is not None:
            raise RobotBusyError(f"job {self._pending.job} is already pending")
        self._pending = PendingPick(job, object_id, sent=True)
        self._last_job = max(self._last_job, job)

    # The connection.

    async def _run(self) -> None:
        delay = self.timing.reconnect_min
        while True:
            reason = "connection closed"
            try:
                async with asyncio.timeout(self.timing.connect_timeout):
                    reader, writer = await asyncio.open_connection(
                        self.host, self.port, limit=STREAM_LIMIT
                    )
            except (OSError, TimeoutError) as exc:
                self._trouble(f"cannot connect to {self.host}:{self.port}: {exc or 'timed out'}")
                await asyncio.sleep(delay)
                delay = min(delay * 2, self.timing.reconnect_max)
                continue
            self._writer = writer
            try:
                await self._session(reader, writer)
            except LinkLostError as exc:
                reason = str(exc)
            except (ConnectionError, OSError) as exc:
                reason = f"connection error: {exc}"
            finally:
                was_ready = self._ready
                self._ready = False
                self._close_writer()
            if was_ready:
                self._trouble(f"link down: {reason}")
                await self.events.put(LinkDown(reason))
                delay = self.timing.reconnect_min
            else:
                self._trouble(f"handshake failed: {reason}")
            await asyncio.sleep(delay)
            delay = min(delay * 2, self.timing.reconnect_max)

    async def _session(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        send_line(writer, Hello(version=VERSION).encode())
        first = await self._handshake(reader)
        self._synchronise(first)
        self.stats.connections += 1
        self.stats.problem = ""
        self._ready = True
        self._last_pong = asyncio.get_running_loop().time()
        self._pick_sent_at = None
        log.info("robot link up: %s", self.controller)
        await self.events.put(LinkUp(self.controller or "?"))
        pending = self._pending
        if pending is not None and pending.sent and first.job > pending.job:
            await self._lost(pending, first.job)
        elif pending is not None and (not pending.sent or first.job < pending.job):
            self._send_pick()
        await self._on_status(first)
        heartbeat = asyncio.create_task(self._heartbeat(writer))
        try:
            while True:
                message = await self._next_message(reader, self.timing.timeout)
                await self._handle(message)
                self._check_answers()
        finally:
            heartbeat.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await heartbeat

    async def _handshake(self, reader: asyncio.StreamReader) -> Status:
        """Wait for the controller's `Welcome`, then return its first `Status`; lines
        before the `Welcome` are refused, and all of it must come within the connect
        timeout."""
        limit = self.timing.connect_timeout
        try:
            async with asyncio.timeout(limit):
                while True:
                    welcome = await self._next_message(reader, limit)
                    if isinstance(welcome, Error):
                        raise LinkLostError(f"controller refused the handshake: {welcome.reason}")
                    if isinstance(welcome, Welcome):
                        break
                    self._refuse(welcome.encode(), f"expected HELLO {VERSION} first")
                if welcome.version != VERSION:
                    raise LinkLostError(
                        f"controller speaks version {welcome.version}, not {VERSION}"
                    )
                self.controller = welcome.name
                while True:
                    first = await self._next_message(reader, limit)
                    if isinstance(first, Status):
                        return first
                    self._refuse(first.encode(), "expected the first STATUS")
        except TimeoutError:
            raise LinkLostError(f"no HELLO and STATUS within {limit:g} s") from None

    async def _next_message(
        self, reader: asyncio.StreamReader, timeout: float
    ) -> ControllerMessage:
        """The next valid line; invalid ones are refused and do not count as an answer."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while True:
            remaining = deadline - loop.time()
            if remaining <= 0:
                raise LinkLostError(f"no answer for {timeout:g} s")
            try:
                async with asyncio.timeout(remaining):
                    raw = await read_line(reader)
            except TimeoutError:
                raise LinkLostError(f"no answer for {timeout:g} s") from None
            if raw is None:
                raise LinkLostError("controller closed the connection")
            try:
                return parse_controller(raw)
            except ProtocolError as exc:
                self._refuse(exc.line, exc.reason)

    async def _heartbeat(self, writer: asyncio.StreamWriter) -> None:
        while True:
            await asyncio.sleep(self.timing.heartbeat)
            self._last_ping = next(self._nonce) % 1_000_000_000
            send_line(writer, Ping(nonce=self._last_ping).encode())

    def _check_answers(self) -> None:
        """A controller that sends its status but does not read ours is no link: no `Pong`
        for the timeout, or no answer to a `PickCommand`, and the link is dropped (and made
        again, which sends the pick again if the controller never got it)."""
        now = asyncio.get_running_loop().time()
        limit = self.timing.timeout
        if now - self._last_pong > limit:
            raise LinkLostError(f"no PONG for {limit:g} s: the controller is not reading")
        if self._pick_sent_at is not None and now - self._pick_sent_at > limit:
            job = self._pending.job if self._pending else "?"
            raise LinkLostError(f"no answer to PICK {job} for {limit:g} s")

    def _close_writer(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    # What the controller says.

    def _synchronise(self, status: Status) -> None:
        """Take the controller's job numbering and button counter from its first status.

        A pick asked for while the link was down and never sent is renumbered after the
        controller's last job, so that the controller does not refuse it as stale.
        """
        self._last_job = max(self._last_job, status.job)
        pending = self._pending
        if pending is not None and not pending.sent and pending.job <= status.job:
            self._last_job += 1
            pending.job = self._last_job
        if self._presses is None or status.presses < self._presses:
            self._presses = status.presses  # first contact, or the controller restarted

    async def _handle(self, message: ControllerMessage) -> None:
        if isinstance(message, Status):
            await self._on_status(message)
        elif isinstance(message, Accepted):
            await self._on_accepted(message)
        elif isinstance(message, Refused):
            await self._on_refused(message)
        elif isinstance(message, Error):
            log.error("the controller refused a line of ours: %s", message.reason)
        elif isinstance(message, Pong):
            if 0 < message.nonce <= self._last_ping:
                self._last_pong = asyncio.get_running_loop().time()
            else:
                self._refuse(message.encode(), "no such PING was sent")
        else:
            self._refuse(message.encode(), "unexpected after the handshake")

    async def _on_status(self, status: Status) -> None:
        pending = self._pending
        if status.state != RobotState.IDLE and status.job > self._last_job:
            self._refuse(status.encode(), f"job {status.job} was never asked for")
            return
        if pending is not None and status.job == pending.job:
            if status.object != pending.object:
                self._refuse(status.encode(), f"job {pending.job} is object {pending.object}")
                return
            if not pending.accepted:
                await self._accepted(pending)
            if status.state == RobotState.DONE:
                self._pending = None
                self._last_finished = pending.job
                log.debug("robot done: job %d, object %s", pending.job, pending.object)
                await self.events.put(RobotFinished(pending.job, pending.object))
        elif status.state == RobotState.PICKING:
            self._refuse(status.encode(), f"job {status.job} is not the pick under way")
            return
        self.status = status
        if self._x is None or abs(status.x - self._x) >= X_RESOLUTION:
            self._x = status.x
            await self.events.put(FlangeMoved(status.x))
        if self._presses is not None and status.presses != self._presses:
            if status.presses > self._presses:
                await self.events.put(ButtonPressed(status.presses))
            self._presses = status.presses

    async def _on_accepted(self, message: Accepted) -> None:
        pending = self._pending
        if pending is None or pending.job != message.job or pending.object != message.object:
            if message.job > self._last_finished or pending is not None:
                self._refuse(message.encode(), "no such pick is pending")
            return
        if not pending.accepted:
            await self._accepted(pending)

    async def _accepted(self, pending: PendingPick) -> None:
        pending.accepted = True
        self._pick_sent_at = None
        log.debug("robot picking: job %d, object %s", pending.job, pending.object)
        await self.events.put(RobotAccepted(pending.job, pending.object))

    async def _on_refused(self, message: Refused) -> None:
        pending = self._pending
        if pending is None or pending.job != message.job or pending.accepted:
            self._refuse(message.encode(), "no such pick is waiting for an answer")
            return
        log.warning("robot refused job %d (%s): %s", pending.job, pending.object, message.reason)
        self._pick_sent_at = None
        if message.reason == Refusal.STALE_JOB:
            self._last_job = max(self._last_job, self.status.job if self.status else 0) + 1
            pending.job = self._last_job
            self._send_pick()
        elif message.reason in (Refusal.BUSY, Refusal.NOT_READY):
            self._retry_task = asyncio.create_task(self._retry(pending))
        else:
            self._pending = None
            await self.events.put(RobotRefused(pending.job, pending.object, message.reason))

    async def _lost(self, pending: PendingPick, controller_job: int) -> None:
        """The controller moved past a pick of ours without reporting its end (another
        client used it): whether the robot made the pick cannot be known."""
        self._pending = None
        reason = f"the controller is at job {controller_job}, past job {pending.job}"
        log.error("robot: job %d (%s) lost: %s", pending.job, pending.object, reason)
        await self.events.put(RobotRefused(pending.job, pending.object, reason))

    async def _retry(self, pending: PendingPick) -> None:
        await asyncio.sleep(self.timing.retry)
        if self._pending is pending and not pending.accepted and self._ready:
            self._send_pick()

    def _send_pick(self) -> None:
        assert self._pending is not None
        if self._writer is not None:
            line = PickCommand(job=self._pending.job, object=self._pending.object).encode()
            log.debug("robot: %s", line)
            send_line(self._writer, line)
            self._pending.sent = True
            self._pick_sent_at = asyncio.get_running_loop().time()

    def _trouble(self, problem: str) -> None:
        """Note why the link is not up; said once on the log, not on every retry."""
        if problem != self.stats.problem:
            log.warning("robot: %s", problem)
        self.stats.problem = problem

    def _refuse(self, line: str, reason: str) -> None:
        """Log and count a line that changes nothing; a repeated reason is logged once."""
        self.stats.refused += 1
        repeated = bool(self.stats.last_refused) and self.stats.last_refused[-1].reason == reason
        self.stats.last_refused.append(RefusedLine(line, reason))
        log.log(
            logging.DEBUG if repeated else logging.WARNING,
            "refused a line from the robot (%s): %r",
            reason,
            line,
        )
