"""The worker study at reduced size: its variants, shifts, convergence, JSON and stored runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cokitting.execution import Cause, Mode, PlanDurations
from cokitting.simulation.agents import WorkState
from cokitting.simulation.cluster import TaskRunner
from cokitting.simulation.run import cell_for
from cokitting.simulation.worker_study import (
    VARIANTS,
    profile_station,
    worker_study,
)
from cokitting.station import default_station
from cokitting.store import RunKind, RunStore


def test_a_small_study_runs_every_variant_on_the_same_kits_and_worker(tmp_path: Path) -> None:
    station = default_station()
    url = f"sqlite:///{tmp_path / 'runs.db'}"
    study = worker_study(station, profiles=["typical"], kits=4, seeds=1, store=url)
    assert study.variant_names == [v.name for v in VARIANTS]
    kits = {r.variant: [k.objects for k in r.result.kits] for r in study.runs}
    assert len({tuple(v) for v in kits.values()}) == 1  # the same kits in every variant
    assert len(kits["human"]) == 4
    learned = [r for r in study.runs if r.config.durations == PlanDurations.LEARNED]
    assert {r.variant for r in learned} == {"offline-learned", "online-learned"}

    data = study.to_json()
    assert set(data) == {"variants", "convergence"}
    assert [(v["profile"], v["variant"]) for v in data["variants"]] == [
        ("typical", v.name) for v in VARIANTS
    ]
    assert all(
        set(v) == {"profile", "variant", "productivity", "strain", "cost"} for v in data["variants"]
    )
    assert [c["kit"] for c in data["convergence"]] == [1, 2, 3, 4]
    assert all(set(c) == {"profile", "kit", "duration_error"} for c in data["convergence"])

    # at the first kit the learned plans know nothing: their D^h is the nominal one
    shift = study.shifts[0]
    human = cell_for(shift.station, shift.worker_seed).human
    first = next(
        p
        for r in study.results("typical", "online-learned")
        for p in r.result.plans
        if p.cause == Cause.KIT_START
    )
    objects = first.instance.objects
    nominal = {o.id: o.human_duration for o in station.objects}
    assert [o.human_duration for o in objects] == [nominal[o.id] for o in objects]
    true = [human.mean_pick_duration(o.id, nominal[o.id], WorkState(1)) for o in objects]
    planned = [o.human_duration for o in objects]
    error = float(np.mean(np.abs(np.array(planned) / np.array(true) - 1)))
    assert data["convergence"][0]["duration_error"] == pytest.approx(error)

    with RunStore(url) as store:
        runs = store.runs()
    assert {r.kind for r in runs} == {RunKind.WORKER_STUDY}
    assert {r.worker for r in runs} == {"simulated-typical"}
    human_run = next(r for r in runs if r.mode == Mode.HUMAN)
    assert all(r.baseline_id == human_run.id for r in runs if r.id != human_run.id)
    assert {r.label for r in runs} >= {"typical seed 0 online-learned", "typical seed 0 human"}


def test_a_profile_station_has_that_worker_under_its_own_id() -> None:
    station = profile_station(default_station(), "tiring")
    assert station.simulation.human.profile == "tiring"
    assert station.worker.id == "simulated-tiring"
    assert station.worker.height == default_station().worker.height


def test_an_unknown_profile_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown profile"):
        worker_study(default_station(), profiles=["expert"], kits=2, seeds=1)


@pytest.mark.slow
def test_the_worker_study_gives_the_same_answer_in_process_and_on_one_or_two_workers(
    local_runners: dict[int, TaskRunner],
) -> None:
    station = default_station()
    options = {"profiles": ["novice"], "kits": 3, "seeds": 2, "seed": 7}
    inline = [r.outcome for r in worker_study(station, **options).runs]  # type: ignore[arg-type]
    for workers in (1, 2):
        study = worker_study(station, runner=local_runners[workers], **options)  # type: ignore[arg-type]
        assert [r.outcome for r in study.runs] == inline
