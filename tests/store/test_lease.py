"""One coordinator per live run: the lease on a run, on SQLite and on PostgreSQL."""

from __future__ import annotations

import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from sqlalchemy import create_engine

from cokitting.execution import Mode
from cokitting.store import (
    LEASE_SECONDS,
    Lease,
    LeaseHeldError,
    LeaseLostError,
    OpenMode,
    Owner,
    RunConfig,
    RunKind,
    RunStore,
    StoreError,
)

NOW = 1_700_000_000.0


@pytest.fixture(params=["sqlite", pytest.param("postgresql", marks=pytest.mark.slow)])
def store(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[RunStore]:
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path / 'runs.db'}"
    else:
        url = request.getfixturevalue("postgres_url")
    with RunStore(url) as opened:
        yield opened


def owner(name: str) -> Owner:
    return Owner.this_process(name)


def live_run(store: RunStore, holder: Owner | None) -> int:
    writer = store.begin(
        kind=RunKind.LIVE,
        mode=Mode.ONLINE,
        station="s",
        config=RunConfig(),
        lease=None if holder is None else (holder, NOW),
    )
    return writer.run_id


def test_a_run_is_driven_by_one_coordinator_until_its_lease_runs_out(store: RunStore) -> None:
    first, second = owner("first"), owner("second")
    run = live_run(store, first)
    lease = store.lease(run, NOW + 1)
    assert lease is not None and lease.owner == first
    with pytest.raises(LeaseHeldError, match=r"driven by first on .*, pid \d+") as held:
        store.acquire_lease(run, second, NOW + 1, 10.0)
    assert held.value.lease.owner.name == first.name
    store.renew_lease(run, first, NOW + 8, 10.0)  # the heartbeat pushes the expiry on
    with pytest.raises(LeaseHeldError):
        store.acquire_lease(run, second, NOW + 12, 10.0)
    taken = store.acquire_lease(run, second, NOW + 18.5, 10.0)  # ran out at NOW + 18
    assert taken is not None and taken.owner == first
    with pytest.raises(LeaseLostError, match="second"):
        store.renew_lease(run, first, NOW + 19, 10.0)  # the first one learns it
    store.release_lease(run, first)  # not its own any more: nothing changes
    assert store.lease(run, NOW + 20) is not None
    store.release_lease(run, second)
    assert store.lease(run, NOW + 20) is None
    assert store.acquire_lease(run, first, NOW + 21, 10.0) is None  # free: taken at once


@contextmanager
def runs_locked(store: RunStore) -> Iterator[None]:
    """Another connection holds the lock the lease needs (SQLite's write lock; PostgreSQL's
    table of the runs, in access exclusive mode) for the block."""
    engine = create_engine(store.engine.url)
    try:
        with engine.connect() as locker:
            if engine.dialect.name == "sqlite":
                locker.exec_driver_sql("BEGIN IMMEDIATE")
            else:
                locker.exec_driver_sql("LOCK TABLE runs IN ACCESS EXCLUSIVE MODE")
            yield
            locker.rollback()
    finally:
        engine.dispose()


def test_a_lease_told_how_long_to_wait_for_the_lock_fails_in_one_line(store: RunStore) -> None:
    """A coordinator's heartbeat and release wait for another's lock no longer than asked
    (PostgreSQL's own wait is for ever), and say why in one line, never the statement."""
    holder = owner("first")
    run = live_run(store, holder)
    with runs_locked(store):
        for attempt in (
            lambda: store.renew_lease(run, holder, NOW + 1, 10.0, lock_wait=0.1),
            lambda: store.release_lease(run, holder, lock_wait=0.1),
        ):
            with pytest.raises(StoreError, match="the run store failed over a lease") as failed:
                attempt()
            assert "\n" not in str(failed.value) and "SELECT" not in str(failed.value)
    store.release_lease(run, holder, lock_wait=0.1)  # the lock cleared: given up
    assert store.lease(run, NOW + 1) is None


def test_a_coordinator_starting_waits_for_the_lock_no_longer_than_asked(store: RunStore) -> None:
    """Beginning a live run, or taking over one to resume, while another holds the lock:
    refused in one line after the wait asked for (a cell's start-up, bounded by its store
    patience), nothing created."""
    holder = owner("first")
    run = live_run(store, None)
    before = [r.id for r in store.runs()]  # a PostgreSQL server serves a whole session
    with runs_locked(store):
        with pytest.raises(StoreError, match=r"did not take a new run in 0\.1 s") as failed:
            store.begin(
                kind=RunKind.LIVE,
                mode=Mode.ONLINE,
                station="s",
                config=RunConfig(),
                lease=(holder, NOW),
                lock_wait=0.1,
            )
        assert "\n" not in str(failed.value) and "INSERT" not in str(failed.value)
        with pytest.raises(StoreError, match="the run store failed over a lease"):
            store.acquire_lease(run, holder, NOW, 10.0, lock_wait=0.1)
    assert [r.id for r in store.runs()] == before
    assert store.acquire_lease(run, holder, NOW, 10.0, lock_wait=0.1) is None


def test_the_lease_of_a_coordinator_that_is_gone_is_taken_at_once(store: RunStore) -> None:
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    dead = Owner.this_process("killed").model_copy(update={"pid": int(gone.stdout)})
    run = live_run(store, dead)
    assert store.lease(run, NOW + 1) is None  # on this host, and its process is gone
    taken = store.acquire_lease(run, owner("restarted"), NOW + 1, 10.0)
    assert taken == Lease(owner=dead, heartbeat=NOW, until=NOW + LEASE_SECONDS)


def test_two_coordinators_taking_a_free_run_at_once_do_not_both_win(store: RunStore) -> None:
    run = live_run(store, None)
    winners: list[str] = []
    losers: list[str] = []

    def take(name: str) -> None:
        try:
            store.acquire_lease(run, owner(name), NOW, 10.0)
            winners.append(name)
        except LeaseHeldError:
            losers.append(name)

    threads = [threading.Thread(target=take, args=(f"c{k}",)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(winners) == 1 and len(losers) == 3


def test_a_reader_sees_the_lease(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'runs.db'}"
    with RunStore(url) as store:
        run = live_run(store, owner("holder"))
    with RunStore(url, mode=OpenMode.READ) as reader:
        lease = reader.lease(run, NOW)
        assert lease is not None and lease.owner.name.startswith("holder on ")


def test_the_lease_of_a_run_not_in_the_store_is_refused_as_the_store_words_it(
    store: RunStore,
) -> None:
    with pytest.raises(StoreError) as missing:
        store.acquire_lease(99, owner("first"), NOW, 10.0)
    with pytest.raises(StoreError) as unknown:
        store.summary(99)
    assert str(missing.value) == str(unknown.value)
    assert str(missing.value).startswith("no run 99 in ")
