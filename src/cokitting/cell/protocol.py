"""The CoKitting robot protocol (CKRP), version 2: the lines exchanged with the robot controller.

Plain ASCII lines, one message per line, tokens separated by one space, simple enough for a
Comau PDL2 program to produce and parse (see ``docs/robot-protocol.md``). CoKitting is the
TCP client; the controller is the server. This module is pure: it turns lines into typed,
validated messages and back, and refuses anything else with a `ProtocolError`.

Version 2 adds the place step: the robot holds its object above the box (``HOLDING``)
until the client says the box is ready (``PLACE <job>``). A version 1 controller is still
spoken to in version 1 (the parsers take the session's version): its picks are then sent
only once the box is ready.
"""

from __future__ import annotations

import math
import re
from enum import StrEnum
from typing import Annotated, ClassVar, Self

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

#: The protocol version this module speaks first.
VERSION = 2
#: Every version it speaks, newest first: the client falls back to the next on ERROR VERSION.
VERSIONS: tuple[int, ...] = (2, 1)
#: The longest line either side may send, without its line ending.
MAX_LINE = 96
#: The largest integer a token may hold (PDL2 INTEGERs are 32-bit).
MAX_INT = 999_999_999
#: The object token when the controller has no pick to report.
NO_OBJECT = "-"
#: How many decimals a position carries on the wire (a tenth of a millimetre).
X_DECIMALS = 4

_INT = r"\d{1,9}"
_OBJECT = r"[A-Za-z0-9][A-Za-z0-9_.-]{0,15}"
_X = r"-?\d{1,3}(?:\.\d{1,4})?"
_WORD = r"[A-Z][A-Z_]{0,19}"
_NAME = r"[A-Za-z0-9_.-]{1,24}"
_STATE = "IDLE|PICKING|HOLDING|DONE"
_BIT = "[01]"
OBJECT_ID = re.compile(_OBJECT)
#: What each token is, in the words a refusal uses.
_TOKENS = {
    _INT: "an integer of 1 to 9 digits",
    _OBJECT: "an object id (1-16 letters, digits, _ . -)",
    f"{_OBJECT}|-": "an object id or -",
    _X: "a position in metres (at most 3 digits and 4 decimals)",
    _WORD: "an upper-case word",
    _NAME: "a name (1-24 letters, digits, _ . -)",
    _STATE: "IDLE, PICKING, HOLDING or DONE",
    _BIT: "0 or 1",
}

Count = Annotated[int, Field(ge=0, le=MAX_INT)]
Job = Annotated[int, Field(ge=1, le=MAX_INT)]


class ProtocolError(ValueError):
    """A line that is not a valid message of this protocol, for this direction."""

    def __init__(self, line: str, reason: str) -> None:
        self.line = line
        self.reason = reason
        super().__init__(f"{reason}: {line[:MAX_LINE]!r}")


class RobotState(StrEnum):
    IDLE = "IDLE"  # no pick since the controller started
    PICKING = "PICKING"  # picking the object of the job
    HOLDING = "HOLDING"  # (version 2) above the box with it, until PLACE
    DONE = "DONE"  # done with the object of the job, ready for the next pick


class Refusal(StrEnum):
    BUSY = "BUSY"  # a pick is under way
    UNKNOWN_OBJECT = "UNKNOWN_OBJECT"  # the controller has no trajectory for the object
    STALE_JOB = "STALE_JOB"  # the job number is lower than the controller's last job
    NOT_READY = "NOT_READY"  # drives off, emergency stop or hold


