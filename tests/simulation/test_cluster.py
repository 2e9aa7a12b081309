"""Running tasks in this process or on Dask: results in order, progress as they finish,
the same answer whichever runs them."""

from __future__ import annotations

import signal

import pytest

from cokitting.signals import exit_status
from cokitting.simulation.cluster import (
    ClusterError,
    ClusterKind,
    ClusterSpec,
    Interrupted,
    TaskRunner,
    WorkerLostError,
    open_runner,
    raise_if_stopped,
    run_all,
)


def square(n: int) -> int:
    return n * n


def fails_on_two(n: int) -> int:
    if n == 2:
        raise ValueError("two")
    return n


def interrupted_on_two(n: int) -> int:
    if n == 2:
        raise KeyboardInterrupt
    raise_if_stopped()
    return n


def test_in_process_results_in_the_order_of_the_tasks_and_progress_up_to_all() -> None:
    seen: list[tuple[int, int]] = []
    results = run_all(square, [3, 1, 2], progress=lambda done, total: seen.append((done, total)))
    assert results == [9, 1, 4]
    assert seen == [(0, 3), (1, 3), (2, 3), (3, 3)]


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_a_local_cluster_gives_the_results_in_order_and_counts_them(
    local_runners: dict[int, TaskRunner], workers: int
) -> None:
    runner = local_runners[workers]
    seen: list[tuple[int, int]] = []
    ended: list[int] = []
    results = runner.map(
        square,
        list(range(7)),
        progress=lambda done, total: seen.append((done, total)),
        on_result=lambda index, _: ended.append(index),
    )
    assert results == [n * n for n in range(7)]
    assert seen == [(k, 7) for k in range(8)]
    assert sorted(ended) == list(range(7))
    assert runner.workers == workers


def test_a_task_that_raises_stops_the_rest_in_process() -> None:
    ran: list[int] = []

    def record(n: int) -> int:
        ran.append(n)
        return fails_on_two(n)

    with pytest.raises(ValueError, match="two"):
        run_all(record, [1, 2, 3])
    assert ran == [1, 2]


@pytest.mark.slow
def test_a_task_that_raises_on_a_cluster_raises_its_error(
    local_runners: dict[int, TaskRunner],
) -> None:
    with pytest.raises(ValueError, match="two"):
        local_runners[2].map(fails_on_two, [1, 2, 3, 4])
    assert local_runners[2].map(square, [5]) == [25]  # the cluster is still usable


@pytest.mark.slow
def test_a_task_interrupted_on_a_cluster_stops_the_map(
    local_runners: dict[int, TaskRunner],
) -> None:
    with pytest.raises(KeyboardInterrupt):
        local_runners[2].map(interrupted_on_two, [1, 2, 3, 4])


def test_an_interrupt_carries_its_signal_into_the_exit_status() -> None:
    assert exit_status(Interrupted(signal.SIGINT)) == 130
    assert exit_status(Interrupted(signal.SIGTERM)) == 143
    assert exit_status(KeyboardInterrupt()) == 130


@pytest.mark.parametrize(
    ("text", "workers", "expected"),
    [
        ("none", None, ClusterSpec(ClusterKind.NONE)),
        ("local", 2, ClusterSpec(ClusterKind.LOCAL, workers=2)),
        ("tcp://10.0.0.5:8786", None, ClusterSpec(ClusterKind.REMOTE, "tcp://10.0.0.5:8786")),
    ],
)
def test_cluster_specs_are_parsed(text: str, workers: int | None, expected: ClusterSpec) -> None:
    assert ClusterSpec.parse(text, workers) == expected


@pytest.mark.parametrize(
    ("text", "workers", "message"),
    [
        ("everywhere", None, "is not none, local or a scheduler address"),
        ("tcp://", None, "is not none, local or a scheduler address"),
        ("none", 2, "--cluster none runs in this process alone"),
        ("tcp://host:8786", 4, "the workers its operator started"),
        ("local", 0, "at least 1"),
    ],
)
def test_bad_cluster_specs_are_refused_by_name(
    text: str, workers: int | None, message: str
) -> None:
    with pytest.raises(ClusterError, match=message):
        ClusterSpec.parse(text, workers)


def test_a_remote_cluster_needs_a_store_its_workers_can_reach() -> None:
    remote = ClusterSpec.parse("tcp://10.0.0.5:8786")
    with pytest.raises(ClusterError, match="SQLite file on this machine"):
        remote.check_store("sqlite:///cokit-runs.db")
    remote.check_store("postgresql+psycopg://cokit@db/cokit")
    remote.check_store(None)
    ClusterSpec.parse("local").check_store("sqlite:///cokit-runs.db")


@pytest.mark.slow
def test_a_scheduler_that_does_not_answer_is_refused(unused_port: int) -> None:
    with (
        pytest.raises(ClusterError, match=r"no Dask scheduler answers at tcp://127\.0\.0\.1"),
        open_runner(ClusterSpec.parse(f"tcp://127.0.0.1:{unused_port}")),
    ):
        pass


def test_worker_lost_is_a_runtime_error() -> None:
    assert issubclass(WorkerLostError, RuntimeError)
