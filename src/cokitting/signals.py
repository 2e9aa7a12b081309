"""SIGTERM taken as Ctrl-C is: every long command stops the same way on either.

`stop_on_sigterm` makes SIGTERM raise `Terminated`, a `KeyboardInterrupt`, wherever the main
thread is; what handles Ctrl-C (a run marked interrupted, workers stopped) handles it too,
and the command exits with `exit_status`: 130 for Ctrl-C, 143 for SIGTERM. A command that
serves on an event loop (the live cell, the robot simulator) takes both with `LoopStop`
instead, to stop its tasks in order rather than wherever the signal finds them.
"""

from __future__ import annotations

import asyncio
import signal
from types import FrameType
from typing import Any

#: The signals a long command stops on.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the command is, so that it stops as Ctrl-C stops it."""

    signal = signal.SIGTERM


def stop_on_sigterm() -> None:
    """From now on SIGTERM raises `Terminated` in the main thread."""

    def terminate(signum: int, frame: FrameType | None) -> None:
        raise Terminated

    signal.signal(signal.SIGTERM, terminate)


def status_of(signum: int) -> int:
    """The exit status of a command stopped by signal ``signum``: 128 + it (130, 143)."""
    return 128 + int(signum)


def exit_status(interrupt: KeyboardInterrupt) -> int:
    """The exit status of a command stopped by ``interrupt``: 128 + its signal (130, 143)."""
    return status_of(getattr(interrupt, "signal", signal.SIGINT))


class LoopStop:
    """SIGINT and SIGTERM on the running event loop, while installed: `stopped` is set and
    `signum` says which came first. `uninstall` gives both back their handlers as they were
    (the loop would leave SIGTERM at its default, killing the process at a second one).
    As a context manager, installed for the block."""

    def __init__(self) -> None:
        self.stopped = asyncio.Event()
        self.signum: signal.Signals | None = None
        self._previous: dict[signal.Signals, Any] = {}

    def install(self) -> None:
        loop = asyncio.get_running_loop()
        for signum in STOP_SIGNALS:
            self._previous[signum] = signal.getsignal(signum)
            loop.add_signal_handler(signum, self._stop, signum)

    def uninstall(self) -> None:
        loop = asyncio.get_running_loop()
        for signum, previous in self._previous.items():
            loop.remove_signal_handler(signum)
            if previous is not None:  # None: a handler not set from Python, left as it is
                signal.signal(signum, previous)
        self._previous.clear()

    def __enter__(self) -> LoopStop:
        self.install()
        return self

    def __exit__(self, *exc: object) -> None:
        self.uninstall()

    def _stop(self, signum: signal.Signals) -> None:
        if self.signum is None:
            self.signum = signum
        self.stopped.set()

    @property
    def name(self) -> str:
        """The signal's name (SIGINT, SIGTERM), or "" before one came."""
        return "" if self.signum is None else self.signum.name
