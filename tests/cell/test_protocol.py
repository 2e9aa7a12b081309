"""The robot protocol's lines: every valid message round-trips, everything else is refused."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cokitting.cell.protocol import (
    MAX_LINE,
    Accepted,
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
    parse_client,
    parse_controller,
    valid_object_id,
)

object_ids = st.from_regex(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,15}", fullmatch=True)
jobs = st.integers(1, 999_999_999)
counts = st.integers(0, 999_999_999)
positions = st.decimals(min_value=-99, max_value=99, places=4).map(float)


@given(jobs, object_ids)
def test_pick_round_trips(job: int, object_id: str) -> None:
    message = PickCommand(job=job, object=object_id)
    assert parse_client(message.encode()) == message


@st.composite
def statuses(draw: st.DrawFn) -> Status:
    state = draw(st.sampled_from(list(RobotState)))
    idle = state == RobotState.IDLE
    return Status(
        state=state,
        job=0 if idle else draw(jobs),
        object="-" if idle else draw(object_ids),
        x=draw(positions),
        button=draw(st.booleans()),
        presses=draw(counts),
    )


@given(statuses())
def test_status_round_trips(message: Status) -> None:
    line = message.encode()
    assert len(line) <= MAX_LINE
    assert parse_controller(line) == message
    assert parse_controller(line.encode() + b"\r\n") == message


def test_every_message_round_trips() -> None:
    for message in (Hello(version=1), Ping(nonce=7)):
        assert parse_client(message.encode()) == message
    for reply in (
        Welcome(version=1, name="comau-c4g"),
        Accepted(job=3, object="12"),
        Refused(job=3, reason=Refusal.BUSY),
        Pong(nonce=7),
        Error(reason="BAD_LINE"),
    ):
        assert parse_controller(reply.encode()) == reply


def test_lines_are_as_documented() -> None:
    status = Status(state=RobotState.PICKING, job=1, object="12", x=1.0253, button=True, presses=1)
    assert status.encode() == "STATUS PICKING 1 12 1.0253 1 1"
    assert (
        Status(state=RobotState.IDLE, job=0, object="-", x=1.6, button=False, presses=0).encode()
        == "STATUS IDLE 0 - 1.6 0 0"
    )
    assert PickCommand(job=2, object="20").encode() == "PICK 2 20"


@pytest.mark.parametrize(
    "line",
    [
        "",
        "garbage",
        "status IDLE 0 - 1.6 0 0",  # keywords are upper case
        "STATUS IDLE 0 - 1.6 0",  # a field missing
        "STATUS IDLE 0 - 1.6 0 0 9",  # a field too many
        "STATUS IDLE  0 - 1.6 0 0",  # two spaces
        "STATUS RESTING 0 - 1.6 0 0",  # no such state
        "STATUS IDLE 4 12 1.6 0 0",  # IDLE with a job
        "STATUS PICKING 0 - 1.6 0 0",  # PICKING without one
        "STATUS DONE 1 12 1.6 2 0",  # a button is 0 or 1
        "STATUS DONE 1 12 nan 0 0",
        "STATUS DONE 1 12 1e3 0 0",
        "STATUS DONE 1 12 1.60000 0 0",  # five decimals
        "STATUS DONE -1 12 1.6 0 0",
        "STATUS DONE 1234567890 12 1.6 0 0",  # beyond a 32-bit INTEGER
        "ACCEPTED 0 12",  # jobs start at 1
        "ACCEPTED 1 an-object-id-too-long",
        "REFUSED 1 TIRED",  # no such reason
        "PONG",
        "PICK 1 12",  # a client message, not the controller's
        "HELLO 1",  # the client's HELLO, without the controller's name
        "STATUS IDLE 0 - 1.6 0 0\tx",
        "STATUS IDLE 0 - 1.6 0 0" + " " * 100,
    ],
)
def test_malformed_controller_lines_are_refused(line: str) -> None:
    with pytest.raises(ProtocolError):
        parse_controller(line)


def test_bytes_that_are_not_ascii_are_refused() -> None:
    with pytest.raises(ProtocolError, match="not ASCII"):
        parse_controller("PONG 1 é".encode())
    with pytest.raises(ProtocolError, match="printable"):
        parse_controller(b"PONG \x001")


@pytest.mark.parametrize("line", ["PICK 0 12", "PICK 1", "PICK 1 a b", "PING x", "PONG 1"])
def test_malformed_client_lines_are_refused(line: str) -> None:
    with pytest.raises(ProtocolError):
        parse_client(line)


def test_object_ids_that_can_be_sent() -> None:
    assert valid_object_id("12")
    assert valid_object_id("box-A.3_b")
    assert not valid_object_id("has space")
    assert not valid_object_id("x" * 17)
    assert not valid_object_id("")
    assert not valid_object_id("-")  # the controller's "no object"


PROTOCOL_DOC = Path(__file__).parents[2] / "docs" / "robot-protocol.md"


def documented_session_lines() -> list[str]:
    """The ``C:`` and ``S:`` lines of the protocol document's example sessions."""
    text = PROTOCOL_DOC.read_text(encoding="utf-8")
    examples = text.split("## Example sessions", 1)[1].split("\n## ", 1)[0]
    lines = []
    for line in examples.splitlines():
        if line.startswith(("C: ", "S: ")):
            lines.append(line.split("#", 1)[0].rstrip())
    return lines


def test_the_documented_sessions_are_valid_lines() -> None:
    lines = documented_session_lines()
    assert len(lines) > 30
    for line in lines:
        side, message = line[:2], line[3:]
        if message == "PING x":  # the example of a bad line
            with pytest.raises(ProtocolError):
                parse_client(message)
        elif side == "C:":
            assert parse_client(message).encode() == message
        else:
            assert parse_controller(message).encode() == message


#: Tokens a hostile or broken controller might put in a field.
HOSTILE_TOKENS = st.sampled_from(
    ["nan", "NaN", "inf", "-inf", "1e308", "1e3", "-0", "0x10", "", "-", "1.23456", "+1",
     "9999999999", "true", "IDLE", "ÿ", "\x00", "a b", "12", "0", "1.6"]
)  # fmt: skip


@st.composite
def hostile_lines(draw: st.DrawFn) -> str | bytes:
    """Valid lines with a field replaced, dropped or repeated; random text and bytes."""
    kind = draw(st.sampled_from(["mutated", "text", "bytes"]))
    if kind == "text":
        return draw(st.text(max_size=120))
    if kind == "bytes":
        return draw(st.binary(max_size=120))
    words = draw(statuses()).encode().split(" ")
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(words) - 1))
        match draw(st.sampled_from(["replace", "drop", "repeat"])):
            case "replace":
                words[at] = draw(HOSTILE_TOKENS)
            case "drop" if len(words) > 1:
                del words[at]
            case _:
                words.insert(at, words[at])
    return " ".join(words)


@given(hostile_lines(), st.sampled_from([1, 2]))
def test_any_line_is_a_valid_message_or_refused_by_name(line: str | bytes, version: int) -> None:
    """Never an exception but `ProtocolError`, whose reason says what is wrong; a line taken
    is a message that says itself the same way, with finite, bounded numbers."""
    for parse in (parse_controller, parse_client):
        try:
            message = parse(line, version)
        except ProtocolError as exc:
            assert exc.reason and len(str(exc)) < 400
            continue
        assert parse(message.encode(), version) == message
        if isinstance(message, Status):
            assert math.isfinite(message.x) and abs(message.x) < 1000
