"""The `cokit` application: its list of commands, what starting it imports, shared options."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path
from typing import Annotated, Any

import pytest
import typer
from typer.testing import CliRunner

import cokitting
from cokitting.cli import app
from cokitting.cli.app import (
    COMMANDS,
    command_group,
    load_command,
    number_in,
    old_spellings,
)
from cokitting.examples import example_text
from cokitting.signals import Terminated

runner = CliRunner()

#: What `cokit --help` and `cokit schedule` must not import: the web server, the figures,
#: the database.
HEAVY = ("fastapi", "uvicorn", "matplotlib", "sqlalchemy")
#: What no command's help imports either: the solvers, and the pandas OR-Tools imports.
SOLVERS = ("ortools", "highspy", "pandas")


def imported_by(*args: str, cwd: Path, of: tuple[str, ...] = HEAVY) -> list[str]:
    """Run `cokit ARGS` in a fresh interpreter; which of the modules ``of`` it imported."""
    script = (
        "import json, sys\n"
        "from cokitting.cli import main\n"
        f"sys.argv = ['cokit', *{list(args)!r}]\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        f"print(json.dumps([m for m in {of!r} if m in sys.modules]), file=sys.stderr)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
        cwd=cwd,
    )
    imported: list[str] = json.loads(done.stderr.strip().splitlines()[-1])
    return imported


@pytest.mark.slow
def test_help_and_schedule_import_neither_the_web_server_nor_figures_nor_the_database(
    tmp_path: Path,
) -> None:
    kit = tmp_path / "kit8.json"
    kit.write_text(example_text("kit8.json"))
    assert imported_by("--help", cwd=tmp_path) == []
    assert imported_by("schedule", str(kit), cwd=tmp_path) == []
    assert imported_by("schedule", str(kit), "--json", cwd=tmp_path) == []


def every_help() -> list[list[str]]:
    """The arguments of every command's help: each top-level command's, each group's
    commands'."""
    helps = [["--help"]]
    for name in COMMANDS:
        helps.append([name, "--help"])
        for sub in getattr(load_command(name), "commands", {}):
            helps.append([name, sub, "--help"])
    return helps


@pytest.mark.slow
def test_no_help_imports_a_solver_the_web_server_figures_or_the_database(
    tmp_path: Path,
) -> None:
    imported: dict[str, list[str]] = {}
    for args in every_help():
        imported[" ".join(args)] = imported_by(*args, cwd=tmp_path, of=HEAVY + SOLVERS)
    assert len(imported) > len(COMMANDS)
    assert {args: modules for args, modules in imported.items() if modules} == {}


def test_help_lists_every_command_with_how_its_own_help_begins() -> None:
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    listed = " ".join(result.stdout.split())
    for name, entry in COMMANDS.items():
        assert f"{name} {entry.summary}" in listed
        command = load_command(name)
        assert command.help is not None
        assert " ".join(command.help.split()).startswith(entry.summary), name


def test_an_unknown_command_is_refused() -> None:
    result = runner.invoke(app, ["nosuch"])
    assert result.exit_code == 2
    assert "nosuch" in result.stderr


def test_version_is_the_installed_package_s() -> None:
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.stdout.strip() == f"cokit {version('cokitting')}"
    assert cokitting.__version__ == version("cokitting")


def _renamed_app() -> typer.Typer:
    demo = command_group()

    @demo.command(cls=old_spellings({"--output": "--out"}))
    def write(
        out: Annotated[Path, typer.Option("--out")],
        rest: Annotated[list[str] | None, typer.Argument()] = None,
    ) -> None:
        print(out, *(rest or []))

    return demo


def test_an_old_spelling_still_works_with_a_note_and_is_not_in_the_help() -> None:
    demo = _renamed_app()
    new = runner.invoke(demo, ["--out", "a.txt"])
    assert new.exit_code == 0 and new.stdout.strip() == "a.txt" and new.stderr == ""
    for old in (["--output", "a.txt"], ["--output=a.txt"]):
        result = runner.invoke(demo, old)
        assert result.exit_code == 0 and result.stdout.strip() == "a.txt"
        assert "--output is deprecated" in result.stderr and "use --out" in result.stderr
    after_dashes = runner.invoke(demo, ["--out", "a.txt", "--", "--output"])
    assert after_dashes.stdout.split() == ["a.txt", "--output"]
    assert "--output" not in runner.invoke(demo, ["--help"]).stdout