class Message(BaseModel):
    """A message: a keyword and its fields, in the order ``FIELDS`` gives them on the wire."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    KEYWORD: ClassVar[str]
    FIELDS: ClassVar[tuple[str, ...]]
    PATTERN: ClassVar[re.Pattern[str]]

    def encode(self) -> str:
        """The line, without its line ending."""
        values = [self.KEYWORD, *(_format(getattr(self, name)) for name in self.FIELDS)]
        return " ".join(values)


def _format(value: object) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        text = f"{value:.{X_DECIMALS}f}".rstrip("0").rstrip(".")
        return "0" if text == "-0" else text
    return str(value)


#: Each message pattern's field tokens, in order (to name the field a line gets wrong).
_FIELD_TOKENS: dict[re.Pattern[str], tuple[str, ...]] = {}


def _pattern(keyword: str, *fields: tuple[str, str]) -> re.Pattern[str]:
    parts = [re.escape(keyword), *(f"(?P<{name}>{token})" for name, token in fields)]
    pattern = re.compile(" ".join(parts))
    _FIELD_TOKENS[pattern] = tuple(token for _, token in fields)
    return pattern


# Client (CoKitting) to controller.


class Hello(Message):
    """Client: the first line on every connection, with the version it speaks."""

    KEYWORD = "HELLO"
    FIELDS = ("version",)
    PATTERN = _pattern(KEYWORD, ("version", _INT))
    version: Count


class PickCommand(Message):
    """Client: pick ``object``; ``job`` numbers the client's picks, strictly increasing."""

    KEYWORD = "PICK"
    FIELDS = ("job", "object")
    PATTERN = _pattern(KEYWORD, ("job", _INT), ("object", _OBJECT))
    job: Job
    object: str


class PlaceCommand(Message):
    """Client (version 2): the box is ready, the robot may put the object of ``job`` in it."""

    KEYWORD = "PLACE"
    FIELDS = ("job",)
    PATTERN = _pattern(KEYWORD, ("job", _INT))
    job: Job


class Ping(Message):
    """Client: heartbeat; the controller answers `Pong` with the same number."""

    KEYWORD = "PING"
    FIELDS = ("nonce",)
    PATTERN = _pattern(KEYWORD, ("nonce", _INT))
    nonce: Count


# Controller to client.


class Welcome(Message):
    """Controller: the answer to `Hello` when it speaks the version."""

    KEYWORD = "HELLO"
    FIELDS = ("version", "name")
    PATTERN = _pattern(KEYWORD, ("version", _INT), ("name", _NAME))
    version: Count
    name: str


class Accepted(Message):
    """Controller: the pick of ``job`` is accepted; the robot is (or already was) on its way."""

    KEYWORD = "ACCEPTED"
    FIELDS = ("job", "object")
    PATTERN = _pattern(KEYWORD, ("job", _INT), ("object", _OBJECT))
    job: Job
    object: str


class Refused(Message):
    """Controller: the pick of ``job`` is refused; the robot does not move."""

    KEYWORD = "REFUSED"
    FIELDS = ("job", "reason")
    PATTERN = _pattern(KEYWORD, ("job", _INT), ("reason", _WORD))
    job: Job
    reason: Refusal


class Status(Message):
    """Controller: its state, the flange's position ``x`` [m] and the worker's button.

    ``button`` is the button's level (pressed or not) and ``presses`` counts its presses
    since the controller started, so that a press shorter than the status period is not lost.
    """

    KEYWORD = "STATUS"
    FIELDS = ("state", "job", "object", "x", "button", "presses")
    PATTERN = _pattern(
        KEYWORD,
        ("state", _STATE),
        ("job", _INT),
        ("object", f"{_OBJECT}|-"),
        ("x", _X),
        ("button", _BIT),
        ("presses", _INT),
    )
    state: RobotState
    job: Count
    object: str
    x: float
    button: bool
    presses: Count

    @model_validator(mode="after")
    def _job_matches_state(self) -> Self:
        if not math.isfinite(self.x):
            raise ValueError("x must be finite")
        if self.state == RobotState.IDLE and (self.job != 0 or self.object != NO_OBJECT):
            raise ValueError("IDLE reports job 0 and object -")
        if self.state != RobotState.IDLE and (self.job == 0 or self.object == NO_OBJECT):
            raise ValueError(f"{self.state} reports a job and its object")
        return self


class Pong(Message):
    """Controller: the answer to `Ping`."""

    KEYWORD = "PONG"
    FIELDS = ("nonce",)
    PATTERN = _pattern(KEYWORD, ("nonce", _INT))
    nonce: Count


