"""A station's simulated run with learned durations: plans learn the worker, picks do not."""

from __future__ import annotations

import numpy as np

from cokitting.execution import Cause, Mode, PlanDurations
from cokitting.model import Agent
from cokitting.simulation.agents import WorkState
from cokitting.simulation.run import StationRun, learned_durations_for
from cokitting.station import Station, default_station
from cokitting.station.profiles import HumanProfile


def slow_worker_station() -> Station:
    station = default_station()
    profile = HumanProfile(profile="nominal", duration_factor=1.4, bias_cv=0.2, cv=0.15)
    simulation = station.simulation.model_copy(update={"human": profile})
    return station.model_copy(update={"simulation": simulation})


def test_learned_plans_start_nominal_and_come_near_the_workers_true_means() -> None:
    station = slow_worker_station()
    orders = station.orders(25, seed=4)
    run = StationRun.of(station, Mode.OFFLINE, orders=orders, seed=4, durations="learned")
    assert run.durations == PlanDurations.LEARNED
    result = run.run()
    nominal = {o.id: o.human_duration for o in station.objects}
    firsts = [p for p in result.plans if p.cause == Cause.KIT_START]
    assert {o.id: o.human_duration for o in firsts[0].instance.objects} == {
        o: nominal[o] for o in orders[0]
    }

    def error(kit: int) -> float:
        objects = firsts[kit].instance.objects
        true = [
            run.cell.human.mean_pick_duration(o.id, nominal[o.id], WorkState(kit + 1))
            for o in objects
        ]
        ratios = [o.human_duration / t for o, t in zip(objects, true, strict=True)]
        return float(np.mean(np.abs(np.array(ratios) - 1)))

    # the robot's objects are seen less often by the worker: they are learned more slowly
    assert error(0) > 0.25
    assert np.mean([error(k) for k in range(15, 25)]) < 0.15
    human = [p for p in result.picks if p.agent == Agent.HUMAN]
    assert all(p.nominal_duration == nominal[p.object] for p in human)


def test_a_run_starts_from_a_copy_of_its_model_every_time() -> None:
    station = slow_worker_station()
    orders = station.orders(3, seed=1)
    model = learned_durations_for(station)
    run = StationRun.of(
        station, Mode.HUMAN, orders=orders, seed=1, durations="learned", learned_from=model
    )
    first, again = run.run(), run.run()
    assert model.empty
    assert [p.end for p in first.picks] == [p.end for p in again.picks]
    assert StationRun.of(station, Mode.HUMAN, orders=orders, seed=1).learned is None
