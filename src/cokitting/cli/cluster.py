"""Where the study commands run their tasks: ``--cluster`` and ``--workers``, made a runner."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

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
