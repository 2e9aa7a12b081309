"""The run store: every run, written as it happens, read back for listing and reports.

`RunStore(url, mode=...)` opens any SQLAlchemy database URL (SQLite by default, PostgreSQL
with the ``postgres`` extra), to write (`OpenMode.WRITE`: the store is created if missing,
and upgraded if older, see `migrations`) or to read (`OpenMode.READ`: a store that does not
exist is refused, and an older one is read as it is, never changed). `RunStore.begin`
creates a run and returns a `RunWriter`, the executor's `Recorder`: each record is
committed when it arrives, so a run that fails or is interrupted keeps everything it
recorded; `RunWriter.closing` closes a run as finished, failed or interrupted by how a block
ends. A run can also be created queued and written later by another process
(`RunStore.writer`): several processes may write their own runs into one database at once,
as the studies' worker processes do. `RunStore.load` reads a run back into its typed log.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from enum import StrEnum
from pathlib import Path
from typing import Any, TypeVar

from pydantic import ValidationError
from sqlalchemy import (
    Engine,
    RowMapping,
    Select,
    Table,
    create_engine,
    event,
    func,
    inspect,
    select,
)
from sqlalchemy.exc import ArgumentError, NoSuchModuleError, OperationalError, SQLAlchemyError
from sqlalchemy.orm import Session

from cokitting.execution import (
    INDICES,
    Cause,
    ExecutedPick,
    InputRecord,
    KitRecord,
    KitStart,
    Mode,
    PlanRecord,
    RunMetrics,
)
from cokitting.execution.metrics import KitMetrics
from cokitting.model import Agent, InputError, parse_instance, parse_schedule
from cokitting.store.codec import (
    EntrySource,
    UnknownEntryError,
    entry_of,
    fields_of,
    kind_of,
    source_of,
)
from cokitting.store.config import RunConfig
from cokitting.store.errors import StoreError, no_run, said, shown
from cokitting.store.lease import (
    LEASE_SECONDS,
    Lease,
    Owner,
    acquire,
    holder,
    new_lease,
    release,
    renew,
)
from cokitting.store.legacy import legacy_inputs, legacy_note
from cokitting.store.migrations import check_known, stored_version, upgrade
from cokitting.store.runlog import LogEntry, Note, describe
from cokitting.store.schema import Base, EventRow, KitRow, MetricRow, PickRow, PlanRow, RunRow

#: The database used when no URL is given: ``$COKIT_DB``, else a SQLite file here.
DEFAULT_URL = "sqlite:///cokit-runs.db"

E = TypeVar("E", bound=StrEnum)


def default_url() -> str:
    return os.environ.get("COKIT_DB", DEFAULT_URL)


class RunStatus(StrEnum):
    QUEUED = "queued"  # created, not started yet
    RUNNING = "running"
    FINISHED = "finished"
    FAILED = "failed"
    INTERRUPTED = "interrupted"


class RunKind(StrEnum):
    """What made a run."""

    SIMULATION = "simulation"  # cokit simulate, cokit demo
    EXPERIMENT = "experiment"  # cokit study experiment
    WORKER_STUDY = "worker-study"  # cokit study worker
    LIVE = "live"  # cokit cell


class OpenMode(StrEnum):
    """What a command does with a store: only the commands that write a run create one."""

    READ = "read"  # an existing store, as it is: never created, never upgraded
    WRITE = "write"  # created if missing, upgraded to this version's schema


def _now() -> datetime:
    return datetime.now(UTC)


def _sqlite_pragmas(connection: Any, _record: Any) -> None:
    """WAL and normal sync: a commit per record stays cheap, and readers never block."""
    cursor = connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=NORMAL")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


@dataclass(frozen=True)
class RunSummary:
    """A run as `cokit runs` lists it."""

    id: int
    created_at: datetime
    finished_at: datetime | None
    kind: RunKind
    mode: Mode
    station: str
    seed: int | None
    label: str
    status: RunStatus
    note: str
    kits: int
    baseline_id: int | None
    config: RunConfig
    metrics: dict[str, float]
    worker: str = ""  # whose picks these are ("" before schema 3)

    def to_json(self) -> str:
        """The run as ``cokit runs --json`` prints it, one line."""
        return json.dumps(
            {
                "id": self.id,
                "created_at": self.created_at.isoformat(),
                "kind": self.kind,
                "mode": self.mode,
                "station": self.station,
                "seed": self.seed,
                "label": self.label,
                "status": self.status,
                "kits": self.kits,
                "baseline": self.baseline_id,
                "worker": self.worker,
                "metrics": self.metrics,
            }
        )


@dataclass(frozen=True)
class WorkerPicks:
    """A worker's recorded picks at a station, as columns, in the order they were recorded
    (by run, then within each run); the robot's picks of those runs too."""

    runs: tuple[int, ...]
    agents: tuple[Agent, ...]
    objects: tuple[str, ...]
    starts: tuple[float, ...]
    ends: tuple[float, ...]
    nominals: tuple[float, ...]

    def __len__(self) -> int:
        return len(self.objects)

    @property
    def columns(
        self,
    ) -> tuple[
        tuple[Agent, ...], tuple[str, ...], tuple[float, ...], tuple[float, ...], tuple[float, ...]
    ]:
        """Agents, objects, starts, ends and nominal durations: what a model learns from."""
        return self.agents, self.objects, self.starts, self.ends, self.nominals


