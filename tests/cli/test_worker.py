"""`cokit worker show|export`, and learned durations on `cokit simulate`, end to end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner, Result

from cokitting.cli import app
from cokitting.execution import PlanDurations
from cokitting.store import RunStore

runner = CliRunner()


def cokit(*args: str) -> Result:
    return runner.invoke(app, list(args))


@pytest.fixture
def db(tmp_path: Path) -> str:
    return f"sqlite:///{tmp_path / 'runs.db'}"


def test_learned_durations_start_nominal_once_then_from_the_stored_picks(db: str) -> None:
    first = cokit("simulate", "--kits", "2", "--durations", "learned", "--db", db)
    assert first.exit_code == 0, first.stderr
    assert first.stderr.count("no recorded picks of worker worker at station default") == 1
    second = cokit("simulate", "--kits", "2", "--seed", "1", "--durations", "learned", "--db", db)
    assert second.exit_code == 0, second.stderr
    assert "no recorded picks" not in second.stderr
    with RunStore(db) as store:
        runs = store.runs()
    assert {r.worker for r in runs} == {"worker"}
    learned = [r for r in runs if r.mode != "human"]
    assert {r.config.durations for r in learned} == {PlanDurations.LEARNED}
    assert all(r.config.durations == PlanDurations.NOMINAL for r in runs if r.mode == "human")


def test_worker_show_lists_every_object_and_the_workers_speed(db: str) -> None:
    assert cokit("simulate", "--kits", "3", "--db", db).exit_code == 0
    shown = cokit("worker", "show", "--json", "--db", db)
    assert shown.exit_code == 0, shown.stderr
    data = json.loads(shown.stdout)
    assert set(data) == {"worker", "station", "picks", "speed", "drift_per_hour", "objects"}
    assert (data["worker"], data["station"]) == ("worker", "default")
    assert data["picks"]["human"] > 0 and data["picks"]["robot"] > 0
    assert len(data["objects"]) == 32
    first = data["objects"][0]
    assert first["robot"] is None  # object 1 is out of the robot's reach
    assert set(first["human"]) == {"picks", "excluded", "nominal", "learned", "cv", "uncertainty"}
    table = cokit("worker", "show", "--db", db)
    assert table.exit_code == 0
    assert "durations × " in table.stdout and "drift" in table.stdout
    nobody = cokit("worker", "show", "--worker", "nobody", "--db", db)
    assert nobody.exit_code == 0
    assert "no recorded picks of worker nobody" in nobody.stderr


def test_an_exported_model_is_where_another_run_starts(db: str, tmp_path: Path) -> None:
    assert cokit("simulate", "--kits", "3", "--db", db).exit_code == 0
    model = tmp_path / "anna.json"
    exported = cokit("worker", "export", "--db", db, "--out", str(model))
    assert exported.exit_code == 0, exported.stderr
    document = json.loads(model.read_text())
    assert (document["format"], document["version"]) == ("cokitting-worker-durations", 1)
    other = f"sqlite:///{tmp_path / 'other.db'}"
    started = cokit(
        "simulate", "--kits", "2", "--durations", "learned", "--worker-model", str(model),
        "--db", other,
    )  # fmt: skip
    assert started.exit_code == 0, started.stderr
    assert "no recorded picks" not in started.stderr
    with RunStore(other) as store:
        [run] = [r for r in store.runs() if r.mode != "human"]
    assert run.config.worker_model is not None
    assert run.config.worker_model["worker"] == "worker"


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--worker-model", "anna.json"], "--worker-model: the plans use nominal durations"),
        (["--durations", "learned", "--worker-model", "missing.json"], "missing.json"),
        (["--durations", "sometimes"], "--durations"),
    ],
)
def test_bad_worker_options_are_refused(arguments: list[str], message: str) -> None:
    result = cokit("simulate", "--kits", "1", "--no-store", *arguments)
    assert result.exit_code == 2
    assert message in result.stderr
    assert result.stdout == ""


def test_a_bad_model_file_is_refused_naming_what_is_wrong(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "cokitting-worker-durations", "version": 7}))
    result = cokit(
        "simulate", "--kits", "1", "--no-store", "--durations", "learned",
        "--worker-model", str(bad),
    )  # fmt: skip
    assert result.exit_code == 2
    assert "version: 7 is not one this CoKitting reads" in result.stderr