class Error(Message):
    """Controller: it could not take the client's last line (``BAD_LINE``, ``VERSION``...)."""

    KEYWORD = "ERROR"
    FIELDS = ("reason",)
    PATTERN = _pattern(KEYWORD, ("reason", _WORD))
    reason: str


ClientMessage = Hello | PickCommand | PlaceCommand | Ping
ControllerMessage = Welcome | Accepted | Refused | Status | Pong | Error

CLIENT_MESSAGES: tuple[type[Message], ...] = (Hello, PickCommand, PlaceCommand, Ping)
CONTROLLER_MESSAGES: tuple[type[Message], ...] = (Welcome, Accepted, Refused, Status, Pong, Error)


def _decode(raw: bytes | str) -> str:
    if isinstance(raw, bytes):
        try:
            text = raw.decode("ascii")
        except UnicodeDecodeError:
            raise ProtocolError(raw.decode("ascii", "replace"), "not ASCII") from None
    else:
        text = raw
    text = text.removesuffix("\n").removesuffix("\r")
    if len(text) > MAX_LINE:
        raise ProtocolError(text, f"longer than {MAX_LINE} characters")
    if not text.isascii() or not text.isprintable():
        raise ProtocolError(text, "not printable ASCII")
    return text


def _misfit(text: str, kind: type[Message]) -> str:
    """Why ``text`` is not a ``kind``: its number of fields, or the first field that is
    not what it should be, by name."""
    values = text.split(" ")[1:]
    fields = kind.FIELDS
    if len(values) != len(fields):
        return (
            f"{kind.KEYWORD} takes {len(fields)} field(s) ({' '.join(fields)}), not {len(values)}"
        )
    for name, token, value in zip(fields, _FIELD_TOKENS[kind.PATTERN], values, strict=True):
        if re.fullmatch(token, value) is None:
            shown = value if len(value) <= 16 else value[:16] + "..."
            return f"{kind.KEYWORD} {name}: {shown!r} is not {_TOKENS[token]}"
    return f"malformed {kind.KEYWORD}"


def _parse(raw: bytes | str, kinds: tuple[type[Message], ...], side: str) -> Message:
    text = _decode(raw)
    keyword = text.split(" ", 1)[0]
    candidates = [kind for kind in kinds if keyword == kind.KEYWORD]
    if not candidates:
        raise ProtocolError(text, f"not a {side} message")
    for kind in candidates:
        match = kind.PATTERN.fullmatch(text)
        if match is None:
            continue
        try:
            return kind.model_validate(match.groupdict())
        except ValidationError as exc:
            problems = "; ".join(
                f"{'.'.join(map(str, e['loc'])) or kind.KEYWORD}: "
                f"{e['msg'].removeprefix('Value error, ')}"
                for e in exc.errors()
            )
            raise ProtocolError(text, problems) from None
    raise ProtocolError(text, _misfit(text, candidates[-1]))


def _not_in(version: int, message: Message) -> bool:
    """A message of a later version than the session's (`Hello` and `Welcome` name theirs)."""
    if isinstance(message, PlaceCommand):
        return version < 2
    return isinstance(message, Status) and message.state == RobotState.HOLDING and version < 2


def parse_controller(raw: bytes | str, version: int = VERSION) -> ControllerMessage:
    """A line the controller sent in a session of ``version``, as a message; `ProtocolError`
    if it is not one."""
    message = _parse(raw, CONTROLLER_MESSAGES, "controller")
    assert isinstance(message, Welcome | Accepted | Refused | Status | Pong | Error)
    if _not_in(version, message):
        raise ProtocolError(message.encode(), f"not a message of version {version}")
    return message


def parse_client(raw: bytes | str, version: int = VERSION) -> ClientMessage:
    """A line the client sent in a session of ``version``, as a message; `ProtocolError` if
    it is not one."""
    message = _parse(raw, CLIENT_MESSAGES, "client")
    assert isinstance(message, Hello | PickCommand | PlaceCommand | Ping)
    if _not_in(version, message):
        raise ProtocolError(message.encode(), f"not a message of version {version}")
    return message


def valid_object_id(object_id: str) -> bool:
    """Whether an object id can be sent in a `PickCommand`."""
    return OBJECT_ID.fullmatch(object_id) is not None
