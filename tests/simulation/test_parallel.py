"""Running tasks over processes: results in order, progress as they finish."""

from __future__ import annotations

import pytest

from cokitting.simulation.parallel import run_all


def square(n: int) -> int:
    return n * n


@pytest.mark.parametrize("workers", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_results_in_the_order_of_the_tasks_and_progress_up_to_all(workers: int) -> None:
    seen: list[tuple[int, int]] = []
    results = run_all(
        square, [3, 1, 2], workers=workers, progress=lambda done, total: seen.append((done, total))
    )
    assert results == [9, 1, 4]
    assert seen == [(0, 3), (1, 3), (2, 3), (3, 3)]


def test_no_workers_is_refused() -> None:
    with pytest.raises(ValueError, match="at least 1"):
        run_all(square, [1], workers=0)
