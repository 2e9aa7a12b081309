"""The live run's records, written to the store by a thread of their own, through a store
that stalls.

The coordinator never waits for the store: what it records is queued, in order, and a
writer thread commits it (each batch in one transaction: an input and what it led to are
stored together or not at all). A write the database refuses for now (locked by another
process, busy, the connection lost: SQLAlchemy's `OperationalError`) is tried again with
back-off while the run goes on, the records behind it buffered in order; nothing is dropped
and nothing written twice. The writer says how it is doing (`StoreState`): delayed, and
since when; and, once it could not write for ``patience`` seconds, failed, so that the
coordinator stops the run. It keeps trying after that (a lock that clears late still gets
every record) until it is closed.
"""

from __future__ import annotations

import logging
import queue
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from sqlalchemy.exc import OperationalError

from cokitting.cell.defaults import DEFAULT_STORE_PATIENCE
from cokitting.store import LogEntry, RunStatus, RunWriter, said

log = logging.getLogger(__name__)

#: How long one write waits for the database's write lock before it is tried again [s].
LOCK_WAIT = 0.25
#: The first wait before a write is tried again, and the longest [s].
BACKOFF_MIN = 0.05
BACKOFF_MAX = 1.0


@dataclass(frozen=True)
class StoreState:
    """How the run's recording is doing: ``waiting`` entries not stored yet (besides the
    batch being written), ``delayed`` seconds the store has been refusing the oldest one
    (0: it is not), ``problem`` the store's last refusal, ``failed`` set once the store
    refused for longer than the writer's patience."""

    waiting: int = 0
    delayed: float = 0.0
    problem: str = ""
    failed: bool = False


@dataclass(frozen=True)
class _Job:
    """What the thread writes: ``entries`` in one transaction, or the run's end."""

    entries: tuple[LogEntry, ...] = ()
    end: tuple[RunStatus, str] | None = None
    done: Callable[[], None] | None = None  # called once it is stored

    def run(self, writer: RunWriter) -> None:
        if self.end is None:
            writer.record_all(self.entries)
        elif self.end[0] == RunStatus.FINISHED:
            writer.finish()
        else:
            writer.fail(self.end[1], status=self.end[0])


class PatientWriter:
    """A `RunWriter` that never blocks its caller: entries are queued and written in order
    by a thread of its own; ``report`` hears every change of `StoreState` (from that
    thread). `close` stops it, once what was queued is written or given up."""

    def __init__(
        self,
        writer: RunWriter,
        patience: float = DEFAULT_STORE_PATIENCE,
        report: Callable[[StoreState], None] | None = None,
    ) -> None:
        self.writer = writer
        self.patience = patience
        self._report = report or (lambda _state: None)
        self._jobs: queue.Queue[_Job | None] = queue.Queue()
        self._idle = threading.Condition()
        self._queued = 0  # jobs queued and not done
        self.lost = 0  # entries dropped on an error trying again could not cure
        self._closing = threading.Event()
        self._giving_up = False
        self.state = StoreState()
        self._thread = threading.Thread(target=self._work, name="run-store-writer", daemon=True)
        self._thread.start()

    @property
    def run_id(self) -> int:
        return self.writer.run_id

    # The coordinator's side: none of these waits for the store.

    def record(self, entry: LogEntry, /) -> None:
        self.record_all((entry,))

    def record_all(
        self, entries: Iterable[LogEntry], done: Callable[[], None] | None = None
    ) -> None:
        """Queue ``entries``, to be written in one transaction (``done`` is called, from
        the writer's thread, once they are stored)."""
        batch = tuple(entries)
        if batch:
            self._put(_Job(entries=batch, done=done))

    def finish(self, done: Callable[[], None] | None = None) -> None:
        """The run is finished (``done`` is called once that is stored)."""
        self._put(_Job(end=(RunStatus.FINISHED, ""), done=done))

    def fail(self, note: str, status: RunStatus = RunStatus.FAILED) -> None:
        self._put(_Job(end=(status, note)))

    def flush(self, timeout: float | None = None, *, failed_too: bool = False) -> bool:
        """Wait until everything queued is stored, or the store failed (unless
        ``failed_too``); whether it is all stored."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._idle:
            while self._queued and (failed_too or not self.state.failed):
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    break
                self._idle.wait(0.05 if left is None else min(left, 0.05))
            return self._queued == 0 and self.lost == 0

    def close(self, timeout: float) -> int:
        """Write what is queued (for at most ``timeout`` seconds), then stop; how many
        entries were given up (logged)."""
        self._closing.set()  # a write waiting to be tried again is tried at once
        self.flush(timeout, failed_too=True)
        self._giving_up = True
        self._closing.set()
        self._jobs.put(None)
        self._thread.join(timeout + BACKOFF_MAX)
        lost = self.lost + sum(max(len(job.entries), 1) for job in self._take_queued())
        if lost:
            log.error("run %d: %d entries could not be stored", self.run_id, lost)
        return lost

    def _put(self, job: _Job) -> None:
        with self._idle:
            self._queued += 1
        self._jobs.put(job)

    # The thread.

    def _work(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            outcome = self._write(job)
            if outcome == "given up":
                return  # on close; what is left is counted by `close`
            if outcome == "stored" and job.done is not None:
                job.done()
            with self._idle:
                self._queued -= 1
                self._idle.notify_all()
            if outcome == "stored" and (self.state.delayed or self.state.problem):
                self._set(StoreState(waiting=self._jobs.qsize()))

    def _write(self, job: _Job) -> str:
        """Write ``job`` ("stored"), trying again while the store refuses for now ("given
        up" on close). An error that trying again cannot cure (not an `OperationalError`)
        fails the run at once, and the job is "dropped" (logged, counted)."""
        first_refusal: float | None = None
        delay = BACKOFF_MIN
        while True:
            try:
                job.run(self.writer)
                return "stored"
            except OperationalError as exc:
                now = time.monotonic()
                first_refusal = now if first_refusal is None else first_refusal
                delayed = max(now - first_refusal, 1e-6)
                problem = said(exc)
                failed = self.state.failed or delayed > self.patience
                self._set(StoreState(self._jobs.qsize(), delayed, problem, failed))
                if self._closing.wait(delay):  # closing: try again soon, not at the backoff's
                    time.sleep(BACKOFF_MIN)
                if self._giving_up:
                    self._put_back(job)
                    return "given up"
                delay = min(2 * delay, BACKOFF_MAX)
            except Exception as exc:
                log.exception("run %d: an entry could not be stored", self.run_id)
                self.lost += max(len(job.entries), 1)
                problem = f"{type(exc).__name__}: {exc}"
                self._set(StoreState(self._jobs.qsize(), 0.0, problem, failed=True))
                return "dropped"

    def _put_back(self, job: _Job) -> None:
        """A job given up on close goes back first in the queue, to be counted as lost with
        the rest of it."""
        for item in (job, *self._take_queued()):
            self._jobs.put(item)

    def _take_queued(self) -> list[_Job]:
        """The jobs in the queue, taken out of it."""
        jobs: list[_Job] = []
        while True:
            try:
                item = self._jobs.get_nowait()
            except queue.Empty:
                return jobs
            if item is not None:
                jobs.append(item)

    def _set(self, state: StoreState) -> None:
        if state != self.state:
            self.state = state
            self._report(state)
