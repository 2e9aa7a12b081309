"""The frame every study command shares: its store, its runner and timing, its output."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer
from rich.table import Table

from cokitting.cli.study import publish, store_url, study_frame


def _table() -> list[Table]:
    table = Table(title="the indices")
    table.add_column("index")
    table.add_row("productivity")
    return [table]


def test_publish_writes_the_files_then_prints_the_tables_and_the_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_dir = tmp_path / "new" / "study"
    publish(out_dir, {"a.html": "<p>a</p>", "a.json": "{}"}, tables=_table, summary="done: a")
    assert (out_dir / "a.html").read_text() == "<p>a</p>"
    assert (out_dir / "a.json").read_text() == "{}"
    printed = capsys.readouterr().out
    assert "the indices" in printed and "productivity" in printed
    assert printed.rstrip().endswith("done: a")


def test_publish_prints_only_the_json_when_given_data(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    def no_tables() -> list[Table]:
        raise AssertionError("the tables are not made for --json")

    publish(tmp_path, {"a.json": "{}"}, tables=no_tables, summary="done", data={"k": [1, 2]})
    assert json.loads(capsys.readouterr().out) == {"k": [1, 2]}
    assert (tmp_path / "a.json").exists()


def test_store_url_is_none_without_the_store_and_the_store_s_url_with_it(
    tmp_path: Path,
) -> None:
    url = f"sqlite:///{tmp_path}/runs.db"
    assert store_url(url, store_runs=False) is None
    assert store_url(url, store_runs=True) == url
    assert (tmp_path / "runs.db").exists()


def _double(x: int) -> int:
    return 2 * x


def test_the_frame_runs_the_study_on_the_runner_asked_for_and_times_it() -> None:
    with study_frame("a study", "none", None) as frame:
        results = frame.runner.map(_double, [1, 2], progress=frame.progress)
    assert results == [2, 4]
    assert frame.seconds > 0


def test_a_study_interrupted_in_its_frame_exits_130_saying_what_it_left(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    with (
        pytest.raises(typer.Exit) as stopped,
        study_frame("a study", "none", None, unwritten=tmp_path),
    ):
        raise KeyboardInterrupt
    assert stopped.value.exit_code == 130
    assert f"interrupted: nothing written to {tmp_path}" in " ".join(
        capsys.readouterr().err.split()
    )