@dataclass(frozen=True)
class StoredRun:
    """A run read back from the store: its typed log, by kind of entry, each in order.

    ``inputs`` are the events its executor was fed; for a run written before they were
    recorded (schema 1) they are derived from its notes, and ``inputs_derived`` is true.
    """

    summary: RunSummary
    kit_starts: tuple[KitStart, ...]
    kits: tuple[KitRecord, ...]  # the finished kits
    plans: tuple[PlanRecord, ...]
    picks: tuple[ExecutedPick, ...]
    notes: tuple[Note, ...]
    inputs: tuple[InputRecord, ...]
    inputs_derived: bool = False
    metrics: dict[str, float] = field(default_factory=dict)  # run-level values as stored

    @property
    def unfinished_kits(self) -> tuple[KitStart, ...]:
        done = {k.kit for k in self.kits}
        return tuple(k for k in self.kit_starts if k.kit not in done)

    @property
    def run_metrics(self) -> RunMetrics:
        return RunMetrics.of(self.kits)


def _select(table: type[Base], present: set[str] | None = None) -> Select[Any]:
    """Every column of ``table`` the store has (all of them when ``present`` is None)."""
    columns: Table = Base.metadata.tables[table.__tablename__]
    return select(*(c for c in columns.c if present is None or c.name in present))


