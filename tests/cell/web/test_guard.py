"""The web port against hostile requests: other hosts, other sites' pages, large bodies,
payloads of the wrong type or not finite, and more viewers than it serves at once."""

from __future__ import annotations

import asyncio
import json
import socket
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cokitting.cell.setup import cell_setup
from cokitting.cell.views import WorkerView
from cokitting.cell.web.guard import MAX_BODY_BYTES, MAX_STREAMS, Busy, Gate, allowed_hosts
from cokitting.execution import Mode
from cokitting.station import parse_station
from cokitting.store import RunStore

from ..conftest import STATION
from .conftest import CellThread

pytestmark = pytest.mark.slow

HOSTILE = "evil.example"
#: A string no answer may echo.
MARK = "ECHO-ME-NOT"


@pytest.fixture(scope="module")
def cell(tmp_path_factory: pytest.TempPathFactory) -> Iterator[CellThread]:
    """A cell whose presses are all too soon (the press guard is a minute): whatever the
    tests send, nothing is confirmed."""
    station = parse_station(STATION, "test station")
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=60.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path_factory.mktemp('guard') / 'runs.db'}")
    with CellThread(setup, station, store, speed=4.0) as thread:
        yield thread


@pytest.fixture
def client(cell: CellThread) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=cell.url, timeout=10) as http:
        yield http


def worker_view(client: httpx.Client) -> WorkerView:
    return WorkerView.model_validate(client.get("/api/state").json())


def test_the_allowed_hosts_are_the_loopbacks_the_address_served_and_those_named() -> None:
    assert allowed_hosts("127.0.0.1") == ("127.0.0.1", "localhost", "::1")
    assert allowed_hosts("10.0.0.5", ["Cell-PC"]) == (
        "127.0.0.1",
        "localhost",
        "::1",
        "10.0.0.5",
        "cell-pc",
    )
    assert socket.gethostname().lower() in allowed_hosts("0.0.0.0")
    assert "0.0.0.0" not in allowed_hosts("0.0.0.0")


def test_a_request_naming_another_host_is_refused(client: httpx.Client) -> None:
    """DNS rebinding: a page of evil.example whose name now points at the cell."""
    before = worker_view(client)
    for path in ("/", "/api/state", "/api/gantt.svg", "/api/events"):
        assert client.get(path, headers={"Host": HOSTILE}).status_code == 400
    token = {"token": before.token or 0}
    refused = client.post("/api/done", json=token, headers={"Host": f"{HOSTILE}:8000"})
    assert refused.status_code == 400
    assert client.get("/api/state", headers={"Host": "localhost"}).status_code == 200
    assert worker_view(client).token == before.token  # nothing confirmed


def test_a_press_from_another_sites_page_is_refused(client: httpx.Client, cell: CellThread) -> None:
    token = {"token": worker_view(client).token or 0}
    for origin in (f"http://{HOSTILE}", "null", f"https://{HOSTILE}:443"):
        answer = client.post("/api/done", json=token, headers={"Origin": origin})
        assert answer.status_code == 403, origin
    own = client.post("/api/done", json=token, headers={"Origin": cell.url})
    assert own.status_code == 200


def test_a_large_body_is_refused_as_it_is_read_without_reading_it_all(cell: CellThread) -> None:
    host, port = cell.url.removeprefix("http://").split(":")
    announced = 200 * 1024 * 1024
    with socket.create_connection((host, int(port)), timeout=10) as sock:
        head = (
            f"POST /api/done HTTP/1.1\r\nHost: {host}\r\nContent-Type: application/json\r\n"
            f"Content-Length: {announced}\r\n\r\n"
        )
        sock.sendall(head.encode() + b'{"token": "' + MARK.encode() * 100)
        answer = sock.recv(65536).decode(errors="replace")  # long before 200 MB were sent
    assert answer.startswith("HTTP/1.1 413")
    assert MARK not in answer


