"""`cokit cell` and `cokit robot-sim`: bad input refused cleanly; a run played end to end."""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from typer.testing import CliRunner

from cokitting.cli import app
from cokitting.cli.cell import parse_robot
from cokitting.store import CellEvent, RunStatus, RunStore, describe
from hostile_input import stopped_by

STATION = """
name: cli-cell
rack: {length: 1.6}
worker: {height: 180}
box_change_time: 0.3
alpha: 0.8
kits:
  orders: [["1", "3", "6", "8"]]
objects:
  - {id: "1", x: 0.1, height: 60, weight: 1, human_duration: 0.4, robot_can_pick: false, strain: 5}
  - {id: "3", x: 0.5, height: 30, weight: 6, human_duration: 0.5, robot_duration: 0.8, strain: 9}
  - {id: "6", x: 1.1, height: 90, weight: 5, human_duration: 0.6, robot_duration: 0.5, strain: 8}
  - {id: "8", x: 1.5, height: 120, weight: 1, human_duration: 0.7, robot_duration: 0.4, strain: 4}
"""
COKIT = [sys.executable, "-c", "from cokitting.cli import main; main()"]


@pytest.fixture
def station_file(tmp_path: Path) -> Path:
    path = tmp_path / "station.yaml"
    path.write_text(STATION)
    return path


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--robot", "nowhere"], "--robot: expected sim or HOST:PORT"),
        (["--robot", "host:70000"], "--robot"),
        (["--speed", "0"], "'--speed': Value error, must be more than 0"),
        (["--speed", "nan"], "'--speed': Value error, must be a finite number"),
        (["--speed", "inf"], "'--speed': Value error, must be a finite number"),
        (["--time-limit", "nan"], "'--time-limit': Value error, must be a finite number"),
        (["--press-guard", "nan"], "'--press-guard'"),
        (["--press-guard", "inf"], "'--press-guard'"),
        (["--time-limit", "-1"], "'--time-limit': Value error, must be more than 0"),
        (["--kits", "0"], "'--kits': Input should be greater than or equal to 1"),
        (["--press-guard", "-1"], "'--press-guard'"),
        (["--port", "70000"], "--port"),
        (["--kits", "5"], "lists 1 kits, not 5"),
        (["--worker-model", "w.json"], "--worker-model: the plans use nominal durations"),
        (["--durations", "learned", "--worker-model", "no.json"], "--worker-model: no.json"),
    ],
)
def test_bad_options_are_refused(station_file: Path, arguments: list[str], message: str) -> None:
    result = CliRunner().invoke(app, ["cell", str(station_file), *arguments])
    assert result.exit_code == 2
    assert message in result.stderr
    assert result.stdout == ""


def test_a_bad_station_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(STATION.replace("box_change_time: 0.3", "box_change_time: -1"))
    result = CliRunner().invoke(app, ["cell", str(bad)])
    assert result.exit_code == 2
    assert "box_change_time" in result.stderr
    assert result.stdout == ""
    missing = CliRunner().invoke(app, ["robot-sim", str(tmp_path / "none.yaml")])
    assert missing.exit_code == 2
    assert "none.yaml" in missing.stderr