class RunStore:
    """A database of runs, open to read or to write."""

    def __init__(self, url: str | None = None, *, mode: OpenMode = OpenMode.WRITE) -> None:
        self.url = url or default_url()
        self.mode = mode
        self._waiting: dict[float, Engine] = {}  # the engines that wait briefly for a lock
        try:
            self.engine: Engine = create_engine(self.url)
        except (ArgumentError, NoSuchModuleError, ImportError) as exc:
            raise StoreError(f"cannot use database URL {shown(self.url)!r}: {exc}") from None
        if self.engine.dialect.name == "sqlite":
            self._check_sqlite_file()
            event.listen(self.engine, "connect", _sqlite_pragmas)
        try:
            if mode == OpenMode.WRITE:
                upgrade(self.engine)
            with self.engine.connect() as connection:
                version = stored_version(connection)
                inspector = inspect(connection)
                self._columns = {
                    table: {c["name"] for c in inspector.get_columns(table)}
                    for table in inspector.get_table_names()
                }
        except SQLAlchemyError as exc:
            self.engine.dispose()
            raise StoreError(f"cannot open database {self.shown_url}: {said(exc)}") from None
        if version is None:
            self.engine.dispose()
            raise StoreError(f"{self.shown_url} holds no run store")
        check_known(version)
        self.version = version

    def _check_sqlite_file(self) -> None:
        database = self.engine.url.database
        if self.mode != OpenMode.READ or not database or database == ":memory:":
            return
        if not Path(database).is_file():
            raise StoreError(
                f"no run store at {self.shown_url}: only the commands that record a run "
                "create one (cokit simulate, cokit cell, cokit study experiment)"
            )

    @property
    def shown_url(self) -> str:
        """The store's URL as screens show it: without its password (``url`` has it)."""
        return shown(self.engine.url)

    def close(self) -> None:
        self.engine.dispose()
        for engine in self._waiting.values():
            engine.dispose()

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def _writable(self) -> None:
        if self.mode != OpenMode.WRITE:
            raise StoreError(f"{self.shown_url} is open to read, not to write")

    # ---- writing -----------------------------------------------------------------------

    def begin(
        self,
        *,
        kind: RunKind,
        mode: Mode,
        station: str,
        config: RunConfig,
        seed: int | None = None,
        label: str = "",
        baseline_id: int | None = None,
        status: RunStatus = RunStatus.RUNNING,
        worker: str = "",
        lease: tuple[Owner, float] | None = None,
        lock_wait: float | None = None,
    ) -> RunWriter:
        """Create a run (running, or queued for a writer to start later) and return the
        recorder that fills it in; ``worker`` is whose picks it records; ``lease``: (its
        owner, now), the run is created held. With ``lock_wait``, `StoreError` once the
        store's lock is held that long by another."""
        self._writable()
        row = RunRow(
            created_at=_now(),
            kind=kind.value,
            mode=mode.value,
            station=station,
            seed=seed,
            label=label,
            status=status.value,
            note="",
            config=config.model_dump(mode="json", exclude_none=True),
            baseline_id=baseline_id,
            worker=worker,
            lease=None if lease is None else new_lease(*lease),
        )
        try:
            with Session(self._engine_waiting(lock_wait)) as session:
                session.add(row)
                session.commit()
                run_id = row.id
        except OperationalError as exc:
            if lock_wait is None:
                raise
            waited = f"the run store did not take a new run in {lock_wait:g} s"
            raise StoreError(f"{waited}: {said(exc)}") from None
        return RunWriter(self.engine, run_id)

    def writer(self, run_id: int, *, lock_wait: float | None = None) -> RunWriter:
        """The recorder of a run created before (queued, or one to resume), to fill it in
        from here. ``lock_wait``: each of its writes waits at most that many seconds for
        the database's write lock, then fails (`OperationalError`) for its caller to try
        again, instead of the driver's default (5 s on SQLite, for ever on PostgreSQL)."""
        self._writable()
        with Session(self.engine) as session:
            self._run_row(session, run_id)
        return RunWriter(self._engine_waiting(lock_wait), run_id)

    def _engine_waiting(self, seconds: float | None) -> Engine:
        """The engine whose statements wait at most ``seconds`` for a lock (None: the
        driver's default)."""
        if seconds is None:
            return self.engine
        if seconds not in self._waiting:
            url = self.engine.url
            if url.get_backend_name() == "sqlite" and url.database not in (None, "", ":memory:"):
                engine = create_engine(url, connect_args={"timeout": seconds})
                event.listen(engine, "connect", _sqlite_pragmas)
            elif url.get_backend_name() == "postgresql":
                wait = f"-c lock_timeout={max(1, round(seconds * 1000))}"
                engine = create_engine(url, connect_args={"options": wait})
            else:
                return self.engine
            self._waiting[seconds] = engine
        return self._waiting[seconds]

    def save(self, records: Iterable[LogEntry], **run: Any) -> int:
        """Store a run that was recorded elsewhere (in memory), as finished; returns its id."""
        with self.begin(**run).closing() as writer:
            writer.record_all(records)
        return writer.run_id

    def abandon(self, run_ids: Iterable[int], note: str) -> None:
        """Close runs that will not go on (their writers stopped or died): delete those never
        started (queued, so empty), mark those still running failed with ``note``."""
        self._writable()
        ids = list(run_ids)
        with Session(self.engine) as session:
            rows = session.scalars(select(RunRow).where(RunRow.id.in_(ids))).all()
            running = [row.id for row in rows if row.status == RunStatus.RUNNING]
            for row in rows:
                if row.status == RunStatus.QUEUED:
                    session.delete(row)
            session.commit()
        for run_id in running:
            RunWriter(self.engine, run_id).fail(note)

    # ---- the lease of a live run (`lease`) --------------------------------------------

    def acquire_lease(
        self,
        run_id: int,
        owner: Owner,
        now: float,
        seconds: float = LEASE_SECONDS,
        *,
        lock_wait: float | None = None,
    ) -> Lease | None:
        """Take the run over for ``owner``; `LeaseHeldError` says who holds it, if anyone.
        Returns the run-out lease of another coordinator it took over, if any. With
        ``lock_wait``, `StoreError` once the store's lock is held that long by another."""
        self._writable()
        return acquire(self._engine_waiting(lock_wait), run_id, owner, now, seconds)

    def renew_lease(
        self,
        run_id: int,
        owner: Owner,
        now: float,
        seconds: float = LEASE_SECONDS,
        *,
        lock_wait: float | None = None,
    ) -> None:
        """The holder's heartbeat; `LeaseLostError` if the run was taken over."""
        self._writable()
        renew(self._engine_waiting(lock_wait), run_id, owner, now, seconds)

    def release_lease(self, run_id: int, owner: Owner, *, lock_wait: float | None = None) -> None:
        self._writable()
        release(self._engine_waiting(lock_wait), run_id, owner)

    def lease(self, run_id: int, now: float | None = None) -> Lease | None:
        """The run's lease, if one is alive (at ``now``, Unix seconds)."""
        if "lease" not in self._columns.get(RunRow.__tablename__, set()):
            return None
        return holder(self.engine, run_id, now)

    def set_baseline(self, run_id: int, baseline_id: int) -> None:
        self._writable()
        with Session(self.engine) as session:
            row = self._run_row(session, run_id)
            row.baseline_id = baseline_id
            session.commit()

    # ---- reading -----------------------------------------------------------------------

    @property
    def _has_workers(self) -> bool:
        """Whether the store records each run's worker (schema 3 on; a store opened to read
        is not upgraded)."""
        return "worker" in self._columns.get(RunRow.__tablename__, set())

    def _read(self, table: type[Base]) -> Select[Any]:
        return _select(table, self._columns.get(table.__tablename__, set()))

    def runs(self) -> list[RunSummary]:
        """Every run, newest first."""
        with Session(self.engine) as session:
            rows = session.execute(self._read(RunRow).order_by(RunRow.id.desc())).mappings()
            return [self._summary(session, row) for row in rows.all()]

    def workers(self, station: str | None = None) -> list[str]:
        """The workers with recorded runs (at ``station``), in the order they first came."""
        query = select(RunRow.worker).where(RunRow.worker.is_not(None), RunRow.worker != "")
        if station is not None:
            query = query.where(RunRow.station == station)
        if not self._has_workers:
            return []
        with Session(self.engine) as session:
            names = session.scalars(query.order_by(RunRow.id)).all()
        return list(dict.fromkeys(n for n in names if n is not None))

    def worker_picks(
        self, worker: str, station: str, *, before_run: int | None = None
    ) -> WorkerPicks:
        """Every pick recorded in the runs of ``worker`` at ``station`` (of runs before
        ``before_run`` only, when given), the robot's included, in the order recorded."""
        query = (
            select(
                PickRow.run_id,
                PickRow.agent,
                PickRow.object,
                PickRow.start,
                PickRow.end,
                PickRow.nominal_duration,
            )
            .join(RunRow, RunRow.id == PickRow.run_id)
            .where(RunRow.worker == worker, RunRow.station == station)
            .order_by(PickRow.run_id, PickRow.id)
        )
        if before_run is not None:
            query = query.where(RunRow.id < before_run)
        rows: Sequence[Any] = []
        if self._has_workers:
            with self.engine.connect() as connection:  # rows as tuples: no ORM per row
                rows = connection.execute(query).all()
        columns = list(zip(*rows, strict=True)) if rows else [()] * 6
        return WorkerPicks(
            runs=tuple(columns[0]),
            agents=tuple(Agent(a) for a in columns[1]),
            objects=tuple(columns[2]),
            starts=tuple(columns[3]),
            ends=tuple(columns[4]),
            nominals=tuple(columns[5]),
        )

    def summary(self, run_id: int) -> RunSummary:
        with Session(self.engine) as session:
            return self._summary(session, self._run_mapping(session, run_id))

    def load(self, run_id: int) -> StoredRun:
        """Everything a run recorded."""
        with Session(self.engine) as session:
            summary = self._summary(session, self._run_mapping(session, run_id))
            kit_rows = session.execute(
                self._read(KitRow).where(KitRow.run_id == run_id).order_by(KitRow.number)
            ).mappings()
            kit_rows_list = kit_rows.all()
            plans = tuple(
                _plan_record(row)
                for row in session.execute(
                    self._read(PlanRow)
                    .where(PlanRow.run_id == run_id)
                    .order_by(PlanRow.kit, PlanRow.number)
                ).mappings()
            )
            picks = _picks(session, run_id, self._read(PickRow))
            event_rows = session.execute(
                self._read(EventRow).where(EventRow.run_id == run_id).order_by(EventRow.id)
            ).mappings()
            starts = tuple(
                KitStart(row["number"], tuple(row["objects"]), row["start"])
                for row in kit_rows_list
            )
            notes, inputs, derived = _log(run_id, event_rows.all(), starts, picks)
        kits = tuple(_kit_record(row, picks) for row in kit_rows_list if row["end"] is not None)
        return StoredRun(
            summary, starts, kits, plans, picks, notes, inputs, derived, summary.metrics
        )

    def _run_row(self, session: Session, run_id: int) -> RunRow:
        row = session.get(RunRow, run_id)
        if row is None:
            raise no_run(run_id, self.engine.url)
        return row

    def _run_mapping(self, session: Session, run_id: int) -> RowMapping:
        row = session.execute(self._read(RunRow).where(RunRow.id == run_id)).mappings().first()
        if row is None:
            raise no_run(run_id, self.engine.url)
        return row

    def _summary(self, session: Session, row: RowMapping) -> RunSummary:
        run_id = row["id"]
        kits = session.scalar(
            select(func.count()).select_from(KitRow).where(KitRow.run_id == run_id)
        )
        metrics = {
            m.name: m.value
            for m in session.execute(
                select(MetricRow.name, MetricRow.value).where(
                    MetricRow.run_id == run_id, MetricRow.kit.is_(None)
                )
            )
        }
        try:
            config = RunConfig.model_validate(row["config"] or {})
        except ValidationError as exc:
            raise StoreError(f"run {run_id}: its config does not read: {exc}") from None
        return RunSummary(
            id=run_id,
            created_at=row["created_at"],
            finished_at=row["finished_at"],
            kind=_enum(RunKind, row["kind"], run_id, "kind"),
            mode=_enum(Mode, row["mode"], run_id, "mode"),
            station=row["station"],
            seed=row["seed"],
            label=row["label"],
            status=_enum(RunStatus, row["status"], run_id, "status"),
            note=row["note"],
            kits=int(kits or 0),
            baseline_id=row["baseline_id"],
            config=config,
            metrics=metrics,
            worker=row.get("worker") or "",
        )