def test_a_chunked_body_is_cut_at_the_limit(client: httpx.Client) -> None:
    def chunks() -> Iterator[bytes]:
        yield b'{"token": "'
        for _ in range(1000):
            yield MARK.encode() * 100

    answer = client.post(
        "/api/done", content=chunks(), headers={"Content-Type": "application/json"}
    )
    assert answer.status_code == 413
    assert MARK not in answer.text
    small = json.dumps({"token": 1}).encode()
    assert len(small) < MAX_BODY_BYTES
    taken = client.post("/api/done", content=small, headers={"Content-Type": "application/json"})
    assert taken.status_code == 200


@pytest.mark.parametrize(
    "body",
    [
        b'{"token": NaN}',
        b'{"token": Infinity}',
        b'{"token": -Infinity}',
        b'{"token": 1e308}',
        b'{"token": 1.0}',
        b'{"token": true}',
        b'{"token": "12"}',
        b'{"token": null}',
        b"{}",
        b'{"token": -1}',
        b'{"token": 10000000000}',
        b'{"token": 1, "' + MARK.encode() + b'": 1}',
        b'{"token": "' + MARK.encode() + b'"}',
        b"[" * 2000 + b"]" * 2000,
        b'{"token": ' + b"9" * 4000 + b"}",
        b'{"token": 1',
        b"\xff\xfe" + MARK.encode(),
    ],
)
def test_a_bad_press_is_refused_naming_the_field_never_echoing_it(
    client: httpx.Client, body: bytes
) -> None:
    answer = client.post("/api/done", content=body, headers={"Content-Type": "application/json"})
    assert answer.status_code in (400, 422), answer.text
    assert MARK not in answer.text
    assert "NaN" not in answer.text and "Infinity" not in answer.text
    if answer.status_code == 422 and body.startswith(b'{"token": N'):
        assert answer.json()["detail"][0]["loc"] == ["body", "token"]


@pytest.mark.parametrize(
    ("path", "payload"),
    [
        ("/api/choose", {"object": MARK, "agent": "robot"}),
        ("/api/choose", {"object": 3, "agent": "robot"}),
        ("/api/choose", {"object": "3", "agent": MARK}),
        ("/api/choose", {"object": "3", "agent": "robot", "x": 1}),
        ("/api/supervisor/resolve", {"job": "1", "placed": True}),
        ("/api/supervisor/resolve", {"job": 1, "placed": 1}),
        ("/api/supervisor/resolve", {"job": 1, "placed": "yes"}),
        ("/api/supervisor/resolve", {"job": 0, "placed": True}),
    ],
)
def test_bad_choices_and_answers_are_refused_without_echo(
    client: httpx.Client, path: str, payload: dict[str, Any]
) -> None:
    answer = client.post(path, json=payload)
    assert answer.status_code == 422
    assert MARK not in answer.text
    assert all(problem["loc"][0] == "body" for problem in answer.json()["detail"])


JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**12), max_value=10**12)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=20),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=8,
)
PAYLOADS = st.one_of(
    st.dictionaries(
        st.sampled_from(["token", "job", "placed", "object", "agent", "x"]), JSON_VALUES
    ),
    JSON_VALUES,
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    path=st.sampled_from(["/api/done", "/api/choose", "/api/supervisor/resolve"]),
    payload=PAYLOADS,
)
def test_any_payload_is_answered_or_refused_never_a_server_error(
    client: httpx.Client, path: str, payload: Any
) -> None:
    body = json.dumps(payload, allow_nan=True).encode()
    answer = client.post(path, content=body, headers={"Content-Type": "application/json"})
    assert answer.status_code in (200, 413, 422), answer.text
    if answer.status_code == 422:
        assert all(set(problem) == {"loc", "msg"} for problem in answer.json()["detail"])
    if answer.status_code == 200 and path == "/api/done":
        assert answer.json()["result"] != "accepted"  # every press is too soon here


