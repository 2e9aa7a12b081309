"""The live Gantt chart drawn on the server (``/api/gantt.svg``), away from the coordinator.

Drawing a chart with matplotlib takes tens of milliseconds of Python: in the coordinator's
process it would hold the interpreter the executor needs, so it is done in a process of its
own (started with the cell, at a lower priority than the coordinator's), one chart
at a time, a few requests waiting at most (`guard.Gate`; beyond, 503), and a chart just
drawn is served again for two seconds to whoever asks: viewers cost the coordinator a
snapshot, never a drawing.
"""

from __future__ import annotations

import asyncio
import contextlib
import multiprocessing
import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

from cokitting.cell.snapshot import CellSnapshot
from cokitting.cell.web.guard import CHART_FRESH_SECONDS, CHART_RUNNING, CHART_WAITING, Gate

#: How much lower the drawing process's priority is than the coordinator's (nice).
DRAWING_NICENESS = 10
#: How often the drawing process looks whether the cell's process is still there [s].
PARENT_CHECK_SECONDS = 0.5


def _drawing_process(parent: int) -> None:
    """The drawing process starts: it yields the processor to the coordinator's, ends
    when the cell's process ``parent`` is gone, and has matplotlib imported before the
    first chart is asked for."""
    with contextlib.suppress(OSError):
        os.nice(DRAWING_NICENESS)
    threading.Thread(target=_end_with, args=(parent,), daemon=True, name="parent").start()
    import cokitting.cell.gantt  # noqa: F401, PLC0415


def _end_with(parent: int) -> None:
    """Exit once ``parent`` is gone: a cell killed with SIGKILL (a crash, ``kill -9``) would
    otherwise leave its drawing process behind at every restart."""
    while os.getppid() == parent:
        time.sleep(PARENT_CHECK_SECONDS)
    os._exit(0)


def draw(snapshot: CellSnapshot) -> str:
    """The chart of ``snapshot`` as SVG (in the drawing process: matplotlib is imported
    there, not in the coordinator's)."""
    from cokitting.cell.gantt import kit_so_far, live_gantt_svg  # noqa: PLC0415

    return live_gantt_svg(kit_so_far(snapshot))


class ChartDrawer:
    """Draws the live chart in a process of its own; `close` stops that process."""

    def __init__(self, fresh_seconds: float = CHART_FRESH_SECONDS) -> None:
        self.gate = Gate("chart requests", CHART_RUNNING, CHART_WAITING)
        self.fresh_seconds = fresh_seconds
        self._pool: ProcessPoolExecutor | None = None
        self._last: tuple[float, str] | None = None  # when it was drawn, and the chart

    async def svg(self, snapshot: Callable[[], CellSnapshot]) -> str:
        """The chart of the cell as ``snapshot`` has it when its turn comes (or the one drawn
        less than ``fresh_seconds`` ago); `guard.Busy` when too many are waiting."""
        async with self.gate.enter():
            if self._last is not None and time.monotonic() - self._last[0] < self.fresh_seconds:
                return self._last[1]
            loop = asyncio.get_running_loop()
            chart = await loop.run_in_executor(self.start(), draw, snapshot())
            self._last = (time.monotonic(), chart)
            return chart

    def start(self) -> ProcessPoolExecutor:
        """The drawing process, started (importing matplotlib) if it is not yet."""
        if self._pool is None:
            context = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(
                max_workers=CHART_RUNNING,
                mp_context=context,
                initializer=_drawing_process,
                initargs=(os.getpid(),),
            )
            self._pool.submit(int)  # starts the process now, not on the first chart
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
