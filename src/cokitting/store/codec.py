"""A run log entry as the ``events`` table keeps it, and back: source, kind, fields as JSON.

``source`` says whose entry it is (an executor input, an executor note, a cell note) and
``kind`` is its kind's text value; ``data`` holds its fields (all but its time and kit,
which have columns). The classes are found from the unions of `execution` and `runlog`,
so a new kind of note or input needs no change here.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Any, get_args

from pydantic import TypeAdapter, ValidationError

from cokitting.execution import Event, ExecutorNote, InputRecord
from cokitting.store.runlog import CellNote, Note


class EntrySource(StrEnum):
    """Whose entry a row of the ``events`` table is (null in a store of schema 1)."""

    INPUT = "input"  # an event the executor was fed
    EXECUTOR = "executor"  # an executor note
    CELL = "cell"  # a note of the live cell's coordinator


class UnknownEntryError(ValueError):
    """A row of a kind this version does not know, or whose fields do not fit its kind."""


def _kinds(cls: type[Any]) -> tuple[str, ...]:
    """The kind values a class is stored under: its ``kinds``, else its ``kind``."""
    kinds = cls.__dict__.get("kinds") or (cls.__dict__["kind"],)
    return tuple(str(kind) for kind in kinds)


def _table(union: Any) -> dict[str, type[Any]]:
    return {kind: cls for cls in get_args(union) for kind in _kinds(cls)}


_CLASSES: dict[EntrySource, dict[str, type[Any]]] = {
    EntrySource.INPUT: _table(Event),
    EntrySource.EXECUTOR: _table(ExecutorNote),
    EntrySource.CELL: _table(CellNote),
}
_ADAPTERS: dict[type[Any], TypeAdapter[Any]] = {
    cls: TypeAdapter(cls) for table in _CLASSES.values() for cls in table.values()
}


def _adapter(cls: type[Any]) -> TypeAdapter[Any]:
    return _ADAPTERS[cls]


def source_of(entry: InputRecord | Note) -> EntrySource:
    if isinstance(entry, InputRecord):
        return EntrySource.INPUT
    return EntrySource.EXECUTOR if isinstance(entry, ExecutorNote) else EntrySource.CELL


def fields_of(entry: InputRecord | Note) -> dict[str, Any]:
    """The entry's fields as JSON, but for its time and kit."""
    value = entry.event if isinstance(entry, InputRecord) else entry
    data: dict[str, Any] = _adapter(type(value)).dump_python(value, mode="json")
    data.pop("time", None)
    data.pop("kit", None)
    return data


def kind_of(entry: InputRecord | Note) -> str:
    value = entry.event if isinstance(entry, InputRecord) else entry
    return str(value.kind)


def entry_of(
    source: EntrySource, kind: str, time: float, kit: int, data: dict[str, Any]
) -> InputRecord | Note:
    """The entry a row holds; `UnknownEntryError` names what does not fit."""
    cls = _CLASSES[source].get(kind)
    if cls is None:
        raise UnknownEntryError(f"{source.value} entry of kind {kind!r} is unknown to this cokit")
    try:
        if source == EntrySource.INPUT:
            event = _adapter(cls).validate_python({**data, "time": time})
            return InputRecord(kit, event)
        note: Note = _adapter(cls).validate_python({**data, "time": time, "kit": kit})
    except ValidationError as exc:
        raise UnknownEntryError(f"{source.value} entry {kind!r}: {exc}") from None
    return note