def test_the_server_side_chart_is_served_or_refused_with_503_never_a_500(cell: CellThread) -> None:
    async def viewers() -> list[httpx.Response]:
        async with httpx.AsyncClient(base_url=cell.url, timeout=120) as http:
            return list(await asyncio.gather(*(http.get("/api/gantt.svg") for _ in range(30))))

    answers = asyncio.run(viewers())
    assert {a.status_code for a in answers} <= {200, 503}
    assert any(a.status_code == 200 and a.text.startswith("<svg") for a in answers)
    assert all(a.headers["Retry-After"] for a in answers if a.status_code == 503)


def test_a_gate_lets_a_few_in_queues_a_few_and_refuses_the_rest() -> None:
    async def scenario() -> None:
        gate = Gate("charts", running=1, waiting=1)
        release = asyncio.Event()
        entered: list[int] = []

        async def request(number: int) -> None:
            async with gate.enter():
                entered.append(number)
                await release.wait()

        first = asyncio.create_task(request(1))
        second = asyncio.create_task(request(2))
        await asyncio.sleep(0)
        assert entered == [1] and gate.full
        with pytest.raises(Busy):
            await request(3)
        release.set()
        await asyncio.gather(first, second)
        assert entered == [1, 2] and not gate.full

    asyncio.run(scenario())


class _Stream:
    """An event stream read off a raw socket, as a screen's browser holds one."""

    def __init__(self, url: str, path: str) -> None:
        address = httpx.URL(url)
        assert address.host is not None and address.port is not None
        self.socket = socket.create_connection((address.host, address.port), timeout=30)
        host = f"{address.host}:{address.port}"
        self.socket.sendall(f"GET {path} HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())
        self.seen = b""

    def next_event(self) -> None:
        """Read until one more event's data has come."""
        start = self.seen.count(b"data: ")
        while self.seen.count(b"data: ") == start:
            chunk = self.socket.recv(65536)
            assert chunk, "the stream was closed"
            self.seen += chunk

    def close(self) -> None:
        self.socket.close()


@contextmanager
def _streams(url: str, count: int) -> Iterator[list[_Stream]]:
    """``count`` event streams, each served (its first view received), until the block ends."""
    with ExitStack() as stack:
        streams = []
        for k in range(count):
            stream = _Stream(url, "/api/events" if k % 2 else "/api/supervisor/events")
            stack.callback(stream.close)
            streams.append(stream)
        for stream in streams:
            stream.next_event()
            assert stream.seen.startswith(b"HTTP/1.1 200"), stream.seen[:80]
        yield streams


def test_the_streams_beyond_the_cap_are_refused_and_the_workers_press_still_served(
    tmp_path: Path,
) -> None:
    """Over real HTTP, against a served cell: with `MAX_STREAMS` screens open, one more
    stream gets a 503 that says why and when to ask again, while the worker's press is
    accepted and every open screen still gets the views; once they close, a stream is
    served again."""
    station = parse_station(STATION, "test station")
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with (
        CellThread(setup, station, store, speed=4.0) as cell,
        httpx.Client(base_url=cell.url, timeout=30) as client,
    ):
        with _streams(cell.url, MAX_STREAMS) as streams:
            for path in ("/api/events", "/api/supervisor/events"):
                refused = client.get(path)
                assert refused.status_code == 503
                assert refused.headers["Retry-After"] == "1"
                assert refused.json() == {"detail": "too many event streams at once: try again"}
            assert _press(client) == "accepted"
            for stream in streams:
                stream.next_event()
        deadline = time.monotonic() + 30
        while True:  # the server lets a stream go once it sees its screen gone
            with client.stream("GET", "/api/events") as again:
                if again.status_code == 200:
                    break
            assert time.monotonic() < deadline, "no stream served after the screens closed"
            time.sleep(0.1)


def _press(client: httpx.Client) -> str:
    """Press "done" on the worker's instruction as soon as there is one; the result."""
    deadline = time.monotonic() + 30
    while True:
        view = worker_view(client)
        if view.token is not None:
            answer = client.post("/api/done", json={"token": view.token})
            assert answer.status_code == 200, answer.text
            result: str = answer.json()["result"]
            if result == "accepted" or time.monotonic() > deadline:
                return result
        assert time.monotonic() < deadline, "no instruction to confirm"
        time.sleep(0.02)
