"""The alpha trade-off of thesis 5.2, at reduced size."""

from __future__ import annotations

import pytest

from cokitting.simulation.alpha_study import alpha_study
from cokitting.station import default_station


def test_alpha_study_trades_makespan_for_strain() -> None:
    study = alpha_study(default_station(), kits=4, sizes=(3, 6), alphas=(1.0, 0.5, 0.1), workers=1)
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


@pytest.mark.slow
def test_alpha_study_runs_over_two_processes_with_the_same_result() -> None:
    station = default_station()
    inline, pooled = (
        alpha_study(station, kits=2, sizes=(3,), alphas=(1.0, 0.4), seed=5, workers=w)
        for w in (1, 2)
    )
    assert [(p.kit, p.alpha, p.makespan, p.strain) for p in pooled.points] == [
        (p.kit, p.alpha, p.makespan, p.strain) for p in inline.points
    ]


def test_progress_counts_the_kits_solved() -> None:
    seen: list[tuple[int, int]] = []
    alpha_study(
        default_station(),
        kits=2,
        sizes=(3,),
        alphas=(1.0,),
        workers=1,
        progress=lambda d, t: seen.append((d, t)),
    )
    assert seen == [(0, 2), (1, 2), (2, 2)]
