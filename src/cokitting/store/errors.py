"""The run store's one error, and the database's own errors said in one line."""

from __future__ import annotations


class StoreError(RuntimeError):
    """The database cannot be opened or used, or a run is not in it."""


def said(error: BaseException) -> str:
    """What the database said, in one line: its first (the next lines quote the statement
    and its parameters, which are for the log, not for a screen or a one-line error)."""
    text = str(getattr(error, "orig", None) or error).strip()
    return text.splitlines()[0] if text else type(error).__name__
