"""The run store's one error, and the database's own errors said in one line."""

from __future__ import annotations

from sqlalchemy.engine import URL, make_url
from sqlalchemy.exc import ArgumentError


class StoreError(RuntimeError):
    """The database cannot be opened or used, or a run is not in it."""


def said(error: BaseException) -> str:
    """What the database said, in one line: its first (the next lines quote the statement
    and its parameters, which are for the log, not for a screen or a one-line error)."""
    text = str(getattr(error, "orig", None) or error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def shown(url: URL | str) -> str:
    """The database's URL as errors and screens show it: without its password."""
    try:
        return make_url(url).render_as_string(hide_password=True)
    except ArgumentError:  # not a URL: nothing to hide
        return str(url)


def no_run(run_id: int, url: URL) -> StoreError:
    """The error for a run that is not in the database at ``url``."""
    return StoreError(f"no run {run_id} in {shown(url)}")