def _enum(kind: type[E], value: str, run_id: int, column: str) -> E:
    try:
        return kind(value)
    except ValueError:
        known = ", ".join(member.value for member in kind)
        raise StoreError(f"run {run_id}: {column} {value!r} is not one of {known}") from None


def _log(
    run_id: int,
    rows: Sequence[RowMapping],
    starts: Sequence[KitStart],
    picks: Sequence[ExecutedPick],
) -> tuple[tuple[Note, ...], tuple[InputRecord, ...], bool]:
    """A run's notes and inputs from its ``events`` rows; the inputs of a run that recorded
    none are derived from its schema-1 notes (and the last value says so)."""
    objects = {k.kit: k.objects for k in starts}
    notes: list[Note] = []
    inputs: list[InputRecord] = []
    legacy: list[Note] = []
    for row in rows:
        source, time, kit, kind = row.get("source"), row["time"], row["kit"], row["kind"]
        try:
            if source is None:
                note = legacy_note(kind, row["detail"], time=time, kit=kit, objects=objects)
                notes.append(note)
                legacy.append(note)
                continue
            entry = entry_of(EntrySource(source), kind, time, kit, row.get("data") or {})
        except (UnknownEntryError, ValueError) as exc:
            raise StoreError(f"run {run_id}, event {row['id']}: {exc}") from None
        if isinstance(entry, InputRecord):
            inputs.append(entry)
        else:
            notes.append(entry)
    if inputs or not legacy:
        return tuple(notes), tuple(inputs), False
    return tuple(notes), legacy_inputs(legacy, picks), True


