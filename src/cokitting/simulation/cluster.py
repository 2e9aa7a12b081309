"""Where a study's independent tasks run: in this process, or on Dask distributed.

Every study fans out through one interface, `TaskRunner.map`, opened by `open_runner` from a
`ClusterSpec` (the command line's ``--cluster``): ``none`` runs the tasks one by one in this
process (for debugging), ``local`` starts a Dask `LocalCluster` of worker *processes* on
this machine's cores (one thread each: CP-SAT holds the GIL) and stops it at the end, and a
scheduler address (``tcp://host:8786``) uses a running Dask cluster. A task's result does
not depend on where it runs, so a study gives the same answer on any of them.

Stopping early (Ctrl-C, SIGTERM, or a task that raises) is clean. While a runner is open,
SIGINT and SIGTERM in this process only note the signal (the local workers ignore Ctrl-C
from the terminal). At the next look, no further task starts (each not started is
skipped), and the tasks under way are told to stop: each sees it at its own safe points
(`raise_if_stopped`, for example between two records it writes) and closes what it writes.
`map` waits for them, then raises `Interrupted` (a `KeyboardInterrupt` that carries its
signal), or the task's exception. A task whose worker died is run again elsewhere by Dask;
`WorkerLostError` is what a task that cannot be run twice raises then (and what `map`
raises when Dask gives up on a task that kept killing its workers).
"""

from __future__ import annotations

import logging
import os
import queue
import signal
import threading
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from enum import Enum, StrEnum
from functools import partial
from types import FrameType
from typing import TYPE_CHECKING, Protocol, TypeVar

if TYPE_CHECKING:
    from distributed import Client, Future

T = TypeVar("T")
R = TypeVar("R")

#: How long to wait for a scheduler to answer, and for it to have a worker (seconds).
CONNECT_SECONDS = 5.0
WORKERS_SECONDS = 10.0
#: How often `map` looks at the stop flag while it waits for results (seconds).
_POLL_SECONDS = 0.1
#: How long the tasks under way get to reach a safe point after a stop (seconds).
_STOP_GRACE_SECONDS = 60.0
#: The address schemes of Dask schedulers.
_SCHEMES = ("tcp://", "tls://", "ucx://")


def default_workers() -> int:
    """This machine's cores (those this process may run on)."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1)


class ClusterError(ValueError):
    """A cluster that cannot be used: a bad ``--cluster``, a scheduler that does not answer,
    or a store its workers cannot reach."""


class WorkerLostError(RuntimeError):
    """A task's worker died (killed, or out of memory) and the task cannot be run again."""


class Interrupted(KeyboardInterrupt):
    """The tasks stopped on a signal (SIGINT: Ctrl-C, or SIGTERM)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signal = signum


class ClusterKind(StrEnum):
    NONE = "none"  # in this process, one task after the other
    LOCAL = "local"  # a LocalCluster of processes on this machine, for the command's length
    REMOTE = "remote"  # a running Dask cluster, by its scheduler's address


@dataclass(frozen=True)
class ClusterSpec:
    """Where to run: ``none``, ``local`` (``workers`` processes, default every core), or the
    ``address`` of a Dask scheduler."""

    kind: ClusterKind = ClusterKind.NONE
    address: str | None = None
    workers: int | None = None

    @classmethod
    def parse(cls, text: str, workers: int | None = None) -> ClusterSpec:
        """``none``, ``local`` or a scheduler address; ``workers`` is the local cluster's size."""
        value = text.strip()
        if workers is not None and workers < 1:
            raise ClusterError(f"--workers: at least 1, got {workers}")
        if value in (ClusterKind.NONE, ClusterKind.LOCAL):
            kind = ClusterKind(value)
            if kind == ClusterKind.NONE and workers not in (None, 1):
                raise ClusterError("--workers: --cluster none runs in this process alone")
            return cls(kind, workers=workers)
        if value.startswith(_SCHEMES) and len(value.split("://", 1)[1]) > 0:
            if workers is not None:
                raise ClusterError(
                    "--workers: a running cluster has the workers its operator started"
                )
            return cls(ClusterKind.REMOTE, address=value)
        raise ClusterError(
            f"--cluster: {text!r} is not none, local or a scheduler address (tcp://host:8786)"
        )

    @property
    def remote(self) -> bool:
        """Whether the workers may be on other machines (they need a store they can reach)."""
        return self.kind == ClusterKind.REMOTE

    def check_store(self, url: str | None) -> None:
        """Refuse a store the workers cannot all write to: a SQLite file with a remote cluster."""
        if url is None or not self.remote:
            return
        from sqlalchemy.engine import make_url
        from sqlalchemy.exc import ArgumentError

        try:
            backend = make_url(url).get_backend_name()
        except ArgumentError:
            return  # the store itself reports a URL it cannot use
        if backend == "sqlite":
            raise ClusterError(
                f"--db: {url} is a SQLite file on this machine, which the workers of "
                f"{self.address} cannot write to: give the cluster a PostgreSQL store "
                "(--db postgresql+psycopg://...) or run with --no-store"
            )


