"""The alpha trade-off of thesis 5.2, at reduced size."""

from __future__ import annotations

import pytest

from cokitting.simulation.alpha_study import AlphaStudy, alpha_study
from cokitting.simulation.cluster import TaskRunner
from cokitting.station import default_station


def test_alpha_study_trades_makespan_for_strain() -> None:
    study = alpha_study(default_station(), kits=4, sizes=(3, 6), alphas=(1.0, 0.5, 0.1))
    assert study.solves == 2 * 4 * 3
    assert study.statuses == {"optimal": 24}
    for size in (3, 6):
        rows = study.mean_improvements(size)
        assert [a for a, _, _ in rows] == [1.0, 0.5, 0.1]
        strain_gains = [s for _, _, s in rows]
        assert strain_gains == sorted(strain_gains)  # less weight on time, less strain
        assert all(s >= 0 for s in strain_gains)  # the robot never adds strain
        for point in study.of(size):
            assert point.makespan <= point.baseline_makespan or point.alpha < 1.0
    table = study.table_kit
    assert len(table.objects) == 8
    assert [a for a, _ in table.plans] == [1.0, 0.5, 0.1]
    assert table.baseline.solver == "human-only"


def every_point(study: AlphaStudy) -> list[tuple[object, ...]]:
    """Every point but its solve time, which is the machine's."""
    return [
        (p.size, p.kit, p.alpha, p.status, p.makespan, p.strain, p.objective) for p in study.points
    ]


@pytest.mark.slow
def test_alpha_study_gives_the_same_answer_in_process_and_on_one_or_two_workers(
    local_runners: dict[int, TaskRunner],
) -> None:
    station = default_station()
    inline = alpha_study(station, kits=2, sizes=(3, 5), alphas=(1.0, 0.4), seed=5)
    for workers in (1, 2):
        spread = alpha_study(
            station, kits=2, sizes=(3, 5), alphas=(1.0, 0.4), seed=5, runner=local_runners[workers]
        )
        assert every_point(spread) == every_point(inline)


def test_progress_counts_the_kits_solved() -> None:
    seen: list[tuple[int, int]] = []
    alpha_study(
        default_station(),
        kits=2,
        sizes=(3,),
        alphas=(1.0,),
        progress=lambda d, t: seen.append((d, t)),
    )
    assert seen == [(0, 2), (1, 2), (2, 2)]
