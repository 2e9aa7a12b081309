"""Running independent tasks over the machine's cores, telling a progress callback.

Stopping early (Ctrl-C, or a task that raises) stops promptly and cleanly. While `run_all`
runs, Ctrl-C (SIGINT to the terminal's process group, so to the worker processes too) does
not raise at whatever line is running: it sets a stop flag. No task starts after a stop,
neither those the pool had already handed out nor the rest; a task under way sees the flag
at its own safe points (`raise_if_stopped`, for example between two records it writes),
so it can close what it writes; `run_all` waits for the tasks under way and then raises
`KeyboardInterrupt` (or the task's exception).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from contextlib import contextmanager
from types import FrameType
from typing import Protocol, TypeVar

T = TypeVar("T")
R = TypeVar("R")

#: How often the caller looks at the stop flag while it waits for the workers (seconds).
_POLL_SECONDS = 0.1


class _Flag(Protocol):
    def set(self) -> None: ...

    def is_set(self) -> bool: ...


class TaskSkippedError(Exception):
    """A task that a worker did not start because the run of tasks was stopped."""


#: Set when the tasks are to stop: in a worker, the pool's shared flag; in the caller, the
#: flag of the `run_all` under way. None outside `run_all`.
_stop: _Flag | None = None
#: Ctrl-C came (in this process). A plain variable: the signal handler sets only this, as it
#: may run while this process holds the lock of ``_stop``.
_interrupted = False


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)


def stop_requested() -> bool:
    """Whether the tasks of the `run_all` under way were asked to stop (Ctrl-C)."""
    return _interrupted or (_stop is not None and _stop.is_set())


def raise_if_stopped() -> None:
    """A task's safe point: raise `KeyboardInterrupt` here if Ctrl-C came."""
    if stop_requested():
        raise KeyboardInterrupt


def _note_interrupt(_signum: int, _frame: FrameType | None) -> None:
    global _interrupted  # noqa: PLW0603 (what a signal handler may safely do)
    _interrupted = True


def _start_worker(stop: _Flag) -> None:
    global _stop  # noqa: PLW0603 (the worker's one piece of state, set once at its start)
    _stop = stop
    signal.signal(signal.SIGINT, _note_interrupt)


def _task(work: Callable[[T], R], task: T) -> R:
    """``work(task)``, unless the tasks were stopped; a task that raises stops the rest."""
    if stop_requested():
        raise TaskSkippedError
    try:
        return work(task)
    except BaseException:
        if _stop is not None:
            _stop.set()
        raise


@contextmanager
def _stopping_on_ctrl_c(stop: _Flag) -> Iterator[None]:
    """In the caller: Ctrl-C is noted instead of raising (main thread only); a task that
    raises sets ``stop``. Raises `KeyboardInterrupt` at the end if Ctrl-C came."""
    global _stop, _interrupted
    previous_stop, _stop, _interrupted = _stop, stop, False
    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, _note_interrupt) if in_main else None
    try:
        yield
    finally:
        interrupted, _stop, _interrupted = _interrupted, previous_stop, False
        if in_main:
            signal.signal(signal.SIGINT, previous)
    if interrupted:
        raise KeyboardInterrupt


@contextmanager
def _workers_start_deaf() -> Iterator[None]:
    """Ignore Ctrl-C while the pool spawns its workers (it does so in ``submit``): they
    inherit that and start up (imports, unpickling) undisturbed, until `_start_worker`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def run_all(
    work: Callable[[T], R],
    tasks: Sequence[T],
    *,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_result: Callable[[int, R], None] | None = None,
) -> list[R]:
    """``[work(t) for t in tasks]``, over ``workers`` processes (1: in this process).

    ``work`` and the tasks must be picklable (top-level functions, plain data).
    ``progress(done, total)`` is called at the start and as each task finishes;
    ``on_result(index, result)`` is called in this process as each task finishes. When a
    task raises or Ctrl-C comes, no further task starts, those under way are waited for
    (and still reported to ``on_result`` if they finish), and the exception (or
    `KeyboardInterrupt`) is raised.
    """
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    results: dict[int, R] = {}

    def done(index: int, result: R) -> None:
        results[index] = result
        if on_result is not None:
            on_result(index, result)
        if progress is not None:
            progress(len(results), len(tasks))

    if progress is not None:
        progress(0, len(tasks))

    if workers == 1 or len(tasks) <= 1:
        stop: _Flag = threading.Event()
        with _stopping_on_ctrl_c(stop):
            for index, task in enumerate(tasks):
                if stop_requested():
                    break
                done(index, _task(work, task))
    else:
        # spawn, not fork: the solver's threads must not be copied mid-flight
        context = multiprocessing.get_context("spawn")
        stop = context.Event()
        with (
            ProcessPoolExecutor(
                min(workers, len(tasks)),
                mp_context=context,
                initializer=_start_worker,
                initargs=(stop,),
            ) as pool,
            _stopping_on_ctrl_c(stop),
        ):
            with _workers_start_deaf():
                futures = {
                    pool.submit(_task, work, task): index for index, task in enumerate(tasks)
                }
            _collect(futures, stop, pool, done)
    return [results[i] for i in range(len(tasks))]


def _collect(
    futures: dict[Future[R], int],
    stop: _Flag,
    pool: ProcessPoolExecutor,
    done: Callable[[int, R], None],
) -> None:
    """Report each task as it ends; on a stop or an error, wait for those under way only."""
    pending = set(futures)
    try:
        while pending and not stop_requested():
            finished, pending = wait(pending, timeout=_POLL_SECONDS, return_when=FIRST_COMPLETED)
            for future in finished:
                if not isinstance(future.exception(), TaskSkippedError):
                    done(futures[future], future.result())
    except BaseException:
        stop.set()
        raise
    finally:
        if pending:
            stop.set()
            pool.shutdown(wait=True, cancel_futures=True)
            for future in pending:
                if future.done() and not future.cancelled() and future.exception() is None:
                    done(futures[future], future.result())
