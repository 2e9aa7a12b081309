"""The robot driver: CoKitting's TCP client of the robot controller.

It keeps the link up (heartbeats, a watchdog, reconnection with back-off), validates every
line the controller sends, and turns the controller's reports into events for the
coordinator (`link`): the robot accepted or finished a pick, holds above the box, the
flange moved, the worker pressed the button, the link went up or down. A malformed or
unexpected line is logged and refused: it changes nothing and never makes the robot move.
The lines that move the robot are a `PickCommand`, sent when the coordinator asks for a
pick (and sent again, with the same job number, after a reconnection if the controller
never got it), and, in version 2, a `PlaceCommand` once the box is ready.

A pick the controller took and then no longer knows (it restarted mid-pick) is never sent
again: the robot may have made part of it. It is reported (`RobotForgot`) for the
supervisor to say whether the object reached the box (docs/robot-protocol.md, *Restarts*).

The driver speaks the newest version first (``HELLO 2``); a controller that answers
``ERROR VERSION`` is spoken to in the next older one, at once.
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
    RobotAccepted,
    RobotDeclined,
    RobotFinished,
    RobotForgot,
    RobotHolding,
    RobotRefused,
    check_adopt,
    check_pick,
)
from cokitting.cell.protocol import (
    MAX_INT,
    VERSIONS,
    Accepted,
    ControllerMessage,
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
    parse_controller,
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
    """A pick asked for and not finished; ``place``: the box is ready for its object."""

    job: int
    object: str
    sent: bool = False
    accepted: bool = False
    place: bool = True
    holding: bool = False  # the controller reported it holding above the box
    declined: str = ""  # why the controller refused it last, for now (BUSY, NOT_READY)
    place_sent_at: float | None = None
    checked: bool = True  # against the controller's status (an adopted pick: not yet)


class LinkLostError(Exception):
    """The connection is to be dropped and made again."""


class _OlderVersionError(LinkLostError):
    """The controller speaks an older version: connect again at once, in that one."""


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
        self._versions: tuple[int, ...] = VERSIONS  # to try, the first one first
        self.version = 0  # the session's protocol version; 0 while the link is down
        self._reported_job: int | None = None  # the last job the controller reported
        self._last_job = 0
        self._last_finished = 0
        self._presses: int | None = None
        self._x: float | None = None
        self._writer: asyncio.StreamWriter | None = None
        self._ready = False
        self._nonce = itertools.count(1)
        self._last_ping = 0
        self._last_answered = 0  # the latest PING answered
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

    @property
    def holds(self) -> bool:
        """The controller waits above the box until `place` (a version 2 session)."""
        return self._ready and self.version >= 2

    @property
    def _busy_with(self) -> tuple[int, str] | None:
        """The pending pick as (job, object), for the refusals of `pick` and `adopt`."""
        return None if self._pending is None else (self._pending.job, self._pending.object)

    def pick(self, object_id: str, *, place: bool = True) -> int:
        """Ask the robot to pick ``object_id``; the job number is returned at once.

        The pick is sent now if the link is up, otherwise as soon as it is; ``place``: the
        box is ready for the object (else the robot holds above it until `place`).
        """
        check_pick(object_id, self._busy_with)
        self._last_job += 1
        self._pending = PendingPick(self._last_job, object_id, place=place)
        if self._ready:
            self._send_pick()
        return self._pending.job

    def place(self) -> None:
        """The box is ready: the pending pick's object may go in."""
        pending = self._pending
        if pending is not None and not pending.place:
            pending.place = True
            if pending.sent and self._ready:
                self._send_place()

    def adopt(
        self, job: int, object_id: str, *, accepted: bool = False, place: bool = True
    ) -> None:
        """Take over a pick asked for before a restart, so that its end is reported;
        ``accepted``: the controller had taken it."""
        check_adopt(self._busy_with)
        self._pending = PendingPick(
            job, object_id, sent=True, accepted=accepted, place=place, checked=False
        )
        self._last_job = max(self._last_job, job)

    def forget(self) -> None:
        """Stop waiting for the pending pick (the supervisor said how it ended)."""
        self._pending = None
        self._pick_sent_at = None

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
            fallback = False
            try:
                await self._session(reader, writer)
            except _OlderVersionError as exc:
                reason, fallback = str(exc), True
            except LinkLostError as exc:
                reason = str(exc)
            except (ConnectionError, OSError) as exc:
                reason = f"connection error: {exc}"
            finally:
                was_ready = self._ready
                self._ready = False
                self.version = 0
                self._close_writer()
            if was_ready:
                self._trouble(f"link down: {reason}")
                await self.events.put(LinkDown(reason))
                delay = self.timing.reconnect_min
            else:
                self._trouble(f"handshake failed: {reason}")
            if fallback:
                continue  # at once, in the older version
            self._versions = VERSIONS
            await asyncio.sleep(delay)
            delay = min(delay * 2, self.timing.reconnect_max)

    async def _session(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        version = self._versions[0]
        send_line(writer, Hello(version=version).encode())
        first = await self._handshake(reader, version)
        restarted = self._restarted(first)
        self._synchronise(first)
        self.version = version
        self.stats.connected()
        self._ready = True
        self._last_pong = asyncio.get_running_loop().time()
        self._pick_sent_at = None
        log.info("robot link up: %s, protocol version %d", self.controller, version)
        await self.events.put(LinkUp(self.controller or "?", version))
        await self._reconcile(first, restarted)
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

    async def _handshake(self, reader: asyncio.StreamReader, version: int) -> Status:
        """Wait for the controller's `Welcome`, then return its first `Status`; lines
        before the `Welcome` are refused, and all of it must come within the connect
        timeout. A controller of an older version is tried again in its version."""
        limit = self.timing.connect_timeout
        try:
            async with asyncio.timeout(limit):
                while True:
                    welcome = await self._next_message(reader, limit, version)
                    older = [v for v in VERSIONS if v < version]
                    if isinstance(welcome, Error) and welcome.reason == "VERSION" and older:
                        self._versions = tuple(older)
                        raise _OlderVersionError(
                            f"controller does not speak version {version}: "
                            f"trying version {older[0]}"
                        )
                    if isinstance(welcome, Error):
                        raise LinkLostError(f"controller refused the handshake: {welcome.reason}")
                    if isinstance(welcome, Welcome):
                        break
                    self._refuse(welcome.encode(), f"expected HELLO {version} first")
                if welcome.version != version:
                    if welcome.version in older:
                        self._versions = (welcome.version,)
                        raise _OlderVersionError(
                            f"controller answered in version {welcome.version}: trying it"
                        )
                    raise LinkLostError(
                        f"controller speaks version {welcome.version}, not "
                        f"{' or '.join(map(str, VERSIONS))}"
                    )
                self.controller = welcome.name
                while True:
                    first = await self._next_message(reader, limit, version)
                    if isinstance(first, Status):
                        return first
                    self._refuse(first.encode(), "expected the first STATUS")
        except TimeoutError:
            raise LinkLostError(f"no HELLO and STATUS within {limit:g} s") from None

    async def _next_message(
        self, reader: asyncio.StreamReader, timeout: float, version: int | None = None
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
                return parse_controller(raw, version or self.version)
            except ProtocolError as exc:
                self._refuse(exc.line, exc.reason)

    async def _heartbeat(self, writer: asyncio.StreamWriter) -> None:
        while True:
            await asyncio.sleep(self.timing.heartbeat)
            self._last_ping = next(self._nonce) % (MAX_INT + 1)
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

    async def _reconcile(self, status: Status, restarted: bool) -> None:
        """What becomes of the pending pick, by the controller's status when the link came
        up (or, for a pick adopted on a link already up, its next status); see the
        protocol's rule 3."""
        pending = self._pending
        if pending is None:
            return
        pending.checked = True
        if pending.sent and status.job > pending.job:
            await self._lost(pending, status.job)
        elif pending.sent and status.job < pending.job:
            if pending.accepted or restarted:
                await self._forgot(pending, status)
            else:
                self._send_pick()  # it never got it
        elif not pending.sent:
            self._send_pick()
        elif pending.place and status.state != RobotState.DONE:
            self._send_place()  # it may have been lost with the connection

    def _restarted(self, first: Status) -> bool:
        """The controller restarted since it last reported: its job or its button counter
        went back."""
        if self._reported_job is not None and first.job < self._reported_job:
            return True
        return self._presses is not None and first.presses < self._presses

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
            self._on_pong(message.nonce)
        else:
            self._refuse(message.encode(), "unexpected after the handshake")

    def _on_pong(self, nonce: int) -> None:
        """Only the answer to the latest PING shows that the controller reads ours: an
        older answer that crossed the next PING is let pass once, unheeded; an answer
        repeated, or to no PING sent, is refused."""
        if self._last_answered < nonce == self._last_ping:
            self._last_answered = nonce
            self._last_pong = asyncio.get_running_loop().time()
        elif self._last_answered < nonce < self._last_ping:
            self._last_answered = nonce
        else:
            self._refuse(f"PONG {nonce}", f"not the answer to the last PING ({self._last_ping})")

    async def _on_status(self, status: Status) -> None:
        if self._pending is not None and not self._pending.checked:
            await self._reconcile(status, restarted=False)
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
            if status.state == RobotState.HOLDING:
                await self._holding(pending)
            if status.state == RobotState.DONE:
                self._pending = None
                self._last_finished = pending.job
                log.debug("robot done: job %d, object %s", pending.job, pending.object)
                await self.events.put(RobotFinished(pending.job, pending.object))
        elif status.state in (RobotState.PICKING, RobotState.HOLDING):
            self._refuse(status.encode(), f"job {status.job} is not the pick under way")
            return
        self.status = status
        self._reported_job = status.job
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
        self._pick_sent_at = None  # answered, also when it answers a resend
        if not pending.accepted:
            await self._accepted(pending)

    async def _accepted(self, pending: PendingPick) -> None:
        pending.accepted = True
        self._pick_sent_at = None
        self.stats.taken()
        log.debug("robot picking: job %d, object %s", pending.job, pending.object)
        await self.events.put(RobotAccepted(pending.job, pending.object))

    async def _holding(self, pending: PendingPick) -> None:
        """The robot waits above the box: said once; a PLACE it should have had is sent
        again (it may have been lost with a connection)."""
        if not pending.holding:
            pending.holding = True
            await self.events.put(RobotHolding(pending.job, pending.object))
        now = asyncio.get_running_loop().time()
        last = pending.place_sent_at
        if pending.place and (last is None or now - last >= self.timing.retry):
            self._send_place()

    async def _forgot(self, pending: PendingPick, status: Status) -> None:
        """The controller took the pick and no longer knows it: never sent again."""
        self._pending = None
        reason = f"the controller restarted: it reports job {status.job}, not job {pending.job}"
        log.error("robot: job %d (%s) forgotten: %s", pending.job, pending.object, reason)
        await self.events.put(RobotForgot(pending.job, pending.object, reason))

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
            self.stats.decline(pending.job, pending.object, message.reason)
            if pending.declined != message.reason:  # said once, and when the reason changes
                pending.declined = message.reason
                await self.events.put(RobotDeclined(pending.job, pending.object, message.reason))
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
        """Send the pending pick, and (version 2) its PLACE when the box is ready."""
        pending = self._pending
        assert pending is not None
        if self._writer is not None:
            line = PickCommand(job=pending.job, object=pending.object).encode()
            log.debug("robot: %s", line)
            send_line(self._writer, line)
            pending.sent = True
            self._pick_sent_at = asyncio.get_running_loop().time()
            if pending.place:
                self._send_place()

    def _send_place(self) -> None:
        pending = self._pending
        if pending is not None and self._writer is not None and self.version >= 2:
            send_line(self._writer, PlaceCommand(job=pending.job).encode())
            pending.place_sent_at = asyncio.get_running_loop().time()

    def _trouble(self, problem: str) -> None:
        """Note why the link is not up; said once on the log, not on every retry (and
        before the first connection only as news: a start that fails says it once)."""
        if problem != self.stats.problem:
            level = logging.WARNING if self.stats.connections else logging.DEBUG
            log.log(level, "robot: %s", problem)
        self.stats.set_problem(problem)

    def _refuse(self, line: str, reason: str) -> None:
        """Log and count a line that changes nothing; a repeated reason is logged once."""
        repeated = bool(self.stats.last_refused) and self.stats.last_refused[-1].reason == reason
        self.stats.refuse(line, reason)
        log.log(
            logging.DEBUG if repeated else logging.WARNING,
            "refused a line from the robot (%s): %r",
            reason,
            line,
        )
