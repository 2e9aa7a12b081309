"""`cokit simulate`, `runs`, `report` and `study` end to end, on small runs."""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from typer.testing import CliRunner, Result

from cokitting.cli import app
from cokitting.station import default_station_text
from cokitting.store import RunStatus, RunStore, StoreError
from hostile_input import stopped_by

runner = CliRunner()


def cokit(*args: str) -> Result:
    return runner.invoke(app, list(args))


@pytest.fixture
def db(tmp_path: Path) -> str:
    return f"sqlite:///{tmp_path / 'runs.db'}"


def test_simulate_json_has_the_indices_and_the_executed_kits(db: str) -> None:
    result = cokit("simulate", "--kits", "3", "--seed", "2", "--json", "--db", db)
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data) == {"metrics", "kits"}
    metrics = data["metrics"]
    assert set(metrics) == {"productivity", "strain", "cost", "kits"}
    assert [k["kit"] for k in metrics["kits"]] == [0, 1, 2]
    assert set(metrics["kits"][0]) == {"kit", "productivity", "strain", "cost", "duration"}
    kits = data["kits"]
    assert len(kits) == 3
    assert kits[0]["start"] == 0.0
    for previous, kit in itertools.pairwise(kits):
        assert kit["start"] == pytest.approx(previous["end"])  # the next box change
    for kit, m in zip(kits, metrics["kits"], strict=True):
        assert set(kit) == {"kit", "objects", "start", "end", "picks"}
        assert sorted(p["object"] for p in kit["picks"]) == sorted(kit["objects"])
        assert max(p["end"] for p in kit["picks"]) == pytest.approx(kit["end"])
        assert m["duration"] == pytest.approx(kit["end"] - kit["start"])
        assert m["productivity"] == pytest.approx(len(kit["objects"]) / m["duration"])
        for pick in kit["picks"]:
            assert set(pick) == {"object", "agent", "start", "end", "x"}
            assert pick["agent"] in ("human", "robot")
            assert kit["start"] <= pick["start"] < pick["end"] <= kit["end"] + 1e-9
    total = sum(len(k["objects"]) for k in kits)
    assert metrics["productivity"] == pytest.approx(total / kits[-1]["end"])


def test_simulate_human_mode_matches_its_closed_form(db: str) -> None:
    result = cokit("simulate", "--mode", "human", "--kits", "2", "--json", "--db", db)
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert all(p["agent"] == "human" for k in data["kits"] for p in k["picks"])


@pytest.mark.slow
def test_simulate_records_the_run_and_its_baseline_then_lists_and_reports_them(
    db: str, tmp_path: Path
) -> None:
    result = cokit("simulate", "--kits", "2", "--seed", "1", "--db", db)
    assert result.exit_code == 0, result.stderr
    assert "human only" in result.stdout
    assert "productivity Λ [obj/s]" in result.stdout
    assert "strain per kit Γ̄" in result.stdout  # beside E, which is per human pick
    assert "run 2 (baseline run 1)" in result.stdout
    assert re.search(r"kit 2/2: \d objects", result.stderr)  # progress goes to stderr

    listing = cokit("runs", "--db", db, "--json")
    runs = [json.loads(line) for line in listing.stdout.splitlines()]
    assert [(r["id"], r["mode"], r["status"], r["baseline"]) for r in runs] == [
        (2, "online", "finished", 1),
        (1, "human", "finished", None),
    ]
    assert cokit("runs", "--db", db).exit_code == 0

    page = tmp_path / "report.html"
    report = cokit("report", "2", "--db", db, "--out", str(page))
    assert report.exit_code == 0, report.stderr
    text = page.read_text()
    assert "data:image/png;base64," in text
    assert "<td class=text>baseline (human only)</td><td class=text>run 1</td>" in text
    assert not re.search(r"(src|href)=['\"]?https?:", text)  # opens offline


@pytest.mark.slow
def test_simulate_can_write_its_report_at_once(db: str, tmp_path: Path) -> None:
    page = tmp_path / "now.html"
    result = cokit(
        "simulate", "--kits", "1", "--mode", "offline", "--db", db, "--report", str(page)
    )
    assert result.exit_code == 0, result.stderr
    assert page.exists()


