"""The patient writer: records in order through a store that refuses for a while."""

from __future__ import annotations

import sqlite3
import threading
from typing import Any

from sqlalchemy.exc import IntegrityError, OperationalError

from cokitting.cell.recording import PatientWriter, StoreState
from cokitting.store import RunStatus


class FlakyWriter:
    """A run writer whose database refuses (locked) until ``open`` is set."""

    run_id = 7

    def __init__(self, error: Exception | None = None) -> None:
        self.stored: list[Any] = []
        self.ends: list[tuple[RunStatus, str]] = []
        self.open = threading.Event()
        self.open.set()
        self.attempts = 0
        self.error = error

    def record_all(self, entries: Any) -> None:
        self.attempts += 1
        if self.error is not None:
            raise self.error
        if not self.open.is_set():
            raise OperationalError("INSERT", {}, sqlite3.OperationalError("database is locked"))
        self.stored.extend(entries)

    def finish(self) -> None:
        self.record_all(())
        self.ends.append((RunStatus.FINISHED, ""))

    def fail(self, note: str, status: RunStatus = RunStatus.FAILED) -> None:
        self.record_all(())
        self.ends.append((status, note))


def test_records_wait_through_a_locked_store_and_are_stored_once_in_order() -> None:
    flaky = FlakyWriter()
    states: list[StoreState] = []
    writer = PatientWriter(flaky, patience=60.0, report=states.append)  # type: ignore[arg-type]
    flaky.open.clear()
    for n in range(5):
        writer.record_all([n, n + 100])
    finished = threading.Event()
    writer.finish(done=finished.set)
    while not states:
        threading.Event().wait(0.01)
    assert states[0].delayed > 0 and states[0].problem == "database is locked"
    assert not states[0].failed and flaky.stored == []
    flaky.open.set()
    assert writer.flush(10)
    assert finished.is_set()
    assert flaky.stored == [x for n in range(5) for x in (n, n + 100)]
    assert flaky.ends == [(RunStatus.FINISHED, "")]
    assert states[-1].delayed == 0 and not states[-1].problem  # it records again
    assert writer.close(1) == 0


def test_a_store_that_refuses_longer_than_the_patience_is_failed_and_still_tried() -> None:
    flaky = FlakyWriter()
    states: list[StoreState] = []
    writer = PatientWriter(flaky, patience=0.2, report=states.append)  # type: ignore[arg-type]
    flaky.open.clear()
    writer.record(1)
    assert not writer.flush(10)  # it returns once failed
    assert states[-1].failed and states[-1].delayed > 0.2
    flaky.open.set()  # the lock clears late: what was held is stored still
    assert writer.flush(10, failed_too=True)
    assert flaky.stored == [1]
    assert writer.close(1) == 0


def test_what_cannot_be_stored_by_close_is_counted_as_lost() -> None:
    flaky = FlakyWriter()
    writer = PatientWriter(flaky, patience=0.1)  # type: ignore[arg-type]
    flaky.open.clear()
    writer.record_all([1, 2])
    writer.record(3)
    writer.fail("stopped", RunStatus.INTERRUPTED)
    assert writer.close(0.2) == 4  # two records, one, and the run's end
    assert flaky.stored == [] and flaky.ends == []


def test_an_error_trying_again_cannot_cure_fails_at_once() -> None:
    error = IntegrityError("INSERT", {}, sqlite3.IntegrityError("UNIQUE constraint failed"))
    flaky = FlakyWriter(error)
    states: list[StoreState] = []
    writer = PatientWriter(flaky, patience=60.0, report=states.append)  # type: ignore[arg-type]
    writer.record(1)
    assert not writer.flush(10)
    assert states[-1].failed and "UNIQUE constraint failed" in states[-1].problem
    assert flaky.attempts == 1
    assert writer.close(0.1) == 1


def test_a_refusal_is_said_in_the_databases_first_line_never_its_statement() -> None:
    said = "canceling statement due to lock timeout\nLINE 1: INSERT INTO events (run_id, ...\n"
    error = OperationalError("INSERT INTO events", {}, Exception(said))
    states: list[StoreState] = []
    flaky = FlakyWriter(error)
    writer = PatientWriter(flaky, patience=60.0, report=states.append)  # type: ignore[arg-type]
    writer.record(1)
    while not states:
        threading.Event().wait(0.01)
    assert states[0].problem == "canceling statement due to lock timeout"
    assert writer.close(0.1) == 1
