"""The cell's start-up order: a start that cannot be leaves no run behind, and says why."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
import sqlite3
import tempfile
from pathlib import Path
from typing import Any

import httpx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cokitting.cell.driver import DriverTiming
from cokitting.cell.runner import CellOptions, CellStartError, EmbeddedRobot, LiveCell, RobotAddress
from cokitting.cell.setup import cell_setup, reachable
from cokitting.cell.views import LinkView, SupervisorView, WorkerView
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


def test_a_locked_store_leaves_no_run_and_says_so_in_one_line(
    run: Any, station: Station, store: RunStore, fast_timing: DriverTiming
) -> None:
    """Another process holding the store's lock at start-up: the cell waits its store
    patience for it, then refuses to start, in one line, with no run left behind."""
    setup = cell_setup(station, Mode.ONLINE, store_patience=0.2)
    cell = LiveCell(setup, embedded(station, fast_timing), store, PLANNER)
    with contextlib.closing(
        sqlite3.connect(store.engine.url.database, isolation_level=None)
    ) as lock:
        lock.execute("BEGIN IMMEDIATE")
        with pytest.raises(
            CellStartError, match=r"^--db: .* in 0\.2 s: database is locked; no run"
        ) as failed:
            run(cell.start())
        lock.execute("ROLLBACK")
    assert "\n" not in str(failed.value)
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


# ---- a misbehaving controller against a served cell ------------------------------------

#: Fields as a controller gets them wrong; ``{job}``, ``{next}``, ``{object}`` and ``{ping}``
#: stand for the last pick asked of it, the job after it, its object and the last PING.
_JOBS = st.sampled_from(["{job}", "{job}", "{next}", "0", "1", "999999999", "-1", "01", "x"])
_OBJECTS = st.sampled_from(["{object}", "{object}", "1", "3", "8", "99", "-", "X" * 17, "é"])
_XS = st.sampled_from(["0", "1.6", "0.8", "-999.9999", "999.9999", "1.60000", "nan", "1e3"])
_COUNTS = st.sampled_from(["0", "1", "2", "999999999", "1000000000"])
_REASONS = st.sampled_from(["BUSY", "NOT_READY", "STALE_JOB", "UNKNOWN_OBJECT", "BAD_LINE",
                            "NO_HELLO", "VERSION", "WHATEVER"])  # fmt: skip
_STATUS = st.builds(
    "STATUS {} {} {} {} {} {}".format,
    st.sampled_from(["IDLE", "PICKING", "HOLDING", "DONE", "LOST", "picking"]),
    _JOBS,
    _OBJECTS,
    _XS,
    st.sampled_from(["0", "1", "2"]),
    _COUNTS,
)
#: What a misbehaving controller sends: lines of the protocol with their fields wrong or
#: out of turn, answers to what was never asked, greetings again, and lines that are none.
_CONTROLLER_LINES = st.one_of(
    _STATUS,
    _STATUS,
    st.builds("ACCEPTED {} {}".format, _JOBS, _OBJECTS),
    st.builds("REFUSED {} {}".format, _JOBS, _REASONS),
    st.builds("PONG {}".format, st.sampled_from(["{ping}", "0", "1", "999999999"])),
    st.sampled_from(["HELLO 2 evil", "HELLO 1 evil", "HELLO 3 other", "ERROR BAD_LINE"]),
    st.builds("ERROR {}".format, _REASONS),
    st.text(max_size=120),
    st.binary(max_size=120),
    st.sampled_from(["STATUS " + "9" * 5000, "\r", " STATUS IDLE 0 - 0 0 0", "PONG  1"]),
)


class MisbehavingController:
    """A controller that greets as it should, answers the pings (or the link would drop
    at once), then sends ``script``, a line every few milliseconds, over whatever
    connections the cell opens."""

    def __init__(self, script: list[str | bytes]) -> None:
        self.script = iter(script)
        self.fields = {"{job}": "1", "{next}": "2", "{object}": "3", "{ping}": "0"}
        self.sent_all = asyncio.Event()
        self.server: asyncio.Server | None = None
        self.heard: list[str] = []  # the cell's lines but its pings

    async def start(self) -> int:
        self.server = await asyncio.start_server(self._serve, "127.0.0.1", 0)
        return int(self.server.sockets[0].getsockname()[1])

    async def close(self) -> None:
        if self.server is not None:
            self.server.close()

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        answering: asyncio.Task[None] | None = None
        try:
            await reader.readline()  # HELLO 2
            writer.write(b"HELLO 2 evil\nSTATUS IDLE 0 - 1.6 0 0\n")
            answering = asyncio.create_task(self._answer(reader, writer))
            for line in self.script:
                writer.write(self._filled(line) + b"\n")
                await writer.drain()
                await asyncio.sleep(0.005)
            self.sent_all.set()
            await answering
        except ConnectionError:
            pass  # the cell dropped the link: it opens another
        finally:
            if answering is not None:
                answering.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await answering
            writer.close()

    async def _answer(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        with contextlib.suppress(ConnectionError):  # the cell dropped the link
            await self._answer_lines(reader, writer)

    async def _answer_lines(
        self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter
    ) -> None:
        while line := await reader.readline():
            words = line.decode().split()
            if words[:1] == ["PING"]:
                self.fields["{ping}"] = words[1]
                writer.write(f"PONG {words[1]}\n".encode())
                continue
            self.heard.append(line.decode().strip())
            if words[:1] == ["PICK"]:
                job, obj = words[1], words[2]
                self.fields.update({"{job}": job, "{next}": str(int(job) + 1), "{object}": obj})

    def _filled(self, line: str | bytes) -> bytes:
        if isinstance(line, bytes):
            return line
        for field, value in self.fields.items():
            line = line.replace(field, value)
        return line.encode("utf-8", "surrogatepass")


class _Failures(logging.Handler):
    """Every log record that carries a traceback."""

    def __init__(self) -> None:
        super().__init__()
        self.records: list[logging.LogRecord] = []

    def emit(self, record: logging.LogRecord) -> None:
        if record.exc_info is not None:
            self.records.append(record)


@pytest.mark.slow
@settings(
    max_examples=4,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(script=st.lists(_CONTROLLER_LINES, min_size=40, max_size=120))
def test_a_misbehaving_controller_never_brings_the_served_cell_down(
    run: Any, station: Station, fast_timing: DriverTiming, script: list[str | bytes]
) -> None:
    """Whatever the controller sends, the cell keeps serving its screens, takes the
    worker's presses, logs no traceback, and stops cleanly; what it stored reads back."""
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0, autostart=True)
    failures = _Failures()
    logging.getLogger("cokitting").addHandler(failures)

    async def scenario(store: RunStore) -> int:
        controller = MisbehavingController(script)
        port = await controller.start()
        options = CellOptions(robot=RobotAddress("127.0.0.1", port), port=0, timing=fast_timing)
        cell = LiveCell(setup, options, store, PLANNER)
        await cell.start()
        try:
            assert cell.coordinator is not None
            async with httpx.AsyncClient(base_url=cell.url, timeout=30) as client:
                while not controller.sent_all.is_set():
                    await _screens_answer(client)
                    await asyncio.sleep(0.05)
                await _screens_answer(client, press=True)
            assert any(line.startswith("PICK ") for line in controller.heard)  # it had work
            return cell.coordinator.run_id or 0
        finally:
            await cell.close()
            await controller.close()

    try:
        with tempfile.TemporaryDirectory() as folder:
            store = RunStore(f"sqlite:///{Path(folder) / 'runs.db'}")
            run_id = run(scenario(store))
            stored = store.load(run_id)
            store.close()
    finally:
        logging.getLogger("cokitting").removeHandler(failures)
    assert stored.summary.status in (RunStatus.RUNNING, RunStatus.FINISHED, RunStatus.FAILED)
    assert not failures.records, [r.getMessage() for r in failures.records]


async def _screens_answer(client: httpx.AsyncClient, *, press: bool = False) -> None:
    """Both screens are served; with ``press``, the worker's "done" is answered too."""
    view = WorkerView.model_validate((await client.get("/api/state")).json())
    SupervisorView.model_validate((await client.get("/api/supervisor")).json())
    LinkView.model_validate((await client.get("/api/link")).json())
    if press and view.token is not None:
        answer = await client.post("/api/done", json={"token": view.token})
        assert answer.status_code == 200, answer.text