def test_a_port_in_use_is_refused(station_file: Path, tmp_path: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = CliRunner().invoke(
            app,
            ["cell", str(station_file), "--port", str(port), "--db", f"sqlite:///{tmp_path}/r.db"],
        )
    assert result.exit_code == 2
    assert f"cannot serve on 127.0.0.1:{port}" in result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr  # one line
    with RunStore(f"sqlite:///{tmp_path}/r.db") as store:
        assert store.runs() == []  # and no run left behind


def test_a_robot_out_of_reach_is_refused_before_a_run_is_made(
    station_file: Path, tmp_path: Path
) -> None:
    with socket.socket() as closed:
        closed.bind(("127.0.0.1", 0))
        port = closed.getsockname()[1]  # nobody listens there
    db = f"sqlite:///{tmp_path}/r.db"
    arguments = ["--robot", f"127.0.0.1:{port}", "--robot-timeout", "0.3", "--port", "0"]
    result = CliRunner().invoke(app, ["cell", str(station_file), *arguments, "--db", db])
    assert result.exit_code == 2
    reaching, refused = result.stderr.splitlines()  # what it waits for, then why it stops
    assert reaching == f"reaching the robot at 127.0.0.1:{port} (for at most 0.3 s)"
    assert f"--robot: cannot reach the robot at 127.0.0.1:{port} within 0.3 s" in refused
    with RunStore(db) as store:
        assert store.runs() == []


def test_robot_addresses() -> None:
    assert parse_robot("sim") is None
    address = parse_robot("10.0.0.7:7000")
    assert address is not None and (address.host, address.port) == ("10.0.0.7", 7000)
    address = parse_robot("[::1]:7000")
    assert address is not None and address.host == "::1"
    for text in ("7000", ":7000", "host:", "host:port"):
        with pytest.raises(ValueError):
            parse_robot(text)


def _read_until(process: subprocess.Popen[str], pattern: str) -> re.Match[str]:
    assert process.stdout is not None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        if not line:
            break
        match = re.search(pattern, line)
        if match:
            return match
    raise AssertionError(f"no line matching {pattern!r}")


@pytest.fixture
def processes() -> Iterator[list[subprocess.Popen[str]]]:
    started: list[subprocess.Popen[str]] = []
    yield started
    for process in started:
        if process.poll() is None:
            process.kill()
            process.wait()


@pytest.mark.slow
def test_the_cell_against_the_robot_simulator_command(
    station_file: Path, tmp_path: Path, processes: list[subprocess.Popen[str]]
) -> None:
    """Two commands, as on the floor: the controller (simulated) and the cell, played by a
    worker who presses the robot's button once and the screen's "done" otherwise."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    robot = subprocess.Popen(
        [*COKIT, "robot-sim", str(station_file), "--port", "0", "--speed", "4"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    processes.append(robot)
    robot_port = _read_until(robot, r"simulator on 127\.0\.0\.1:(\d+)").group(1)
    db = f"sqlite:///{tmp_path / 'runs.db'}"
    cell = subprocess.Popen(
        [
            *COKIT,
            "cell",
            str(station_file),
            "--robot",
            f"127.0.0.1:{robot_port}",
            "--port",
            "0",
            "--db",
            db,
            "--press-guard",
            "0",
            "--autostart",
            "--exit-when-done",
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    processes.append(cell)
    url = _read_until(cell, r"worker's screen: (http://\S+)/").group(1)
    with httpx.Client(base_url=url, timeout=10) as client:
        view = client.get("/api/state").json()
        while view["instruction"] != "box":
            time.sleep(0.02)
            view = client.get("/api/state").json()
        assert robot.stdin is not None
        robot.stdin.write("\n")  # the button wired to the controller confirms the box change
        robot.stdin.flush()
        while client.get("/api/state").json()["token"] == view["token"]:
            time.sleep(0.02)
        _confirm(client, None)  # the rest on the screen
    out, errors = cell.communicate(timeout=30)
    assert cell.returncode == 0, errors
    assert "1 kits done" in out
    assert robot.stdin is not None
    robot.stdin.write("quit\n")
    robot.stdin.flush()
    assert robot.wait(timeout=30) == 0
    with RunStore(db) as store:
        [summary] = store.runs()
        stored = store.load(summary.id)
    assert summary.status == RunStatus.FINISHED
    assert sorted(p.object for p in stored.picks) == ["1", "3", "6", "8"]


@pytest.mark.parametrize(
    ("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "sigterm"]
)
def test_a_signal_stops_the_robot_simulator_command_with_its_status(
    station_file: Path,
    processes: list[subprocess.Popen[str]],
    signum: signal.Signals,
    status: int,
) -> None:
    robot = subprocess.Popen(
        [*COKIT, "robot-sim", str(station_file), "--port", "0"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    processes.append(robot)
    port = int(_read_until(robot, r"simulator on 127\.0\.0\.1:(\d+)").group(1))
    with socket.create_connection(("127.0.0.1", port), timeout=10) as controller:
        controller.sendall(b"PING 1\n")
        assert controller.recv(1)  # a link is up (the simulator answers: no HELLO yet)
        robot.send_signal(signum)
        _, errors = robot.communicate(timeout=30)
    assert robot.returncode == status, errors
    assert f"stopped by {signum.name}" in errors and "Traceback" not in errors


@pytest.mark.parametrize(
    ("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "sigterm"]
)
def test_a_signal_while_the_robot_is_waited_for_stops_the_start_at_once(
    station_file: Path, tmp_path: Path, signum: signal.Signals, status: int
) -> None:
    with socket.socket() as closed:  # a port nobody listens on
        closed.bind(("127.0.0.1", 0))
        port = closed.getsockname()[1]
    db = f"sqlite:///{tmp_path / 'runs.db'}"
    command = [*COKIT, "cell", str(station_file), "--robot", f"127.0.0.1:{port}",
               "--robot-timeout", "3600", "--port", "0", "--db", db]  # fmt: skip
    stopped = stopped_by(signum, command, after="reaching the robot at", timeout=30)
    assert stopped.returncode == status, stopped.stderr
    said = f"stopped while the robot was waited for; no run was started (by {signum.name})"
    assert said in stopped.stderr
    assert "Traceback" not in stopped.stderr
    with RunStore(db) as store:
        assert store.runs() == []


def _confirm(client: httpx.Client, count: int | None) -> None:
    """Confirm instructions as they come: ``count`` of them, or until the run is over (the
    cell, told to exit when done, then stops serving). As the supervisor, answer that a
    pick the robot forgot (its embedded controller restarted with the cell) is not in the
    box."""
    done, deadline = 0, time.monotonic() + 60
    while (count is None or done < count) and time.monotonic() < deadline:
        try:
            view = client.get("/api/state").json()
            if view["instruction"] == "finished":
                return
            if view["token"] is not None:
                answer = client.post("/api/done", json={"token": view["token"]}).json()
                done += answer["result"] == "accepted"
            question = client.get("/api/supervisor").json()["question"]
            if question is not None and question["required"]:
                resolution = {"job": question["job"], "placed": False}
                client.post("/api/supervisor/resolve", json=resolution)
        except httpx.TransportError:
            if count is None:
                return
            raise
        time.sleep(0.02)


def _until_a_pick_is_stored(db: str, seconds: float = 60) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        with RunStore(db) as store:
            runs = store.runs()
            if runs and store.load(runs[0].id).picks:
                return
        time.sleep(0.05)
    raise AssertionError(f"no pick stored within {seconds} s")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "sigterm"]
)
def test_a_signal_mid_kit_stops_the_cell_then_the_run_resumes_at_once(
    station_file: Path,
    tmp_path: Path,
    processes: list[subprocess.Popen[str]],
    signum: signal.Signals,
    status: int,
) -> None:
    """Ctrl-C and SIGTERM alike: the cell exits 128 + the signal, its run left running in
    the store with the stop noted (naming the signal) and its lease given up, and the next
    `cokit cell` resumes it without waiting for the lease to run out."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    db = f"sqlite:///{tmp_path / 'runs.db'}"
    command = [*COKIT, "cell", str(station_file), "--port", "0", "--db", db,
               "--press-guard", "0", "--autostart", "--exit-when-done"]  # fmt: skip
    first = subprocess.Popen(  # a robot at its own pace: mid-kit still when the signal comes
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    processes.append(first)
    with httpx.Client(
        base_url=_read_until(first, r"worker's screen: (http://\S+)/").group(1)
    ) as client:
        _confirm(client, 1)  # the box change: object 1, the human's alone, is left to pick
    _until_a_pick_is_stored(db)  # the robot's, meanwhile
    first.send_signal(signum)
    _, errors = first.communicate(timeout=30)
    assert first.returncode == status, errors
    assert f"stopped by {signum.name}: run 1 stays in the store" in errors
    assert "Traceback" not in errors
    with RunStore(db) as store:
        [summary] = store.runs()
        stopped = store.load(summary.id)
        assert store.lease(summary.id, time.time()) is None
    before = stopped.picks
    assert summary.status == RunStatus.RUNNING and before
    [note] = [n for n in stopped.notes if n.kind == CellEvent.COORDINATOR_STOPPED]
    assert describe(note) == f"coordinator stopped by {signum.name}: the run can be resumed"
    second = subprocess.Popen(
        [*command, "--speed", "4"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    processes.append(second)
    with httpx.Client(
        base_url=_read_until(second, r"worker's screen: (http://\S+)/").group(1)
    ) as client:
        _confirm(client, None)
    _out, errors = second.communicate(timeout=30)
    assert second.returncode == 0, errors
    assert f"resumed run {summary.id}" in errors
    with RunStore(db) as store:
        [again] = store.runs()
        stored = store.load(again.id)
    assert again.status == RunStatus.FINISHED
    assert all(p in stored.picks for p in before)
    assert sorted(p.object for p in stored.picks) == ["1", "3", "6", "8"]


@pytest.mark.slow
def test_one_coordinator_per_run_and_kill_9_then_the_run_resumes_at_once(
    station_file: Path, tmp_path: Path, processes: list[subprocess.Popen[str]]
) -> None:
    """A second `cokit cell` on the run another one drives is refused, saying who drives it;
    once that one is killed (kill -9: it gives nothing up), the next takes the run at once."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    robot = subprocess.Popen(
        [*COKIT, "robot-sim", str(station_file), "--port", "0", "--speed", "4"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    processes.append(robot)
    robot_port = _read_until(robot, r"simulator on 127\.0\.0\.1:(\d+)").group(1)
    db = f"sqlite:///{tmp_path / 'runs.db'}"
    command = [*COKIT, "cell", str(station_file), "--robot", f"127.0.0.1:{robot_port}",
               "--port", "0", "--db", db, "--press-guard", "0", "--autostart",
               "--exit-when-done"]  # fmt: skip
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    processes.append(first)
    with httpx.Client(
        base_url=_read_until(first, r"worker's screen: (http://\S+)/").group(1)
    ) as client:
        _confirm(client, 1)
    second = subprocess.run(
        command, capture_output=True, text=True, env=env, timeout=60, check=False
    )
    assert second.returncode == 2
    assert "is driven by cokit cell on" in second.stderr and "Traceback" not in second.stderr
    first.send_signal(signal.SIGKILL)
    first.wait()
    third = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    processes.append(third)
    with httpx.Client(
        base_url=_read_until(third, r"worker's screen: (http://\S+)/").group(1)
    ) as client:
        _confirm(client, None)
    _out, errors = third.communicate(timeout=30)
    assert third.returncode == 0, errors
    with RunStore(db) as store:
        [summary] = store.runs()
        stored = store.load(summary.id)
    assert summary.status == RunStatus.FINISHED
    assert sorted(p.object for p in stored.picks) == ["1", "3", "6", "8"]
    resumed = [n for n in stored.notes if n.kind == CellEvent.COORDINATOR_RESUMED]
    assert len(resumed) == 1 and "taken over from cokit cell on" in describe(resumed[0])
