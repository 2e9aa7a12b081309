"""Who drives a live run: a lease on the run, held by one coordinator at a time.

A coordinator holds the lease of the run it drives (``runs.lease``: its owner, its last
heartbeat, its expiry) and renews it every few seconds. Another coordinator may take a run
over only when it has no lease, its lease has expired, or its holder is a process of this
host that is gone (a coordinator killed and started again takes its run back at once, not
after the expiry). Each check and change is made under the database's write lock (SQLite's
``BEGIN IMMEDIATE``, a row lock on PostgreSQL), so two coordinators never both win.

Times are Unix seconds of the coordinators' clocks (the cell's hosts keep their clocks in
step, e.g. by NTP; the lease's length is far above their skew).
"""

from __future__ import annotations

import os
import socket
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError
from sqlalchemy import Connection, Engine, select, update
from sqlalchemy.exc import SQLAlchemyError

from cokitting.store.errors import StoreError, no_run, said
from cokitting.store.schema import RunRow

#: How long a lease lasts without a heartbeat [s].
LEASE_SECONDS = 10.0
#: How often its holder renews it [s].
RENEW_SECONDS = 2.5


class Owner(BaseModel):
    """A coordinator process: ``name`` for people, ``token`` unique to it."""

    model_config = ConfigDict(frozen=True)

    name: str
    host: str
    pid: int
    token: str

    @classmethod
    def this_process(cls, what: str = "cokit cell") -> Owner:
        host = socket.gethostname()
        pid = os.getpid()
        return cls(name=f"{what} on {host}, pid {pid}", host=host, pid=pid, token=uuid.uuid4().hex)


class Lease(BaseModel):
    """A run's lease as stored: its owner, its last heartbeat and when it runs out."""

    model_config = ConfigDict(frozen=True)

    owner: Owner
    heartbeat: float
    until: float

    def held_by(self, owner: Owner) -> bool:
        return self.owner.token == owner.token

    def alive(self, now: float) -> bool:
        """Held: not run out, and (on this host) its process still there."""
        if now >= self.until:
            return False
        return self.owner.host != socket.gethostname() or _process_exists(self.owner.pid)


class LeaseHeldError(StoreError):
    """The run is driven by another coordinator, whose lease is alive."""

    def __init__(self, run_id: int, lease: Lease, now: float) -> None:
        self.run_id = run_id
        self.lease = lease
        heard = max(now - lease.heartbeat, 0.0)
        left = max(lease.until - now, 0.0)
        super().__init__(
            f"run {run_id} is driven by {lease.owner.name} (heard from {heard:.0f} s ago; "
            f"its lease runs out in {left:.0f} s unless renewed)"
        )


class LeaseLostError(StoreError):
    """The lease is no longer this coordinator's: another took the run over."""


def _process_exists(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: it exists
        return True
    return True


def new_lease(owner: Owner, now: float, seconds: float = LEASE_SECONDS) -> dict[str, Any]:
    """The ``runs.lease`` value of a lease taken at ``now``."""
    return Lease(owner=owner, heartbeat=now, until=now + seconds).model_dump(mode="json")


def _read(run_id: int, value: Any) -> Lease | None:
    if value is None:
        return None
    try:
        return Lease.model_validate(value)
    except ValidationError as exc:
        raise StoreError(f"run {run_id}: its lease does not read: {exc}") from None


def _locked_lease(connection: Connection, run_id: int) -> Lease | None:
    """Begin a transaction holding the write lock, and read the run's lease."""
    if connection.dialect.name == "sqlite":
        connection.exec_driver_sql("BEGIN IMMEDIATE")
        query = select(RunRow.lease).where(RunRow.id == run_id)
    else:
        query = select(RunRow.lease).where(RunRow.id == run_id).with_for_update()
    row = connection.execute(query).first()
    if row is None:
        raise no_run(run_id, connection.engine.url)
    return _read(run_id, row[0])


def _set(connection: Connection, run_id: int, value: dict[str, Any] | None) -> None:
    connection.execute(update(RunRow).where(RunRow.id == run_id).values(lease=value))
    connection.commit()


def acquire(
    engine: Engine, run_id: int, owner: Owner, now: float, seconds: float = LEASE_SECONDS
) -> Lease | None:
    """Take the run's lease; `LeaseHeldError` when another coordinator's is alive. Returns
    the lease of another coordinator it took over (run out, or its process gone), if any."""
    with _connection(engine) as connection:
        lease = _locked_lease(connection, run_id)
        if lease is not None and not lease.held_by(owner) and lease.alive(now):
            connection.rollback()
            raise LeaseHeldError(run_id, lease, now)
        _set(connection, run_id, new_lease(owner, now, seconds))
    return lease if lease is not None and not lease.held_by(owner) else None


def renew(
    engine: Engine, run_id: int, owner: Owner, now: float, seconds: float = LEASE_SECONDS
) -> None:
    """Push the lease's expiry on; `LeaseLostError` when it is not ``owner``'s any more."""
    with _connection(engine) as connection:
        lease = _locked_lease(connection, run_id)
        if lease is None or not lease.held_by(owner):
            connection.rollback()
            holder = "nobody" if lease is None else lease.owner.name
            raise LeaseLostError(f"run {run_id} is no longer this coordinator's: {holder} has it")
        _set(connection, run_id, new_lease(owner, now, seconds))


def release(engine: Engine, run_id: int, owner: Owner) -> None:
    """Give the lease up, if it is still ``owner``'s."""
    with _connection(engine) as connection:
        lease = _locked_lease(connection, run_id)
        if lease is None or not lease.held_by(owner):
            connection.rollback()
            return
        _set(connection, run_id, None)


def holder(engine: Engine, run_id: int, now: float | None = None) -> Lease | None:
    """The run's lease, if one is alive at ``now`` (the system's time by default)."""
    with _connection(engine) as connection:
        row = connection.execute(select(RunRow.lease).where(RunRow.id == run_id)).first()
    lease = None if row is None else _read(run_id, row[0])
    at = time.time() if now is None else now
    return lease if lease is not None and lease.alive(at) else None


@contextmanager
def _connection(engine: Engine) -> Iterator[Connection]:
    """A connection whose database errors come out as `StoreError`."""
    try:
        with engine.connect() as connection:
            yield connection
    except SQLAlchemyError as exc:
        raise StoreError(f"the run store failed over a lease: {said(exc)}") from None
