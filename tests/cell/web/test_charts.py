"""The chart-drawing process never outlives the cell's: a cell killed with SIGKILL takes
it down too, so that restarts do not pile drawing processes up."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

#: A cell's process in miniature: it starts the drawing process, says its pid, and waits.
CELL = """
import time
from cokitting.cell.web.charts import ChartDrawer
pool = ChartDrawer().start()
pool.submit(int).result(timeout=120)
print(*pool._processes, flush=True)
time.sleep(600)
"""


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (an exited process not yet reaped by init counts as gone)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "\nState:\tZ" not in status


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_the_drawing_process_ends_when_the_cell_is_killed() -> None:
    cell = subprocess.Popen([sys.executable, "-c", CELL], stdout=subprocess.PIPE, text=True)
    try:
        assert cell.stdout is not None
        [drawing] = (int(pid) for pid in cell.stdout.readline().split())
        assert _alive(drawing)
        os.kill(cell.pid, signal.SIGKILL)
        cell.wait(timeout=30)
        deadline = time.monotonic() + 30
        while _alive(drawing) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _alive(drawing)
    finally:
        cell.kill()
