"""The run store's schema version, and the upgrade of an older store to this version's.

A store keeps its schema version in ``schema_version``; one with ``runs`` but without that
table was written before the schema had a version: it is version 1. Opening a store to
write upgrades it: every step from its version to `SCHEMA_VERSION`, then the tables it
lacks, in one transaction and under a lock, so that the processes that open one store at
once (the studies' workers) upgrade it once and none sees it half done: SQLite's write lock
(``BEGIN IMMEDIATE``), PostgreSQL's advisory lock. Opening to read never changes a store.

To change the schema: change `schema`, bump `SCHEMA_VERSION`, and add a `Step` that brings
a store of the version before to it (`add_column` for a new column). A new table needs no
step: the upgrade creates the tables a store lacks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from sqlalchemy import Column, Connection, Engine, delete, insert, inspect, select, text

from cokitting.store.errors import StoreError
from cokitting.store.schema import SCHEMA_VERSION, Base, EventRow, RunRow, SchemaVersionRow

#: The key of the PostgreSQL advisory lock held while a store is upgraded.
LOCK_KEY = 0x636F6B6974  # "cokit"


@dataclass(frozen=True)
class Step:
    """What brings a store of version ``version - 1`` to ``version``."""

    version: int
    what: str
    apply: Callable[[Connection], None]


def add_column(connection: Connection, column: Column[Any]) -> None:
    """``ALTER TABLE ... ADD COLUMN``, typed as the schema types it on this database."""
    quote = connection.dialect.identifier_preparer.quote
    kind = column.type.compile(dialect=connection.dialect)
    connection.exec_driver_sql(
        f"ALTER TABLE {quote(column.table.name)} ADD COLUMN {quote(column.name)} {kind}"
    )


def _typed_log(connection: Connection) -> None:
    events = Base.metadata.tables[EventRow.__tablename__].c
    add_column(connection, events.source)
    add_column(connection, events.data)


def _worker_column(connection: Connection) -> None:
    runs = Base.metadata.tables[RunRow.__tablename__]
    add_column(connection, runs.c.worker)
    next(i for i in runs.indexes if i.name == "ix_runs_worker").create(connection)


def _lease(connection: Connection) -> None:
    add_column(connection, Base.metadata.tables[RunRow.__tablename__].c.lease)


STEPS = (
    Step(2, "the typed run log: events.source and events.data", _typed_log),
    Step(3, "the worker of each run: runs.worker, indexed with the station", _worker_column),
    Step(4, "one coordinator per live run: runs.lease", _lease),
)


def stored_version(connection: Connection) -> int | None:
    """The store's schema version; None when the database holds no store yet."""
    tables = set(inspect(connection).get_table_names())
    if SchemaVersionRow.__tablename__ in tables:
        version = connection.execute(select(SchemaVersionRow.version)).scalar()
        if version is None:
            raise StoreError("the store's schema_version table is empty")
        return int(version)
    return 1 if RunRow.__tablename__ in tables else None


def check_known(version: int) -> None:
    if version > SCHEMA_VERSION:
        raise StoreError(
            f"the store has schema version {version}, written by a newer cokit; "
            f"this one knows versions up to {SCHEMA_VERSION}"
        )


def upgrade(engine: Engine) -> None:
    """Create the store, or bring it to `SCHEMA_VERSION`; nothing when it is there already."""
    with engine.connect() as connection:
        version = stored_version(connection)
        connection.rollback()
        if version == SCHEMA_VERSION:
            return
        _lock(connection)
        version = stored_version(connection)  # again: another process may have done it
        if version is not None:
            check_known(version)
            for step in STEPS:
                if step.version > version:
                    step.apply(connection)
        Base.metadata.create_all(connection)
        connection.execute(delete(SchemaVersionRow))
        connection.execute(insert(SchemaVersionRow).values(version=SCHEMA_VERSION))
        connection.commit()


def _lock(connection: Connection) -> None:
    """Begin the upgrade's transaction, holding the lock other upgraders wait on."""
    match connection.dialect.name:
        case "sqlite":
            connection.exec_driver_sql("BEGIN IMMEDIATE")
        case "postgresql":
            connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": LOCK_KEY})
