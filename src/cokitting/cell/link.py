"""What the coordinator needs of the robot: the `RobotLink` protocol, its events, and a fake.

`driver.RobotDriver` is the link to a real (or simulated) controller over TCP.
`FakeRobotLink` is a link with no controller behind it: nothing happens until it is told
(`accept`, `finish`, `move`, `drop`, ...), so that the coordinator can be tested, and driven
by an integrator's own harness, deterministically and without sockets.
"""

from __future__ import annotations

import asyncio
from collections import deque
from dataclasses import dataclass, field
from typing import Protocol

from cokitting.cell.protocol import valid_object_id

#: How many refused lines the link remembers, for the supervisor.
REFUSED_KEPT = 20


@dataclass(frozen=True)
class LinkUp:
    controller: str
    version: int = 1  # the protocol version of the session


@dataclass(frozen=True)
class LinkDown:
    reason: str


@dataclass(frozen=True)
class RobotAccepted:
    """The controller took the pick: the robot is on its way."""

    job: int
    object: str


@dataclass(frozen=True)
class RobotFinished:
    job: int
    object: str


@dataclass(frozen=True)
class RobotRefused:
    """The controller will not make this pick (it has no trajectory for the object), or the
    pick is lost (the controller moved past it without reporting its end)."""

    job: int
    object: str
    reason: str


@dataclass(frozen=True)
class RobotDeclined:
    """The controller refused the pick for now (``BUSY``, ``NOT_READY``: drives off, an
    emergency stop, a hold); the link asks again. Said on the first refusal of a pick and
    when its reason changes, not on every retry."""

    job: int
    object: str
    reason: str


@dataclass(frozen=True)
class RobotForgot:
    """The controller does not know a pick it took (it restarted mid-pick): whether the
    object reached the box cannot be known. The link no longer waits for the pick."""

    job: int
    object: str
    reason: str


@dataclass(frozen=True)
class RobotHolding:
    """The robot waits above the box with the object of ``job`` until it may place it."""

    job: int
    object: str


@dataclass(frozen=True)
class FlangeMoved:
    """The controller reports its flange at ``x`` along the rack (metres)."""

    x: float


@dataclass(frozen=True)
class ButtonPressed:
    presses: int


RobotEvent = (
    LinkUp
    | LinkDown
    | RobotAccepted
    | RobotFinished
    | RobotRefused
    | RobotDeclined
    | RobotForgot
    | RobotHolding
    | FlangeMoved
)
LinkEvent = RobotEvent | ButtonPressed


class RobotBusyError(RuntimeError):
    """A pick was asked for while the previous one has not finished."""


def check_pick(object_id: str, pending: tuple[int, str] | None) -> None:
    """Refuse a pick the way every `RobotLink` does: `RobotBusyError` while ``pending``
    (job, object) has not finished, `ValueError` for an id the protocol cannot carry."""
    if pending is not None:
        job, busy = pending
        raise RobotBusyError(f"object {object_id}: job {job} ({busy}) has not finished")
    if not valid_object_id(object_id):
        raise ValueError(f"object id {object_id!r} cannot be sent to the robot")


def check_adopt(pending: tuple[int, str] | None) -> None:
    """Refuse to adopt a pick while another (job, object) is pending."""
    if pending is not None:
        job, busy = pending
        raise RobotBusyError(f"job {job} ({busy}) is already pending")


@dataclass(frozen=True)
class RefusedLine:
    line: str
    reason: str


@dataclass
class LinkStats:
    """What the supervisor sees of the link: ``problem`` says why it is not up, if it is not.

    ``changed`` is set whenever any of it changes, for the supervisor's screen to follow
    (whoever waits on it clears it).
    """

    connections: int = 0
    refused: int = 0
    last_refused: deque[RefusedLine] = field(default_factory=lambda: deque(maxlen=REFUSED_KEPT))
    problem: str = "not connected yet"
    changed: asyncio.Event = field(default_factory=asyncio.Event)
    declined: int = 0  # the controller's refusals of picks, retries included
    declining: str = ""  # the pick refused now and why ("" once it is taken)

    def decline(self, job: int, object_id: str, reason: str) -> None:
        self.declined += 1
        self.declining = f"job {job} ({object_id}): {reason}"
        self.changed.set()

    def taken(self) -> None:
        """The pick refused so far was taken."""
        if self.declining:
            self.declining = ""
            self.changed.set()

    def set_problem(self, problem: str) -> None:
        if problem != self.problem:
            self.problem = problem
            self.changed.set()

    def refuse(self, line: str, reason: str) -> None:
        self.refused += 1
        self.last_refused.append(RefusedLine(line, reason))
        self.changed.set()

    def connected(self) -> None:
        self.connections += 1
        self.set_problem("")
        self.changed.set()


class RobotLink(Protocol):
    """The robot as the coordinator sees it; what it reports comes on ``events``.

    A consumer of ``events`` calls ``task_done`` for each event it took, so that others can
    wait (``events.join()``) until every event so far has been taken in.
    """

    events: asyncio.Queue[LinkEvent]
    stats: LinkStats
    version: int  # the protocol version of the session (0 while the link is down)

    def start(self) -> None:
        """Begin connecting (and keep connecting until `close`)."""

    async def close(self) -> None: ...

    @property
    def connected(self) -> bool: ...

    @property
    def next_job(self) -> int:
        """The number the next `pick` gets while the link is up."""

    @property
    def holds(self) -> bool:
        """The controller can wait above the box until `place` (protocol version 2)."""

    def pick(self, object_id: str, *, place: bool = True) -> int:
        """Ask for a pick of ``object_id`` (sent now if the link is up, else once it is);
        its job number at once. ``place``: the box is ready for it (else the robot holds
        above the box until `place`). `RobotBusyError` while a pick is pending,
        `ValueError` for an id the protocol cannot carry."""

    def place(self) -> None:
        """The box is ready: the pending pick's object may go in."""

    def adopt(
        self, job: int, object_id: str, *, accepted: bool = False, place: bool = True
    ) -> None:
        """Take over a pick asked for before a restart (``accepted`` by the controller, or
        not known to be), so that its end is reported."""

    def forget(self) -> None:
        """Stop waiting for the pending pick (the supervisor said how it ended)."""


