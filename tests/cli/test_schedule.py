"""`cokit schedule` and `cokit validate` as a user runs them (in-process, one real process)."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cokitting.cli import app
from cokitting.examples import EXAMPLES, example_text


@dataclass(frozen=True)
class Ran:
    returncode: int
    stdout: str
    stderr: str


def run(*args: str, stdin: str | None = None) -> Ran:
    result = CliRunner().invoke(app, list(args), input=stdin)
    return Ran(result.exit_code, result.stdout, result.stderr)


@pytest.fixture()
def kits(tmp_path: Path) -> list[Path]:
    paths = []
    for name in EXAMPLES:
        path = tmp_path / name
        path.write_text(example_text(name))
        paths.append(path)
    return paths


def test_json_lines_in_the_order_of_the_inputs(kits: list[Path]) -> None:
    result = run("schedule", *map(str, kits), "--json")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 2
    first, replan = (json.loads(line) for line in lines)
    assert first["status"] == replan["status"] == "optimal"
    assert len(first["picks"]) == 8 and len(replan["picks"]) == 5


@pytest.mark.slow
def test_standard_input_and_the_milp_backend_in_a_real_process(kits: list[Path]) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "cokitting.cli", "schedule", "-", "--json", "--solver", "milp"],
        input=kits[1].read_text(),
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["solver"] == "milp"


@pytest.mark.slow
def test_readable_table_and_gantt_charts(kits: list[Path], tmp_path: Path) -> None:
    for ending in ("png", "svg", "html"):
        out = tmp_path / f"plan.{ending}"
        result = run("schedule", str(kits[0]), "--gantt", str(out))
        assert result.returncode == 0, result.stderr
        assert "optimal" in result.stdout and "box change" not in result.stdout
        assert out.stat().st_size > 1000
    several = tmp_path / "many.svg"
    assert run("schedule", *map(str, kits), "--gantt", str(several)).returncode == 0
    assert (tmp_path / "many-1.svg").exists() and (tmp_path / "many-2.svg").exists()


def test_a_bad_instance_exits_2_with_nothing_on_stdout(kits: list[Path], tmp_path: Path) -> None:
    data = json.loads(kits[0].read_text())
    data["objects"][2]["human_duration"] = -4
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    result = run("schedule", str(kits[0]), str(bad), "--json")
    assert result.returncode == 2
    assert result.stdout == ""
    assert "objects[2] (id '12').human_duration" in result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(
    "args",
    [
        ["schedule", "missing.json"],
        ["schedule", "-", "--solver", "cplex"],
        ["schedule", "-", "--time-limit", "0"],
        ["schedule", "-", "--time-limit", "nan"],
        ["schedule", "-", "--time-limit", "inf"],
        ["schedule", "-", "--time-limit", "1e9"],
        ["schedule", "-", "--gantt", "x.pdf"],
    ],
)
def test_bad_arguments_exit_2(args: list[str]) -> None:
    result = run(*args, stdin="{}")
    assert result.returncode == 2
    assert result.stdout == ""
    assert "Traceback" not in result.stderr


def test_validate_a_schedule_file(kits: list[Path], tmp_path: Path) -> None:
    schedule = run("schedule", str(kits[0]), "--json").stdout
    path = tmp_path / "plan.json"
    path.write_text(schedule)
    ok = run("validate", str(kits[0]), str(path), "--json")
    assert ok.returncode == 0 and json.loads(ok.stdout)["valid"] is True
    broken = json.loads(schedule)
    broken["picks"][0]["start"] += 1.0
    path.write_text(json.dumps(broken))
    bad = run("validate", str(kits[0]), str(path))
    assert bad.returncode == 1
    assert "invalid" in bad.stdout


def _one_error_line(result: Ran) -> str:
    assert result.returncode == 2, result
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    return lines[0]


@pytest.mark.parametrize(
    ("content", "named"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\x00", "not UTF-8 text (byte 0"),
        ('{"objects": [{"id": "café"}]}'.encode("latin-1"), "not UTF-8 text (byte 24"),
        (b"[" * 100_000, "not valid JSON: nested too deeply"),
    ],
)
def test_a_file_that_is_not_json_text_is_one_error_line(
    tmp_path: Path, content: bytes, named: str
) -> None:
    path = tmp_path / "kit.json"
    path.write_bytes(content)
    for command in (["schedule", str(path)], ["validate", str(path), str(path)]):
        assert named in _one_error_line(run(*command))


def test_a_pretty_printed_instance_with_one_bad_key_gets_one_error_about_it(
    tmp_path: Path,
) -> None:
    text = json.dumps(json.loads(example_text("kit8.json")), indent=2)
    path = tmp_path / "kit.json"
    path.write_text(text.replace('"alpha"', "alpha", 1))
    line = _one_error_line(run("schedule", str(path)))
    assert "not valid JSON: Expecting property name enclosed in double quotes" in line


def test_json_lines_are_still_read_line_by_line(tmp_path: Path) -> None:
    kit = json.dumps(json.loads(example_text("kit8.json")))
    path = tmp_path / "kits.jsonl"
    path.write_text(f"{kit}\n{kit.replace('0.8', 'true', 1)}\n")
    line = _one_error_line(run("schedule", str(path)))
    assert line.startswith(f"error: {path} line 2: alpha: Input should be a valid number")


def test_validate_refuses_a_schedule_with_nan_times_and_prints_standard_json(
    kits: list[Path], tmp_path: Path
) -> None:
    schedule = json.loads(run("schedule", str(kits[0]), "--json").stdout)
    for pick in schedule["picks"]:
        pick["start"] = pick["end"] = float("nan")
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(schedule))
    for extra in ([], ["--json"]):
        line = _one_error_line(run("validate", str(kits[0]), str(path), *extra))
        assert "picks[0].start: Input should be a finite number" in line


def test_standard_input_that_is_not_utf8_is_one_error_line() -> None:
    result = CliRunner().invoke(app, ["schedule", "-"], input=b"\xe9t\xe9")
    line = _one_error_line(Ran(result.exit_code, result.stdout, result.stderr))
    assert line == "error: <stdin>: not UTF-8 text (byte 0: b'\\xe9')"
