"""Where the study commands run their tasks: ``--cluster`` and ``--workers``, made a runner."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from cokitting.cli.app import fail

if TYPE_CHECKING:
    from cokitting.simulation.cluster import TaskRunner


@contextmanager
def study_runner(
    cluster: str, workers: int | None, *, store: str | None = None
) -> Iterator[TaskRunner]:
    """The runner ``--cluster`` names, open for the block (a local cluster is started, and
    stopped at the end). Bad input fails the command (exit 2, one line): an unknown
    ``--cluster``, a scheduler that does not answer, a SQLite ``store`` with a remote one."""
    from cokitting.cli.console import err
    from cokitting.simulation.cluster import ClusterError, ClusterKind, ClusterSpec, open_runner

    try:
        spec = ClusterSpec.parse(cluster, workers)
        spec.check_store(store)
    except ClusterError as exc:
        fail(str(exc))
    if spec.kind == ClusterKind.LOCAL:
        err.print("starting a local Dask cluster", highlight=False)
    try:
        with open_runner(spec) as runner:
            yield runner
    except ClusterError as exc:
        fail(str(exc))


@contextmanager
def study_stops(url: str | None = None, *, unwritten: Path | None = None) -> Iterator[None]:
    """A study stopped: Ctrl-C or SIGTERM ends it with 130 or 143, a worker that died with 1.
    The store (at ``url``) keeps every run as far as it went, the runs under way marked so;
    a study that records no runs says that nothing was written to ``unwritten``."""
    from cokitting.cli.console import err
    from cokitting.signals import exit_status
    from cokitting.simulation.cluster import WorkerLostError
    from cokitting.store.errors import shown

    place = None if url is None else shown(url)
    try:
        yield
    except KeyboardInterrupt as exc:
        if unwritten is not None:
            kept = f": nothing written to {unwritten}"
        else:
            kept = "" if place is None else f"; {place} keeps every run as far as it went"
        err.print(f"interrupted{kept}")
        raise typer.Exit(exit_status(exc)) from None
    except WorkerLostError as exc:
        if unwritten is not None:
            kept = f": nothing written to {unwritten}"
        else:
            kept = "" if place is None else f"; the runs it was making are marked failed in {place}"
        fail(f"a worker died (killed, or out of memory): {exc}{kept}", status=1)
