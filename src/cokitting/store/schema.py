"""The tables of the run store (SQLAlchemy 2 declarative mapping).

One row per run; under it the kits, every plan (with the instance it answered and the
schedule, as the exchange-format JSON), every executed pick, the run's log of inputs and
notes (``events``) and the metrics. Times are seconds on the run's own clock.

The schema has a version (`SCHEMA_VERSION`, kept in ``schema_version``); `migrations`
upgrades an older store. A column added here needs a step there, and must be nullable (or
have a default), so that the rows written before it still read.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, BigInteger, DateTime, Float, ForeignKey, Index, Integer, String, Text
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

#: The version of the tables below; 1 is the schema before it was versioned.
SCHEMA_VERSION = 4


class Base(DeclarativeBase):
    pass


class SchemaVersionRow(Base):
    """One row: the version of the schema the store has."""

    __tablename__ = "schema_version"

    version: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)


class RunRow(Base):
    __tablename__ = "runs"
    __table_args__ = (Index("ix_runs_worker", "worker", "station"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True))
    finished_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    kind: Mapped[str] = mapped_column(String(32))  # simulation, experiment, live, ...
    mode: Mapped[str] = mapped_column(String(16))
    station: Mapped[str] = mapped_column(Text)  # names and ids: any length the input allows
    seed: Mapped[int | None] = mapped_column(BigInteger)  # cycle seeds take 32 bits unsigned
    label: Mapped[str] = mapped_column(Text, default="")
    status: Mapped[str] = mapped_column(String(16))  # running, finished, failed, interrupted
    note: Mapped[str] = mapped_column(Text, default="")
    config: Mapped[dict[str, Any]] = mapped_column(JSON)
    baseline_id: Mapped[int | None] = mapped_column(ForeignKey("runs.id", ondelete="SET NULL"))
    worker: Mapped[str | None] = mapped_column(Text)  # whose picks these are; since schema 3
    lease: Mapped[dict[str, Any] | None] = mapped_column(JSON)  # since schema 4, `lease`


class KitRow(Base):
    __tablename__ = "kits"
    __table_args__ = (Index("ix_kits_run", "run_id", "number", unique=True),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    number: Mapped[int] = mapped_column(Integer)
    objects: Mapped[list[str]] = mapped_column(JSON)
    start: Mapped[float] = mapped_column(Float)
    end: Mapped[float | None] = mapped_column(Float)
    box_change_end: Mapped[float | None] = mapped_column(Float)
    alpha: Mapped[float | None] = mapped_column(Float)
    t_max: Mapped[float | None] = mapped_column(Float)
    s_max: Mapped[float | None] = mapped_column(Float)
    plans: Mapped[int | None] = mapped_column(Integer)


class PlanRow(Base):
    __tablename__ = "plans"
    __table_args__ = (Index("ix_plans_run", "run_id", "kit", "number", unique=True),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    kit: Mapped[int] = mapped_column(Integer)
    number: Mapped[int] = mapped_column(Integer)
    time: Mapped[float] = mapped_column(Float)
    cause: Mapped[str] = mapped_column(String(32))
    fallback: Mapped[bool]
    status: Mapped[str] = mapped_column(String(16))
    solver: Mapped[str] = mapped_column(String(32))
    solve_seconds: Mapped[float] = mapped_column(Float)
    objective: Mapped[float | None] = mapped_column(Float)
    makespan: Mapped[float | None] = mapped_column(Float)
    instance: Mapped[dict[str, Any]] = mapped_column(JSON)
    schedule: Mapped[dict[str, Any]] = mapped_column(JSON)


class PickRow(Base):
    __tablename__ = "picks"
    __table_args__ = (Index("ix_picks_run", "run_id", "kit"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    kit: Mapped[int] = mapped_column(Integer)
    object: Mapped[str] = mapped_column(Text)
    agent: Mapped[str] = mapped_column(String(8))
    start: Mapped[float] = mapped_column(Float)
    end: Mapped[float] = mapped_column(Float)
    x: Mapped[float] = mapped_column(Float)
    strain: Mapped[float] = mapped_column(Float)
    nominal_duration: Mapped[float] = mapped_column(Float)


class EventRow(Base):
    """One entry of a run's log: an input the executor was fed, or a note, in order.

    ``source`` and ``kind`` name its type (`codec.EntrySource`, the kind's text value),
    ``data`` its fields; ``detail`` is its wording, for people, never read back. Rows of
    schema 1 have no source nor data: their kind and detail are read by `legacy`.
    """

    __tablename__ = "events"
    __table_args__ = (Index("ix_events_run", "run_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    time: Mapped[float] = mapped_column(Float)
    kit: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(32))
    detail: Mapped[str] = mapped_column(Text, default="")
    source: Mapped[str | None] = mapped_column(String(16))  # since schema 2
    data: Mapped[dict[str, Any] | None] = mapped_column(JSON)  # since schema 2


class MetricRow(Base):
    """One index value: of a kit (``kit`` set) or of the whole run (``kit`` null)."""

    __tablename__ = "metrics"
    __table_args__ = (Index("ix_metrics_run", "run_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"))
    kit: Mapped[int | None] = mapped_column(Integer)
    name: Mapped[str] = mapped_column(String(32))
    value: Mapped[float] = mapped_column(Float)