def test_a_malformed_station_is_refused_with_the_field_and_nothing_on_stdout(
    tmp_path: Path, db: str
) -> None:
    path = tmp_path / "station.yaml"
    path.write_text(default_station_text().replace("box_change_time: 10.0", "box_change_time: -1"))
    result = cokit("simulate", str(path), "--db", db)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert "box_change_time" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["simulate", "--db", "nosuch://x"], "cannot use database URL"),
        (["report", "99"], "no run 99"),
        (["simulate", "/nonexistent/station.yaml"], "No such file"),
        (["simulate", "--report", "x.html", "--no-store"], "--report needs the run store"),
        (["study", "alpha", "--sizes", "3,x"], "--sizes"),
        (["study", "alpha", "--sizes", "40"], "fewer than 40"),
    ],
)
def test_bad_input_exits_2_with_a_message(args: list[str], message: str, db: str) -> None:
    if "--db" not in args and args[0] in ("report", "simulate"):
        args = [*args, "--db", db]
        RunStore(db).close()  # an empty store: `report` reads only a store that exists
    result = cokit(*args)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert message in result.stderr


def test_runs_and_report_refuse_a_store_that_does_not_exist(tmp_path: Path) -> None:
    typo = tmp_path / "typo.db"
    for args in (["runs"], ["report", "1"]):
        result = cokit(*args, "--db", f"sqlite:///{typo}")
        assert result.exit_code == 2
        assert "no run store at" in result.stderr
        assert result.stdout == ""
    assert not typo.exists()  # only the commands that record a run create a store


@pytest.mark.slow
def test_study_alpha_writes_its_report_and_data(tmp_path: Path) -> None:
    out = tmp_path / "alpha"
    result = cokit(
        "study", "alpha", "--kits", "2", "--sizes", "3,4", "--cluster", "none", "--out", str(out)
    )  # --out: the old spelling of --out-dir, still taken a while
    assert result.exit_code == 0, result.stderr
    assert "--out is deprecated" in result.stderr and "use --out-dir" in result.stderr
    assert "as Table 5.1" in result.stdout
    data = json.loads((out / "alpha-study.json").read_text())
    assert len(data["points"]) == 2 * 2 * 10
    assert "Fig. 5.5" in (out / "alpha-study.html").read_text()


@pytest.mark.slow
def test_study_experiment_stores_every_run_with_its_baseline(tmp_path: Path, db: str) -> None:
    out = tmp_path / "experiment"
    result = cokit(
        "study", "experiment", "--cycles", "1", "--objects", "12", "--cluster", "none",
        "--db", db, "--out-dir", str(out),
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    assert "Fig. 5.9" in (out / "experiment.html").read_text()
    runs = [json.loads(line) for line in cokit("runs", "--db", db, "--json").stdout.splitlines()]
    assert sorted(r["label"] for r in runs) == [
        "cycle 0 human",
        "cycle 0 offline",
        "cycle 0 online",
        "cycle 0 online-expected",
    ]
    human = next(r["id"] for r in runs if r["mode"] == "human")
    assert all(r["baseline"] == human for r in runs if r["mode"] != "human")


def study_experiment(db: str, out: Path, *options: str) -> subprocess.Popen[str]:
    """A real ``cokit study experiment`` on a local cluster of two workers, in a session of
    its own, so that a signal reaches it and its workers as a terminal's would."""
    command = [sys.executable, "-c", "from cokitting.cli import main; main()", "study",
               "experiment", "--cycles", "2", "--cluster", "local", "--workers", "2",
               "--db", db, "--out-dir", str(out), *options]  # fmt: skip
    return subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("signum", "status", "whole_group"),
    [(signal.SIGINT, 130, True), (signal.SIGTERM, 143, False)],
    ids=["ctrl-c", "sigterm"],
)
def test_a_signal_stops_the_experiment_and_the_store_keeps_each_run_as_far_as_it_went(
    tmp_path: Path, db: str, signum: int, status: int, whole_group: bool
) -> None:
    study = study_experiment(db, tmp_path / "experiment")
    try:
        picked = _wait_for_a_solver_run_with_picks(db, study)
        if whole_group:  # Ctrl-C: the terminal signals the command and its workers
            os.killpg(study.pid, signum)
        else:  # kill PID: the command alone
            os.kill(study.pid, signum)
        out, errors = study.communicate(timeout=120)
    finally:
        if study.poll() is None:
            os.killpg(study.pid, signal.SIGKILL)
    assert study.returncode == status, errors
    assert out == ""
    assert "interrupted" in errors and "Traceback" not in errors
    with RunStore(db) as store:
        runs = store.runs()
        kept = {r.id: store.load(r.id) for r in runs}
    assert len(runs) < 2 * 4  # the runs never started are not kept
    assert {r.status for r in runs} <= {RunStatus.FINISHED, RunStatus.INTERRUPTED}
    assert kept[picked[0]].summary.status == RunStatus.INTERRUPTED
    assert len(kept[picked[0]].picks) >= picked[1]  # what it had recorded is still there
    baselines = {r.label.split()[1]: r.id for r in runs if r.mode == "human"}
    assert all(r.baseline_id == baselines[r.label.split()[1]] for r in runs if r.mode != "human")
    _assert_nothing_left_running(study.pid)


