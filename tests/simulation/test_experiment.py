"""The experiment of thesis 5.3, at reduced size."""

from __future__ import annotations

from pathlib import Path

import pytest

from cokitting.execution import Distribution, Mode, SolverPlanner, run_violations
from cokitting.model import Agent, Instance, Schedule
from cokitting.simulation.cluster import TaskRunner
from cokitting.simulation.experiment import VARIANTS, Experiment, cycle_orders, experiment
from cokitting.station import Duration, default_station
from cokitting.station.profiles import HumanProfile
from cokitting.store import ExperimentTag, RunStatus, RunStore


def test_cycles_hold_at_least_the_objects_asked_for() -> None:
    station = default_station()
    orders = cycle_orders(station, 0, seed=1, min_objects=100)
    total = sum(len(o) for o in orders)
    assert 100 <= total < 100 + 9
    assert all(6 <= len(o) <= 9 for o in orders)
    assert orders == cycle_orders(station, 0, seed=1, min_objects=100)
    assert orders != cycle_orders(station, 1, seed=1, min_objects=100)


@pytest.mark.slow
def test_experiment_runs_every_variant_on_the_same_kits() -> None:
    seen = []
    result = experiment(default_station(), cycles=2, min_objects=14, on_run=seen.append)
    assert len(result.runs) == len(seen) == 2 * len(VARIANTS)
    for cycle in range(2):
        kits = {
            r.variant: [k.objects for k in r.result.kits] for r in result.runs if r.cycle == cycle
        }
        assert len({tuple(v) for v in kits.values()}) == 1
    for run in result.runs:
        assert run_violations(run.result.kits) == []
        assert run.config.experiment == ExperimentTag(cycle=run.cycle, variant=run.variant, seed=0)
    human = result.metrics("human")
    online = result.metrics("online")
    assert online.productivity > human.productivity
    assert online.strain <= human.strain
    assert all(
        p.agent == Agent.HUMAN
        for r in result.results("human")
        for k in r.result.kits
        for p in k.picks
    )
    assert {r.result.mode for r in result.results("offline")} == {Mode.OFFLINE}


@pytest.mark.slow
def test_experiment_runs_go_into_the_store_linked_to_their_baselines(
    tmp_path: Path, local_runners: dict[int, TaskRunner]
) -> None:
    url = f"sqlite:///{tmp_path / 'runs.db'}"
    result = experiment(
        default_station(), cycles=2, min_objects=14, runner=local_runners[2], store=url
    )
    with RunStore(url) as store:
        stored = {r.id: r for r in store.runs()}
        assert sorted(stored) == sorted(r.run_id for r in result.runs if r.run_id is not None)
        for run in result.runs:
            assert run.run_id is not None
            summary = stored[run.run_id]
            assert (summary.kind, summary.label) == (
                "experiment",
                f"cycle {run.cycle} {run.variant}",
            )
            assert summary.status == RunStatus.FINISHED
            assert list(store.load(run.run_id).kits) == run.result.kits
            [baseline] = [r for r in result.runs if (r.cycle, r.variant) == (run.cycle, "human")]
            expected = None if run.variant == "human" else baseline.run_id
            assert summary.baseline_id == expected


def test_an_interrupted_experiment_keeps_its_runs_as_far_as_they_went(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = 0
    solve = SolverPlanner.__call__

    def interrupted_at_the_fifth_plan(
        self: SolverPlanner, instance: Instance, hint: Schedule | None
    ) -> Schedule:
        nonlocal calls
        calls += 1
        if calls == 5:
            raise KeyboardInterrupt
        return solve(self, instance, hint)

    monkeypatch.setattr(SolverPlanner, "__call__", interrupted_at_the_fifth_plan)
    url = f"sqlite:///{tmp_path / 'runs.db'}"
    with pytest.raises(KeyboardInterrupt):
        experiment(default_station(), cycles=2, min_objects=14, store=url)
    with RunStore(url) as store:
        runs = sorted(store.runs(), key=lambda r: r.id)
        interrupted = store.load(runs[-1].id)
    # the human-only runs come first and plan nothing; the first solver run is cut short
    assert [(r.label, r.status) for r in runs] == [
        ("cycle 0 human", RunStatus.FINISHED),
        ("cycle 1 human", RunStatus.FINISHED),
        ("cycle 0 online", RunStatus.INTERRUPTED),
    ]
    assert runs[-1].baseline_id == runs[0].id
    assert len(interrupted.plans) == 4
    assert interrupted.picks and interrupted.unfinished_kits


def test_with_no_variability_offline_kits_take_what_their_first_plans_said() -> None:
    station = default_station()
    fixed = Duration(distribution=Distribution.FIXED)
    exact = station.model_copy(
        update={
            "simulation": station.simulation.model_copy(
                update={"human": HumanProfile(distribution=Distribution.FIXED), "box_change": fixed}
            )
        }
    )
    variants = [v for v in VARIANTS if v.name in ("offline", "human")]
    result = experiment(exact, cycles=1, min_objects=14, variants=variants)
    assert result.overrun("offline") == pytest.approx(0.0, abs=1e-9)
    assert result.overrun("human") == pytest.approx(0.0, abs=1e-9)
    noisy = experiment(station, cycles=1, min_objects=14, variants=variants)
    assert noisy.overrun("offline") != pytest.approx(0.0, abs=1e-6)


def every_index(result: Experiment) -> list[tuple[object, ...]]:
    return [run.outcome for run in result.runs]


@pytest.mark.slow
def test_the_experiment_gives_the_same_answer_in_process_and_on_one_or_two_workers(
    local_runners: dict[int, TaskRunner],
) -> None:
    station = default_station()
    inline = experiment(station, cycles=2, min_objects=14, seed=4)
    for workers in (1, 2):
        spread = experiment(
            station, cycles=2, min_objects=14, seed=4, runner=local_runners[workers]
        )
        assert every_index(spread) == every_index(inline)
    assert every_index(inline) != every_index(experiment(station, cycles=2, min_objects=14, seed=5))