class RunWriter:
    """The `Recorder` of one stored run: each record is committed as it arrives."""

    def __init__(self, engine: Engine, run_id: int) -> None:
        self.engine = engine
        self.run_id = run_id

    @contextmanager
    def closing(self) -> Iterator[RunWriter]:
        """Mark the run running and give it to the block; close it by how the block ends:
        finished, interrupted (Ctrl-C) or failed (any other exception, named in the run's
        note, then raised again). What it had recorded stays in either case."""
        with Session(self.engine) as session:
            row = session.get(RunRow, self.run_id)
            assert row is not None
            row.status = RunStatus.RUNNING.value
            session.commit()
        try:
            yield self
        except KeyboardInterrupt:
            self.fail("interrupted", RunStatus.INTERRUPTED)
            raise
        except Exception as exc:
            self.fail(f"{type(exc).__name__}: {exc}")
            raise
        self.finish()

    def record(self, entry: LogEntry, /) -> None:
        """Write one entry of the run's log, committed at once."""
        self.record_all((entry,))

    def record_all(self, entries: Iterable[LogEntry]) -> None:
        """Write entries in one transaction: all of them, or none."""
        with Session(self.engine) as session:
            for entry in entries:
                self._write(session, entry)
            session.commit()

    def _write(self, session: Session, entry: LogEntry) -> None:
        match entry:
            case KitStart():
                session.add(
                    KitRow(
                        run_id=self.run_id,
                        number=entry.kit,
                        objects=list(entry.objects),
                        start=entry.time,
                    )
                )
            case PlanRecord(schedule=schedule):
                session.add(
                    PlanRow(
                        run_id=self.run_id,
                        kit=entry.kit,
                        number=entry.number,
                        time=entry.time,
                        cause=entry.cause.value,
                        fallback=entry.fallback,
                        status=schedule.status.value,
                        solver=schedule.solver,
                        solve_seconds=schedule.solve_seconds,
                        objective=schedule.objective,
                        makespan=schedule.makespan,
                        instance=entry.instance.model_dump(mode="json"),
                        schedule=schedule.model_dump(mode="json"),
                    )
                )
            case ExecutedPick():
                session.add(
                    PickRow(
                        run_id=self.run_id,
                        kit=entry.kit,
                        object=entry.object,
                        agent=entry.agent.value,
                        start=entry.start,
                        end=entry.end,
                        x=entry.x,
                        strain=entry.strain,
                        nominal_duration=entry.nominal_duration,
                    )
                )
            case KitRecord():
                self._kit_done(session, entry)
            case _:
                session.add(
                    EventRow(
                        run_id=self.run_id,
                        time=entry.time,
                        kit=entry.kit,
                        kind=kind_of(entry),
                        detail=describe(entry),
                        source=source_of(entry).value,
                        data=fields_of(entry),
                    )
                )

    def _kit_done(self, session: Session, kit: KitRecord) -> None:
        metrics = KitMetrics.of(kit)
        row = session.scalars(
            select(KitRow).where(KitRow.run_id == self.run_id, KitRow.number == kit.kit)
        ).one()
        row.end = kit.end
        row.box_change_end = kit.box_change_end
        row.alpha = kit.alpha
        row.t_max = kit.t_max
        row.s_max = kit.s_max
        row.plans = kit.plans
        session.add_all(
            MetricRow(run_id=self.run_id, kit=kit.kit, name=name, value=float(value))
            for name, value in (
                ("duration", metrics.duration),
                *((index, getattr(metrics, index)) for index in INDICES),
            )
        )

    def finish(self, status: RunStatus = RunStatus.FINISHED, note: str = "") -> None:
        """Close the run: its run-level indices from the finished kits, and its status."""
        with Session(self.engine) as session:
            row = session.get(RunRow, self.run_id)
            assert row is not None
            picks = _picks(session, self.run_id, _select(PickRow))
            kit_rows = session.execute(
                _select(KitRow).where(KitRow.run_id == self.run_id, KitRow.end.is_not(None))
            ).mappings()
            kits = [_kit_record(k, picks) for k in kit_rows.all()]
            if kits:
                metrics = RunMetrics.of(kits)
                values = dict(metrics.summary)
                for index in INDICES:
                    spread = metrics.spread(index)
                    values[f"{index}_median"] = spread.median
                    values[f"{index}_q1"] = spread.q1
                    values[f"{index}_q3"] = spread.q3
                session.add_all(
                    MetricRow(run_id=self.run_id, kit=None, name=name, value=value)
                    for name, value in values.items()
                )
            row.status = status.value
            row.note = note
            row.finished_at = _now()
            session.commit()

    def fail(self, note: str, status: RunStatus = RunStatus.FAILED) -> None:
        """Mark the run failed (or interrupted), keeping what it recorded."""
        self.finish(status=status, note=note)