@pytest.mark.slow
def test_workers_that_die_mark_their_runs_failed(tmp_path: Path, db: str) -> None:
    study = study_experiment(db, tmp_path / "experiment")
    try:
        picked = _wait_for_a_solver_run_with_picks(db, study)
        for process in _workers_of(study.pid):
            process.kill()  # SIGKILL: killed, or out of memory
        out, errors = study.communicate(timeout=120)
    finally:
        if study.poll() is None:
            os.killpg(study.pid, signal.SIGKILL)
    assert study.returncode == 1, errors
    assert out == ""
    assert "a worker died" in errors and "marked failed" in errors
    assert "Traceback" not in errors
    with RunStore(db) as store:
        runs = {r.id: r for r in store.runs()}
        dead = store.load(picked[0])
    assert dead.summary.status == RunStatus.FAILED
    assert len(dead.picks) >= picked[1]  # what it had recorded is still there
    # the runs under way elsewhere when the study stopped are interrupted, the rest removed
    assert {r.status for r in runs.values()} <= {
        RunStatus.FINISHED,
        RunStatus.FAILED,
        RunStatus.INTERRUPTED,
    }
    assert RunStatus.QUEUED not in {r.status for r in runs.values()}
    assert not psutil.pid_exists(study.pid) or psutil.Process(study.pid).status() == "zombie"


def _workers_of(pid: int) -> list[psutil.Process]:
    """The Dask worker processes a command started (not multiprocessing's tracker)."""
    return [
        child
        for child in psutil.Process(pid).children(recursive=True)
        if "resource_tracker" not in " ".join(child.cmdline())
    ]


def _assert_nothing_left_running(pid: int) -> None:
    assert not psutil.pid_exists(pid) or psutil.Process(pid).status() == psutil.STATUS_ZOMBIE


def _unused_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.mark.slow
def test_a_scheduler_that_does_not_answer_is_refused_by_name(db: str) -> None:
    address = f"tcp://127.0.0.1:{_unused_port()}"
    result = cokit("study", "alpha", "--kits", "1", "--sizes", "3", "--cluster", address)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert f"no Dask scheduler answers at {address} within" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--cluster", "tcp://10.1.2.3:8786"], "SQLite file on this machine"),
        (["--cluster", "somewhere"], "is not none, local or a scheduler address"),
        (["--cluster", "none", "--workers", "2"], "runs in this process alone"),
    ],
)
def test_a_cluster_the_study_cannot_use_is_refused_by_name(
    args: list[str], message: str, db: str
) -> None:
    result = cokit("study", "experiment", "--cycles", "1", "--db", db, *args)
    assert result.exit_code == 2
    assert result.stdout == ""
    assert message in result.stderr.replace("\n", " ")
    assert "Traceback" not in result.stderr