@dataclass
class _Pick:
    job: int
    object: str
    sent: bool
    place: bool = True
    accepted: bool = False


class FakeRobotLink:
    """A `RobotLink` with nothing behind it: the robot does what the caller says, when."""

    def __init__(
        self, controller: str = "fake robot", *, reachable: bool = True, holds: bool = True
    ) -> None:
        self.controller = controller
        self.version = 2 if holds else 1
        self.events: asyncio.Queue[LinkEvent] = asyncio.Queue()
        self.stats = LinkStats()
        self.sent: list[tuple[int, str]] = []  # every pick that went out: (job, object)
        self.placed: list[int] = []  # every job told it may place
        self.adopted: list[tuple[int, str]] = []
        self.reachable = reachable  # whether `start` brings the link up
        self.presses = 0
        self._up = False
        self._last_job = 0
        self._pending: _Pick | None = None

    # The coordinator's side.

    def start(self) -> None:
        if self.reachable:
            self.reconnect()

    async def close(self) -> None:
        self._up = False

    @property
    def connected(self) -> bool:
        return self._up

    @property
    def next_job(self) -> int:
        return self._last_job + 1

    @property
    def holds(self) -> bool:
        return self._up and self.version >= 2

    def pick(self, object_id: str, *, place: bool = True) -> int:
        check_pick(object_id, self.pending)
        self._last_job += 1
        self._pending = _Pick(self._last_job, object_id, sent=False, place=place)
        if self._up:
            self._send()
        return self._last_job

    def place(self) -> None:
        if self._pending is not None and not self._pending.place:
            self._pending.place = True
            if self._pending.sent:
                self.placed.append(self._pending.job)

    def adopt(
        self, job: int, object_id: str, *, accepted: bool = False, place: bool = True
    ) -> None:
        check_adopt(self.pending)
        self._pending = _Pick(job, object_id, sent=True, place=place, accepted=accepted)
        self._last_job = max(self._last_job, job)
        self.adopted.append((job, object_id))

    def forget(self) -> None:
        self._pending = None

    # The robot's side, as the caller tells it.

    @property
    def pending(self) -> tuple[int, str] | None:
        """The pick asked for and not finished: (job, object)."""
        return None if self._pending is None else (self._pending.job, self._pending.object)

    def accept(self) -> None:
        """The controller takes the pending pick."""
        pick = self._sent_pick()
        pick.accepted = True
        self.stats.taken()
        self.events.put_nowait(RobotAccepted(pick.job, pick.object))

    def hold(self) -> None:
        """The robot reaches the box with the pending pick's object, not allowed to place."""
        pick = self._sent_pick()
        self.events.put_nowait(RobotHolding(pick.job, pick.object))

    def restart(self) -> None:
        """The controller restarts: the link drops, and comes back knowing no pick; a pick
        it had taken is reported forgotten (one it never took is sent again)."""
        self.drop("controller restarted")
        pick = self._pending
        self._up = True
        self.stats.connected()
        self.events.put_nowait(LinkUp(self.controller, self.version))
        if pick is not None and pick.accepted:
            self._pending = None
            self.events.put_nowait(RobotForgot(pick.job, pick.object, "the controller restarted"))
        elif pick is not None:
            self._send()

    def finish(self) -> None:
        """The robot ends the pending pick."""
        pick = self._sent_pick()
        self._pending = None
        self.events.put_nowait(RobotFinished(pick.job, pick.object))

    def decline(self, reason: str = "NOT_READY") -> None:
        """The controller refuses the pending pick for now (the link would ask again)."""
        pick = self._sent_pick()
        self.stats.decline(pick.job, pick.object, reason)
        self.events.put_nowait(RobotDeclined(pick.job, pick.object, reason))

    def refuse(self, reason: str = "UNKNOWN_OBJECT") -> None:
        """The controller refuses the pending pick."""
        pick = self._sent_pick()
        self._pending = None
        self.events.put_nowait(RobotRefused(pick.job, pick.object, reason))

    def move(self, x: float) -> None:
        self.events.put_nowait(FlangeMoved(x))

    def press_button(self) -> None:
        """The worker presses the button wired to the controller."""
        self.presses += 1
        self.events.put_nowait(ButtonPressed(self.presses))

    def drop(self, reason: str = "connection closed") -> None:
        """The link goes down."""
        if self._up:
            self._up = False
            self.stats.set_problem(f"link down: {reason}")
            self.events.put_nowait(LinkDown(reason))

    def reconnect(self) -> None:
        """The link comes (back) up; a pick asked for while it was down goes out now."""
        if self._up:
            return
        self._up = True
        self.stats.connected()
        self.events.put_nowait(LinkUp(self.controller, self.version))
        if self._pending is not None and not self._pending.sent:
            self._send()

    def _send(self) -> None:
        assert self._pending is not None
        self._pending.sent = True
        self.sent.append((self._pending.job, self._pending.object))
        if self._pending.place and self.version >= 2:
            self.placed.append(self._pending.job)

    def _sent_pick(self) -> _Pick:
        if self._pending is None or not self._pending.sent:
            raise RuntimeError("no pick has gone out to the robot")
        return self._pending