def _picks(session: Session, run_id: int, columns: Select[Any]) -> tuple[ExecutedPick, ...]:
    rows = session.execute(columns.where(PickRow.run_id == run_id).order_by(PickRow.id))
    return tuple(_executed_pick(row) for row in rows.mappings())


def _kit_record(row: RowMapping, picks: Sequence[ExecutedPick]) -> KitRecord:
    assert row["end"] is not None
    start = row["start"]
    return KitRecord(
        kit=row["number"],
        objects=tuple(row["objects"]),
        start=start,
        end=row["end"],
        box_change_end=row["box_change_end"] if row["box_change_end"] is not None else start,
        picks=tuple(p for p in picks if p.kit == row["number"]),
        alpha=row["alpha"] if row["alpha"] is not None else 0.0,
        t_max=row["t_max"] if row["t_max"] is not None else 0.0,
        s_max=row["s_max"] if row["s_max"] is not None else 0.0,
        plans=row["plans"] or 0,
    )


def _executed_pick(row: RowMapping) -> ExecutedPick:
    return ExecutedPick(
        kit=row["kit"],
        object=row["object"],
        agent=Agent(row["agent"]),
        start=row["start"],
        end=row["end"],
        x=row["x"],
        strain=row["strain"],
        nominal_duration=row["nominal_duration"],
    )


def _plan_record(row: RowMapping) -> PlanRecord:
    try:
        instance = parse_instance(row["instance"])
        schedule = parse_schedule(row["schedule"])
    except InputError as exc:
        where = f"run {row['run_id']}, kit {row['kit']}, plan {row['number']}"
        raise StoreError(f"{where}: {exc}") from None
    return PlanRecord(
        kit=row["kit"],
        number=row["number"],
        time=row["time"],
        cause=Cause(row["cause"]),
        instance=instance,
        schedule=schedule,
        fallback=row["fallback"],
    )