class TaskRunner(Protocol):
    """Runs independent tasks; results come back in the order of the tasks."""

    @property
    def workers(self) -> int:
        """How many tasks run at once."""
        ...

    def map(
        self,
        work: Callable[[T], R],
        tasks: Sequence[T],
        *,
        progress: Callable[[int, int], None] | None = None,
        on_result: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        """``[work(t) for t in tasks]``. ``work`` and the tasks must be picklable (top-level
        functions, plain data). ``progress(done, total)`` is called at the start and as each
        task ends, ``on_result(index, result)`` as each ends (in this process, in the order
        they end). When a task raises or a signal comes, no further task starts, those
        under way stop at their next safe point, and the exception (or `Interrupted`) is
        raised."""
        ...


# ---- stopping ---------------------------------------------------------------------------

#: The signal noted in this process while a runner is open (None: none came).
_received: int | None = None
#: The tokens of the `map` calls told to stop (in a worker process: by `_stop_tasks`).
_stopped: set[str] = set()
#: The token of the task this thread runs.
_running = threading.local()


def stop_requested() -> bool:
    """Whether the task under way (or this process's runner) was told to stop."""
    return _received is not None or getattr(_running, "token", None) in _stopped


def raise_if_stopped() -> None:
    """A task's safe point: raise `KeyboardInterrupt` here if the tasks are to stop."""
    if stop_requested():
        raise KeyboardInterrupt


def _note_signal(signum: int, _frame: FrameType | None) -> None:
    global _received  # noqa: PLW0603 (what a signal handler may safely do)
    if _received is None:
        _received = signum


@contextmanager
def _noting_signals() -> Iterator[None]:
    """SIGINT and SIGTERM are noted instead of acting (in the main thread only); raises
    `Interrupted` at the end if one came and nothing else was raised."""
    global _received
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous_received, _received = _received, None
    previous = {s: signal.signal(s, _note_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        received, _received = _received, previous_received
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    if received is not None:
        raise Interrupted(received)


def _check_stop() -> None:
    if _received is not None:
        raise Interrupted(_received)


class _Outcome(Enum):
    """What a task that did not return a result did (it pickles by name)."""

    SKIPPED = "skipped"  # not started: the tasks were told to stop
    STOPPED = "stopped"  # stopped at a safe point


def _run_task(work: Callable[[T], R], task: T, token: str) -> R | _Outcome:
    """One task on a worker: skipped once its `map` was told to stop."""
    if token in _stopped:
        return _Outcome.SKIPPED
    _running.token = token
    try:
        return work(task)
    except KeyboardInterrupt:
        return _Outcome.STOPPED
    finally:
        _running.token = None


def _stop_tasks(token: str) -> None:
    """On a worker: the tasks of ``token`` are to stop (run by `Client.run`)."""
    _stopped.add(token)


# ---- runners ----------------------------------------------------------------------------


class InProcessRunner:
    """The tasks one after the other in this process (``--cluster none``)."""

    @property
    def workers(self) -> int:
        return 1

    def map(
        self,
        work: Callable[[T], R],
        tasks: Sequence[T],
        *,
        progress: Callable[[int, int], None] | None = None,
        on_result: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        results: list[R] = []
        if progress is not None:
            progress(0, len(tasks))
        for index, task in enumerate(tasks):
            _check_stop()
            try:
                result = work(task)
            except KeyboardInterrupt as exc:
                raise Interrupted(_received or signal.SIGINT) from exc
            results.append(result)
            if on_result is not None:
                on_result(index, result)
            if progress is not None:
                progress(len(results), len(tasks))
        _check_stop()
        return results


class DaskRunner:
    """The tasks on a Dask cluster, through its client."""

    def __init__(self, client: Client) -> None:
        self.client = client

    @property
    def workers(self) -> int:
        return max(1, len(self.client.scheduler_info().get("workers", {})))

    def map(
        self,
        work: Callable[[T], R],
        tasks: Sequence[T],
        *,
        progress: Callable[[int, int], None] | None = None,
        on_result: Callable[[int, R], None] | None = None,
    ) -> list[R]:
        from distributed import KilledWorker

        token = uuid.uuid4().hex
        if progress is not None:
            progress(0, len(tasks))
        _check_stop()
        futures: list[Future[R | _Outcome]] = self.client.map(
            partial(_run_task, work, token=token), list(tasks), pure=False
        )
        index = {future.key: k for k, future in enumerate(futures)}
        finished: queue.Queue[Future[R | _Outcome]] = queue.Queue()
        for future in futures:
            future.add_done_callback(finished.put)
        results: dict[int, R] = {}
        error: BaseException | None = None
        stopped_at: float | None = None
        ended = 0
        try:
            while ended < len(futures):
                if stopped_at is None and (_received is not None or error is not None):
                    stopped_at = time.monotonic()
                    self._stop(token)
                if stopped_at is not None and time.monotonic() - stopped_at > _STOP_GRACE_SECONDS:
                    break  # a task that never reaches a safe point: given up on
                try:
                    future = finished.get(timeout=_POLL_SECONDS)
                except queue.Empty:
                    continue
                ended += 1
                k = index[future.key]
                if future.status == "finished":
                    value = future.result()
                    if isinstance(value, _Outcome):
                        if value == _Outcome.STOPPED and error is None and _received is None:
                            error = Interrupted()  # the task itself was interrupted
                        continue
                    results[k] = value
                    if on_result is not None:
                        on_result(k, value)
                    if progress is not None:
                        progress(len(results), len(tasks))
                elif future.status == "error" and error is None:
                    exc = future.exception()
                    error = (
                        WorkerLostError(f"task {k}: its workers kept dying ({exc})")
                        if isinstance(exc, KilledWorker)
                        else exc
                    )
        finally:
            self.client.cancel(futures)
        _check_stop()
        if error is not None:
            raise error
        return [results[k] for k in range(len(tasks))]

    def _stop(self, token: str) -> None:
        """Tell every worker that the tasks of ``token`` are to stop."""
        try:
            self.client.run(_stop_tasks, token)
        except (OSError, TimeoutError):  # a worker that is gone has nothing to stop
            logging.getLogger(__name__).debug("a worker did not take the stop", exc_info=True)


@contextmanager
def _workers_ignore_ctrl_c() -> Iterator[None]:
    """Ignore Ctrl-C while the local workers are spawned: they inherit that and start up
    undisturbed (their plugin keeps it so, also for a worker restarted later)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextmanager
def _local_client(workers: int) -> Iterator[Client]:
    from distributed import Client, LocalCluster

    from cokitting.simulation.local_workers import IgnoreCtrlC

    with _workers_ignore_ctrl_c():
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=":0",
            silence_logs=logging.CRITICAL,
        )
    try:
        with Client(cluster) as client:
            client.register_plugin(IgnoreCtrlC(), name=IgnoreCtrlC.name)
            yield client
    finally:
        cluster.close()


@contextmanager
def _remote_client(address: str) -> Iterator[Client]:
    from distributed import Client

    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    try:
        client = Client(address, timeout=CONNECT_SECONDS)
    except (OSError, TimeoutError):
        raise ClusterError(
            f"--cluster: no Dask scheduler answers at {address} within {CONNECT_SECONDS:g} s"
        ) from None
    try:
        try:
            client.wait_for_workers(1, timeout=WORKERS_SECONDS)
        except (OSError, TimeoutError):
            raise ClusterError(
                f"--cluster: the scheduler at {address} has no workers "
                f"(none joined within {WORKERS_SECONDS:g} s)"
            ) from None
        yield client
    finally:
        client.close()


@contextmanager
def open_runner(spec: ClusterSpec | None = None) -> Iterator[TaskRunner]:
    """The runner of ``spec`` (default: in this process), open for a block: a local cluster
    is started and stopped with it. Signals are noted while it is open (see the module)."""
    spec = spec or ClusterSpec()
    with _noting_signals():
        if spec.kind == ClusterKind.NONE:
            yield InProcessRunner()
        elif spec.kind == ClusterKind.LOCAL:
            with _local_client(spec.workers or default_workers()) as client:
                _check_stop()
                yield DaskRunner(client)
        else:
            assert spec.address is not None
            with _remote_client(spec.address) as client:
                _check_stop()
                yield DaskRunner(client)


def run_all(
    work: Callable[[T], R],
    tasks: Sequence[T],
    *,
    runner: TaskRunner | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_result: Callable[[int, R], None] | None = None,
) -> list[R]:
    """``runner.map(...)``; without a runner, in this process (signals noted meanwhile)."""
    if runner is not None:
        return runner.map(work, tasks, progress=progress, on_result=on_result)
    with open_runner() as local:
        return local.map(work, tasks, progress=progress, on_result=on_result)