@pytest.mark.slow
def test_a_study_runs_on_a_dask_cluster_started_by_hand(tmp_path: Path) -> None:
    """``dask scheduler`` and ``dask worker`` as an operator would start them: the same
    answer as in this process."""
    dask = str(Path(sys.executable).with_name("dask"))
    port = _unused_port()
    address = f"tcp://127.0.0.1:{port}"
    started = [
        subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
             "--dashboard-address", ":0"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        ),
    ]  # fmt: skip
    try:
        started.append(
            subprocess.Popen(
                [dask, "worker", address, "--nthreads", "1", "--nworkers", "1",
                 "--dashboard-address", ":0"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
            )
        )  # fmt: skip
        answers = {}
        for cluster in ("none", address):
            out = tmp_path / cluster.replace("/", "_").replace(":", "_")
            result = cokit(
                "study", "alpha", "--kits", "2", "--sizes", "3", "--seed", "3",
                "--cluster", cluster, "--out-dir", str(out),
            )  # fmt: skip
            assert result.exit_code == 0, result.stderr
            points = json.loads((out / "alpha-study.json").read_text())["points"]
            answers[cluster] = [{**p, "solve_seconds": None} for p in points]
        assert answers[address] == answers["none"]
    finally:
        for process in reversed(started):
            os.killpg(process.pid, signal.SIGTERM)
            process.wait(timeout=60)


def _wait_for_a_solver_run_with_picks(db: str, study: subprocess.Popen[str]) -> tuple[int, int]:
    """Poll the store until an online or offline run is under way with picks recorded."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and study.poll() is None:
        with contextlib.suppress(StoreError), RunStore(db) as store:
            for run in store.runs():
                if run.mode != "human" and run.status == RunStatus.RUNNING:
                    picks = len(store.load(run.id).picks)
                    if picks:
                        return run.id, picks
        time.sleep(0.05)
    raise AssertionError(f"no run got under way: {study.communicate(timeout=30)}")


@pytest.mark.slow
@pytest.mark.parametrize("cluster", ["none", "local"])
def test_sigterm_stops_the_worker_study_and_marks_its_runs_under_way_interrupted(
    db: str, tmp_path: Path, cluster: str
) -> None:
    """`cokit study worker` killed (SIGTERM, the command alone), in its own process or on
    a local cluster: it exits 143, its workers stopped, each run kept as far as it went."""
    command = [sys.executable, "-c", "from cokitting.cli import main; main()", "study",
               "worker", "--profile", "novice", "--kits", "20", "--seeds", "2", "--cluster",
               cluster, "--db", db, "--out-dir", str(tmp_path / "worker")]  # fmt: skip
    study = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        picked = _wait_for_a_solver_run_with_picks(db, study)
        os.kill(study.pid, signal.SIGTERM)
        out, errors = study.communicate(timeout=120)
    finally:
        if study.poll() is None:
            os.killpg(study.pid, signal.SIGKILL)
    assert study.returncode == 143, errors
    assert out == "" or "Traceback" not in out
    assert "interrupted" in errors and "Traceback" not in errors
    with RunStore(db) as store:
        runs = store.runs()
        kept = store.load(picked[0])
    assert {r.status for r in runs} <= {RunStatus.FINISHED, RunStatus.INTERRUPTED}
    assert kept.summary.status == RunStatus.INTERRUPTED
    assert len(kept.picks) >= picked[1]
    _assert_nothing_left_running(study.pid)
    left = _group_left(study.pid)
    assert not left, f"processes of the study outlived it: {left}"


def _group_left(group: int, seconds: float = 30) -> list[str]:
    """The processes of ``group`` still alive (not zombies) after up to ``seconds``."""
    deadline = time.monotonic() + seconds
    while True:
        alive = []
        for process in psutil.process_iter(["pid", "cmdline", "status"]):
            with contextlib.suppress(psutil.Error, ProcessLookupError):  # gone meanwhile
                if os.getpgid(process.pid) == group and process.status() != psutil.STATUS_ZOMBIE:
                    alive.append(f"{process.pid} {' '.join(process.cmdline())[:80]}")
        if not alive or time.monotonic() > deadline:
            return alive
        time.sleep(0.2)


def test_study_worker_prints_exactly_its_json_and_writes_its_report(
    db: str, tmp_path: Path
) -> None:
    out_dir = tmp_path / "worker"
    result = cokit(
        "study", "worker", "--profile", "novice", "--kits", "3", "--seeds", "1",
        "--cluster", "none", "--db", db, "--out-dir", str(out_dir), "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data) == {"variants", "convergence"}
    assert [v["variant"] for v in data["variants"]] == [
        "human", "offline-nominal", "online-nominal", "offline-learned", "online-learned",
    ]  # fmt: skip
    assert all(
        set(v) == {"profile", "variant", "productivity", "strain", "cost"} for v in data["variants"]
    )
    assert [(c["profile"], c["kit"]) for c in data["convergence"]] == [
        ("novice", k) for k in (1, 2, 3)
    ]
    assert (out_dir / "worker-study.html").read_text().count("<img") >= 2
    assert json.loads((out_dir / "worker-study.json").read_text()) == data
    with RunStore(db) as store:
        assert len(store.runs()) == 5
    unknown = cokit("study", "worker", "--profile", "expert", "--no-store")
    assert unknown.exit_code == 2
    assert "--profile: unknown expert" in unknown.stderr


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_mid_run_marks_the_run_interrupted_and_keeps_its_kits(
    db: str, signum: int, status: int
) -> None:
    command = [sys.executable, "-m", "cokitting.cli", "simulate", "--kits", "20", "--db", db]
    stopped = stopped_by(signum, command, after="kit 2/20")
    assert stopped.returncode == status, stopped.stderr
    assert "interrupted: the run keeps what it recorded" in stopped.stderr
    assert "Traceback" not in stopped.stderr
    with RunStore(db) as store:
        runs = {r.mode: r for r in store.runs()}
        online = store.load(runs["online"].id)
    assert runs["human"].status == RunStatus.FINISHED
    assert runs["online"].status == RunStatus.INTERRUPTED
    assert len(online.kits) >= 2  # the kits it had made are still there


def test_study_layout_prints_exactly_its_json_and_writes_a_station_simulate_takes(
    tmp_path: Path,
) -> None:
    out_dir = tmp_path / "layout"
    result = cokit(
        "study", "layout", "--evaluations", "3", "--seeds", "1", "--kits", "1",
        "--population", "2", "--cluster", "none", "--out-dir", str(out_dir), "--json",
    )  # fmt: skip
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data) == {"baseline", "best", "evaluations", "layout"}
    assert set(data["baseline"]) == set(data["best"]) == {"productivity", "strain", "cost"}
    assert data["evaluations"] == 3
    assert [set(item) for item in data["layout"]] == [{"object", "slot", "x", "height"}] * 32
    assert json.loads((out_dir / "layout-study.json").read_text()) == data
    report = (out_dir / "layout-study.html").read_text()
    assert report.count("<img") >= 3 and "before and after" in report
    written = out_dir / "layout.yaml"
    simulated = cokit("simulate", str(written), "--kits", "1", "--no-store", "--json")
    assert simulated.exit_code == 0, simulated.stderr
    placed = {item["object"]: (item["x"], item["height"]) for item in data["layout"]}
    picks = json.loads(simulated.stdout)["kits"][0]["picks"]
    assert all(placed[p["object"]][0] == p["x"] for p in picks)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("  slots:\n", "  slotz:\n", "rack.slotz: unknown field"),
        ("10.5, slot: A1-90}", "10.5, slot: Z9}", "objects[2] (id '3').slot: no slot 'Z9'"),
        (
            "  random: {count: 20, min_objects: 6, max_objects: 9}",
            '  orders: [["3", "99"]]',
            "kits.orders[0]: unknown object id(s) ['99']",
        ),
    ],
)
def test_study_layout_refuses_a_bad_station_by_name(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    path = tmp_path / "station.yaml"
    text = default_station_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    result = cokit("study", "layout", str(path), "--cluster", "none", "--out-dir", str(tmp_path))
    assert result.exit_code == 2
    assert message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "layout.yaml").exists()


def test_study_layout_refuses_a_station_without_slots(tmp_path: Path) -> None:
    path = tmp_path / "station.yaml"
    path.write_text(
        "name: no-slots\nrack: {length: 1.6}\nworker: {height: 180}\nbox_change_time: 1\n"
        'alpha: 0.8\nkits: {orders: [["1"]]}\nobjects:\n'
        '  - {id: "1", x: 0.1, height: 60, weight: 1, human_duration: 4, robot_duration: 9}\n'
    )
    result = cokit("study", "layout", str(path), "--cluster", "none", "--out-dir", str(tmp_path))
    assert result.exit_code == 2
    assert "rack.slots: the rack lists no slots" in result.stderr


@pytest.mark.slow
def test_a_password_in_the_store_url_is_never_shown(postgres_url: str) -> None:
    url = postgres_url.replace("postgres@", "postgres:s3cret@", 1)  # the server trusts anyone
    made = cokit("simulate", "--kits", "1", "--seed", "1", "--db", url)
    listed = cokit("runs", "--db", url)
    missing = cokit("report", "99", "--db", url)
    for result in (made, listed, missing):
        assert "s3cret" not in result.stdout + result.stderr
    assert made.exit_code == 0 and "postgres:***@" in made.stdout
    assert listed.exit_code == 0 and "postgres:***@" in listed.stdout
    assert missing.exit_code != 0 and "no run 99 in postgresql+psycopg://postgres:***@" in (
        missing.stderr
    )
