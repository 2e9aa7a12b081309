"""The live run's clock, and the wall clock it reads: the system's, or one moved by hand.

`RunClock` counts a run's seconds from its epoch. It reads a `TimeSource`, which also runs
the coordinator's timers: `SystemTime` in the cell, `ManualTime` in tests (and wherever a
cell is driven step by step), where time moves only by `ManualTime.advance`, so that a
scenario on the wall clock runs at once and always the same way.
"""

from __future__ import annotations

import asyncio
import heapq
import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol


class Timer(Protocol):
    def cancel(self) -> None: ...


class TimeSource(Protocol):
    """A wall clock (Unix seconds) and the timers that run on it."""

    def time(self) -> float: ...

    def call_later(self, delay: float, callback: Callable[[], object]) -> Timer: ...


class SystemTime:
    """The system's clock; timers on the running event loop."""

    def time(self) -> float:
        return time.time()

    def call_later(self, delay: float, callback: Callable[[], object]) -> Timer:
        return asyncio.get_running_loop().call_later(delay, callback)


@dataclass(order=True)
class _Due:
    at: float
    order: int
    callback: Callable[[], object] = field(compare=False)
    cancelled: bool = field(default=False, compare=False)

    def cancel(self) -> None:
        self.cancelled = True


class ManualTime:
    """A wall clock that stands still until `advance` moves it, running the timers due."""

    def __init__(self, start: float = 1_700_000_000.0) -> None:
        self._now = start
        self._due: list[_Due] = []
        self._order = itertools.count()

    def time(self) -> float:
        return self._now

    def call_later(self, delay: float, callback: Callable[[], object]) -> Timer:
        due = _Due(self._now + max(delay, 0.0), next(self._order), callback)
        heapq.heappush(self._due, due)
        return due

    @property
    def next_due(self) -> float | None:
        """When the next timer is due (wall-clock seconds), if one is."""
        while self._due and self._due[0].cancelled:
            heapq.heappop(self._due)
        return self._due[0].at if self._due else None

    def advance(self, seconds: float) -> None:
        """Move the clock on by ``seconds``, running each timer due by then at its time."""
        if seconds < 0:
            raise ValueError(f"time does not go back: advance({seconds})")
        end = self._now + seconds
        while self._due and self._due[0].at <= end:
            due = heapq.heappop(self._due)
            if not due.cancelled:
                self._now = max(self._now, due.at)
                due.callback()
        self._now = end


class RunClock:
    """Seconds since the run began, from the wall clock (so it survives a restart), never
    going back."""

    def __init__(self, epoch: float, source: TimeSource | None = None) -> None:
        self.epoch = epoch
        self.source: TimeSource = source or SystemTime()
        self._last = 0.0

    def now(self) -> float:
        self._last = max(self._last, self.source.time() - self.epoch)
        return self._last

    def not_before(self, t: float) -> None:
        """Never read earlier than ``t`` (the last recorded time of a resumed run)."""
        self._last = max(self._last, t)

    def at(self, t: float, callback: Callable[[], object]) -> Timer:
        """Run ``callback`` when the run's clock reads ``t`` (at once if it is past)."""
        return self.source.call_later(max(t - self.now(), 0.0), callback)
