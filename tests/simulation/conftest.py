"""Dask clusters shared by the simulation tests: starting one takes seconds."""

from __future__ import annotations

import socket
from collections.abc import Iterator
from contextlib import ExitStack

import pytest

from cokitting.simulation.cluster import ClusterKind, ClusterSpec, TaskRunner, open_runner


@pytest.fixture(scope="session")
def local_runners() -> Iterator[dict[int, TaskRunner]]:
    """Local clusters of one and of two worker processes, for the whole session."""
    with ExitStack() as stack:
        yield {
            n: stack.enter_context(open_runner(ClusterSpec(ClusterKind.LOCAL, workers=n)))
            for n in (1, 2)
        }


@pytest.fixture
def unused_port() -> int:
    """A port of this machine nothing listens on."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])
