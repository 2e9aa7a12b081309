"""SIGTERM is taken as Ctrl-C is, with its own exit status."""

from __future__ import annotations

import os
import signal
import time

import pytest

from cokitting.signals import Terminated, exit_status, stop_on_sigterm


def test_sigterm_raises_terminated_where_the_main_thread_is() -> None:
    previous = signal.getsignal(signal.SIGTERM)
    try:
        stop_on_sigterm()
        with pytest.raises(Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler runs at the next bytecode
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_the_exit_status_is_128_plus_the_signal() -> None:
    assert exit_status(Terminated()) == 143
    assert exit_status(KeyboardInterrupt()) == 130