@pytest.mark.parametrize("text", ["0", "-1", "nan", "inf", "-inf", "11", "1e400", "x"])
def test_a_number_option_refuses_what_is_not_finite_and_within_its_bounds(text: str) -> None:
    parse = number_in(0, 10, above=True)
    with pytest.raises(ValueError):
        parse(text)
    assert parse("0.5") == 0.5
    assert parse(10.0) == 10.0


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["schedule", "-", "--solver", "cplex"], "'--solver'"),
        (
            ["ergo", "pose", "--worker-height", "170", "--out", "x.csv", "--arm", "middle"],
            "'--arm'",
        ),
        (["ergo", "pose", "--worker-height", "90", "--out", "x.csv"], "'--worker-height'"),
        (["ergo", "compare", "--model", "nothing"], "'--model'"),
        (["simulate", "--seed", "-1"], "'--seed'"),
        (["demo", "--kits", "0"], "'--kits'"),
    ],
)
def test_a_bad_choice_or_bound_exits_2_naming_the_option(args: list[str], named: str) -> None:
    result = runner.invoke(app, args, input="{}")
    assert result.exit_code == 2
    assert result.stdout == ""
    assert named in result.stderr


def _one_error_line(result: Any) -> str:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines[-1].startswith("error: "), result.stderr
    assert [line for line in lines if "error" in line] == lines[-1:]
    return lines[-1]


def test_a_file_that_is_no_database_is_one_error_line(tmp_path: Path) -> None:
    path = tmp_path / "runs.db"
    path.write_text("garbage\n" * 200)
    line = _one_error_line(runner.invoke(app, ["runs", "--db", f"sqlite:///{path}"]))
    assert "file is not a database" in line


def test_a_database_not_shaped_as_a_run_store_is_one_error_line(tmp_path: Path) -> None:
    path = tmp_path / "runs.db"
    with sqlite3.connect(path) as connection:
        connection.execute("CREATE TABLE runs (x INTEGER)")
    read = _one_error_line(runner.invoke(app, ["runs", "--db", f"sqlite:///{path}"]))
    assert "not shaped as a run store" in read
    write = _one_error_line(
        runner.invoke(app, ["demo", "--kits", "1", "--db", f"sqlite:///{path}"])
    )
    assert "cannot open database" in write and "[SQL" not in write


def test_a_read_only_store_is_one_error_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    url = f"sqlite:///{tmp_path / 'runs.db'}"
    assert runner.invoke(app, ["simulate", "--kits", "1", "--db", url]).exit_code == 0
    read_only = f"sqlite:///file:{tmp_path / 'runs.db'}?mode=ro&uri=true"
    line = _one_error_line(runner.invoke(app, ["demo", "--kits", "1", "--db", read_only]))
    assert "readonly database" in line


@pytest.mark.parametrize(("interrupt", "status"), [(Terminated, 143), (KeyboardInterrupt, 130)])
def test_any_command_stopped_by_a_signal_exits_128_plus_it(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    interrupt: type[KeyboardInterrupt],
    status: int,
) -> None:
    def stopped(*_: Any, **__: Any) -> None:
        raise interrupt

    monkeypatch.setattr("cokitting.cli.schedule.solve", stopped)
    kit = tmp_path / "kit.json"
    kit.write_text(example_text("kit8.json"))
    result = runner.invoke(app, ["schedule", str(kit)])
    assert result.exit_code == status
    assert result.stderr.strip() == "interrupted"


@pytest.mark.parametrize(
    "args",
    [
        ["robot-sim", "--speed", "nan"],
        ["robot-sim", "--speed", "inf"],
        ["robot-sim", "--speed", "1e6"],
        ["schedule", "-", "--time-limit", "nan"],
        ["demo", "--kits", "1000000"],
        ["reba", "-", "--json"],
    ],
)
def test_numeric_options_out_of_their_bounds_are_refused_by_name(args: list[str]) -> None:
    result = runner.invoke(app, args, input='{"neck_twist": true}')
    assert result.exit_code == 2
    assert "Traceback" not in result.stderr
    named = next((a for a in args if a.startswith("--") and a != "--json"), "neck_twist")
    assert named in result.stderr


def test_a_stored_plan_that_does_not_read_is_one_error_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "runs.db"
    made = runner.invoke(app, ["simulate", "--kits", "1", "--db", f"sqlite:///{path}"])
    assert made.exit_code == 0  # runs 1 (the human alone) and 2, without a report
    with sqlite3.connect(path) as connection:
        connection.execute("UPDATE plans SET instance = json_set(instance, '$.alpha', 'yes')")
    result = runner.invoke(app, ["report", "2", "--db", f"sqlite:///{path}"])
    line = _one_error_line(result)
    assert "run 2, kit 0, plan 0: alpha: Input should be a valid number" in line
