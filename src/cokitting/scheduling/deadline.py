"""One deadline for a whole solve: building, the first plans, every solver call.

A backend checks it between steps and hands each solver call only the time left, so that
`solve` returns within its time limit plus a small overhead (benchmarks/scheduler.py
measures it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass


class OutOfTime(Exception):  # noqa: N818 (not an error: the time is up)
    """Raised by `Deadline.check` when the time is up; the caller returns its best so far."""


@dataclass(frozen=True)
class Deadline:
    """A point in time (``time.perf_counter``) by which a solve must be done."""

    end: float

    @classmethod
    def after(cls, seconds: float) -> Deadline:
        return cls(time.perf_counter() + seconds)

    def left(self) -> float:
        """Seconds left, never negative."""
        return max(0.0, self.end - time.perf_counter())

    @property
    def passed(self) -> bool:
        return time.perf_counter() >= self.end

    def check(self) -> None:
        """Raise `OutOfTime` if the deadline has passed."""
        if self.passed:
            raise OutOfTime

    def share(self, fraction: float) -> Deadline:
        """A deadline ``fraction`` of the time left from now."""
        return Deadline(time.perf_counter() + fraction * self.left())

    def sooner(self, seconds: float) -> Deadline:
        """This deadline, or ``seconds`` from now if that is sooner."""
        return Deadline(min(self.end, time.perf_counter() + seconds))
