"""SIGTERM taken as Ctrl-C is: every long command stops the same way on either.

`stop_on_sigterm` makes SIGTERM raise `Terminated`, a `KeyboardInterrupt`, wherever the main
thread is; what handles Ctrl-C (a run marked interrupted, workers stopped) handles it too,
and the command exits with `exit_status`: 130 for Ctrl-C, 143 for SIGTERM.
"""

from __future__ import annotations

import signal
from types import FrameType


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the command is, so that it stops as Ctrl-C stops it."""

    signal = signal.SIGTERM


def stop_on_sigterm() -> None:
    """From now on SIGTERM raises `Terminated` in the main thread."""

    def terminate(signum: int, frame: FrameType | None) -> None:
        raise Terminated

    signal.signal(signal.SIGTERM, terminate)


def exit_status(interrupt: KeyboardInterrupt) -> int:
    """The exit status of a command stopped by ``interrupt``: 128 + its signal (130, 143)."""
    return 128 + int(getattr(interrupt, "signal", signal.SIGINT))
