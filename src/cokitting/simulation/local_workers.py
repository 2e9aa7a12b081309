"""What the local cluster's workers are given at their start (imported with Dask only)."""

from __future__ import annotations

import signal
import threading

from distributed import Worker
from distributed.diagnostics.plugin import WorkerPlugin


class IgnoreCtrlC(WorkerPlugin):
    """A local worker (also one its nanny restarts) ignores the terminal's Ctrl-C, which
    the command handles: its tasks stop when the command tells them to."""

    name = "cokit-ignore-ctrl-c"

    def setup(self, worker: Worker) -> None:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)
