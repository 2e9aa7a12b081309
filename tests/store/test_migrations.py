"""The store's schema version: an older store upgraded once by whoever opens it to write,
never by a reader; a newer one refused; a store that does not exist never made by a reader."""

from __future__ import annotations

import multiprocessing
import shutil
from pathlib import Path

import pytest
from sqlalchemy import create_engine, inspect, text

from cokitting.execution import KitStart, Mode
from cokitting.store import (
    SCHEMA_VERSION,
    OpenMode,
    RunConfig,
    RunKind,
    RunStatus,
    RunStore,
    StoreError,
)
from cokitting.store.migrations import STEPS

FIXTURE = Path(__file__).with_name("store-299591e.db")


@pytest.fixture
def old_store(tmp_path: Path) -> str:
    path = tmp_path / "old.db"
    shutil.copyfile(FIXTURE, path)
    return f"sqlite:///{path}"


def columns(url: str, table: str) -> list[str]:
    engine = create_engine(url)
    try:
        return [c["name"] for c in inspect(engine).get_columns(table)]
    finally:
        engine.dispose()


def test_the_steps_lead_to_this_version() -> None:
    assert [step.version for step in STEPS] == list(range(2, SCHEMA_VERSION + 1))


def test_opening_an_old_store_to_write_upgrades_it_keeping_every_run(old_store: str) -> None:
    with RunStore(old_store, mode=OpenMode.READ) as reader:
        before = [reader.load(run.id) for run in reader.runs()]
    with RunStore(old_store) as store:
        assert store.version == SCHEMA_VERSION
        after = [store.load(run.id) for run in store.runs()]
    assert after == before
    assert columns(old_store, "events").count("data") == 1
    with RunStore(old_store) as again:  # nothing left to do
        assert again.version == SCHEMA_VERSION


def _write_a_run(url: str) -> int:
    with RunStore(url) as store:
        writer = store.begin(
            kind=RunKind.SIMULATION, mode=Mode.HUMAN, station="w", config=RunConfig()
        )
        writer.record(KitStart(0, ("1",), 0.0))
        writer.finish()
        return writer.run_id


@pytest.mark.slow
def test_processes_opening_an_old_store_at_once_upgrade_it_once(old_store: str) -> None:
    with multiprocessing.get_context("spawn").Pool(4) as pool:
        ids = pool.map(_write_a_run, [old_store] * 4)
    assert len(set(ids)) == 4
    assert columns(old_store, "events").count("source") == 1
    with RunStore(old_store, mode=OpenMode.READ) as store:
        assert store.version == SCHEMA_VERSION
        statuses = {run.id: run.status for run in store.runs()}
    assert all(statuses[i] == RunStatus.FINISHED for i in ids)


def test_a_store_of_a_newer_schema_is_refused(tmp_path: Path) -> None:
    url = f"sqlite:///{tmp_path / 'runs.db'}"
    RunStore(url).close()
    engine = create_engine(url)
    with engine.begin() as connection:
        connection.execute(text("UPDATE schema_version SET version = 99"))
    engine.dispose()
    for mode in OpenMode:
        with pytest.raises(StoreError, match="schema version 99, written by a newer cokit"):
            RunStore(url, mode=mode)


def test_a_reader_never_makes_a_store(tmp_path: Path) -> None:
    missing = tmp_path / "typo.db"
    with pytest.raises(StoreError, match="no run store at"):
        RunStore(f"sqlite:///{missing}", mode=OpenMode.READ)
    assert not missing.exists()
    empty = tmp_path / "empty.db"
    empty.touch()  # a database, but no store in it
    with pytest.raises(StoreError, match="holds no run store"):
        RunStore(f"sqlite:///{empty}", mode=OpenMode.READ)


def test_a_store_open_to_read_is_not_written(old_store: str) -> None:
    with RunStore(old_store, mode=OpenMode.READ) as store:
        with pytest.raises(StoreError, match="open to read"):
            store.begin(kind=RunKind.SIMULATION, mode=Mode.HUMAN, station="s", config=RunConfig())
        with pytest.raises(StoreError, match="open to read"):
            store.writer(3)


def test_postgresql_upgrades_a_store_of_schema_1(postgres_url: str) -> None:
    with RunStore(postgres_url):  # a store of this version, then taken back to schema 1
        pass
    engine = create_engine(postgres_url)
    with engine.begin() as connection:
        connection.execute(text("ALTER TABLE events DROP COLUMN source, DROP COLUMN data"))
        connection.execute(text("ALTER TABLE runs DROP COLUMN worker"))  # its index with it
        connection.execute(text("ALTER TABLE runs DROP COLUMN lease"))
        connection.execute(text("DROP TABLE schema_version"))
    engine.dispose()
    with RunStore(postgres_url, mode=OpenMode.READ) as reader:
        assert reader.version == 1
        reader.runs()
    with RunStore(postgres_url) as store:
        assert store.version == SCHEMA_VERSION
    assert {"source", "data"} <= set(columns(postgres_url, "events"))
    assert {"worker", "lease"} <= set(columns(postgres_url, "runs"))
