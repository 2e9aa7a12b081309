"""`cokit demo`, the job `make demo` runs."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cokitting.cli import app
from cokitting.store import RunStatus, RunStore
from hostile_input import stopped_by


@pytest.mark.slow
def test_demo_prints_each_kit_and_the_summary_and_writes_the_report(tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'runs.db'}"
    result = CliRunner().invoke(
        app, ["demo", "--kits", "2", "--db", db, "--out-dir", str(tmp_path / "demo")]
    )
    assert result.exit_code == 0, result.stderr
    assert "kit 1/2" in result.stderr and "kit 2/2" in result.stderr
    assert "against the human alone" in result.stdout  # the summary is the result
    assert "kit 1/2" not in result.stdout  # progress stays on stderr
    assert "report: " in result.stdout
    assert (tmp_path / "demo" / "run-2.html").stat().st_size > 1000


@pytest.mark.slow
def test_sigterm_stops_the_demo_as_ctrl_c_does(tmp_path: Path) -> None:
    db = f"sqlite:///{tmp_path / 'runs.db'}"
    command = [sys.executable, "-m", "cokitting.cli", "demo", "--kits", "20", "--db", db,
               "--out-dir", str(tmp_path / "demo")]  # fmt: skip
    stopped = stopped_by(signal.SIGTERM, command, after="kit 1/20")
    assert stopped.returncode == 143, stopped.stderr
    assert "interrupted" in stopped.stderr and "Traceback" not in stopped.stderr
    with RunStore(db) as store:
        statuses = {r.mode: r.status for r in store.runs()}
    assert statuses == {"human": RunStatus.FINISHED, "online": RunStatus.INTERRUPTED}
    assert not (tmp_path / "demo").exists()
