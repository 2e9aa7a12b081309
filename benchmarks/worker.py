"""Learned durations: how fast the model fits and updates, and how fast it learns a worker.

* Fitting from 10 000 recorded picks (target <= 50 ms), from the executor's records and from
  columns (what a store query returns), and the cost of one update (a pick, then the
  durations of a kit's objects for the next plan).
* Convergence: shifts of the simulated worker alone (every object of every kit picked by
  the worker, so every object is seen as often as it is ordered), the model fed each pick
  as it ends, starting empty; at each kit's start, the mean absolute relative error of the
  planning durations of its objects against the simulated worker's true means then (target
  <= 10 % within 30 kits on `typical`). With and without the drift term, on every profile.
* With ``--sweep``: online against offline on nominal plans as one field of the simulated
  worker moves away from `nominal` (what a worker would have to be for the thesis's gap).
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cokitting.execution import (
    ExecutedPick,
    KitStart,
    Lognormal,
    Mode,
    PlanDurations,
    Record,
    change_percent,
)
from cokitting.learning import HOUR, LearnedDurations, Prior, fit
from cokitting.model import Agent, Instance, Schedule
from cokitting.simulation.agents import SimulatedHuman, WorkState
from cokitting.simulation.experiment import VARIANTS, experiment
from cokitting.simulation.parallel import default_workers
from cokitting.simulation.run import StationRun, simulate
from cokitting.station import Station, default_station
from cokitting.station.profiles import HUMAN_PROFILES, HumanProfile

FIT_PICKS = 10_000
FIT_TARGET_MS = 50.0
KITS = 100
SEEDS = 10
CONVERGENCE_KIT = 30
ERROR_TARGET = 0.10


def with_worker(station: Station, profile: HumanProfile) -> Station:
    simulation = station.simulation.model_copy(update={"human": profile})
    return station.model_copy(update={"simulation": simulation})


def recorded_picks(station: Station, count: int, seed: int) -> list[ExecutedPick]:
    """``count`` picks of the `typical` worker and the robot (one in three), back to back."""
    worker = SimulatedHuman(
        HumanProfile(profile="typical"),
        station.simulation.box_change.model(),
        seed,
        station.strains(),
    )
    shift = worker.start_shift()
    objects = station.kit_objects()
    rng = np.random.default_rng(seed)
    ids = list(objects)
    picks, clock = [], 0.0
    for k in range(count):
        obj = objects[ids[int(rng.integers(len(ids)))]]
        robot = obj.robot_can_pick and k % 3 == 0
        if robot:
            assert obj.robot_duration is not None
            nominal, duration = obj.robot_duration, obj.robot_duration * 1.05
        else:
            nominal = obj.human_duration
            duration = shift.pick_duration(k // 8, obj.id, nominal, clock)
        agent = Agent.ROBOT if robot else Agent.HUMAN
        picks.append(
            ExecutedPick(k // 8, obj.id, agent, clock, clock + duration, obj.x, obj.strain, nominal)
        )
        clock += duration
    return picks


def best_ms(run: Callable[[], object], repeat: int = 7) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times) * 1000


def fitting(station: Station) -> None:
    picks = recorded_picks(station, FIT_PICKS, 1)
    from_records = best_ms(lambda: fit(picks))
    humans = [p for p in picks if p.agent == Agent.HUMAN]
    columns = (
        [p.object for p in humans],
        np.array([p.end - p.start for p in humans]),
        np.array([p.nominal_duration for p in humans]),
        np.array([p.start / HOUR for p in humans]),
    )
    from_columns = best_ms(lambda: LearnedDurations().human.observe_columns(*columns))

    def feed_one_by_one() -> None:
        model = LearnedDurations()
        for pick in picks:
            model.observe(pick)

    one_by_one = best_ms(feed_one_by_one, repeat=3)
    verdict = "meets" if from_records <= FIT_TARGET_MS else "misses"
    print(f"fit from {FIT_PICKS} recorded picks ({len(humans)} the worker's):")
    print(f"  from the executor's records {from_records:.1f} ms", end=" ")
    print(f"({verdict} the {FIT_TARGET_MS:g} ms target)")
    print(f"  from columns {from_columns:.1f} ms (the worker's picks only)")
    print(f"  one by one {one_by_one:.1f} ms")
    model = fit(picks)
    kit = [o for o in station.kit_objects().values()][:9]
    updates = []
    for k in range(2000):
        pick = picks[k % len(picks)]
        start = time.perf_counter()
        model.observe(pick)
        for obj in kit:
            model.planning_duration(Agent.HUMAN, obj.id, obj.human_duration, pick.end)
            model.distribution(Agent.HUMAN, obj.id, obj.human_duration, pick.end)
        updates.append(time.perf_counter() - start)
    print(
        f"  one update (a pick, then the planning durations and distributions of 9 objects):"
        f" median {statistics.median(updates) * 1e6:.0f} µs, p95"
        f" {np.percentile(updates, 95) * 1e6:.0f} µs"
    )


@dataclass
class Convergence:
    """A recorder that feeds the model each pick and, at each kit's start, measures the
    planning durations of its objects against the simulated worker's true means."""

    worker: SimulatedHuman
    nominal: dict[str, float]
    model: LearnedDurations
    errors: list[float] = field(default_factory=list)
    strain: float = 0.0

    def record(self, entry: Record, /) -> None:
        if isinstance(entry, KitStart):
            self.kit_started(entry)
        elif isinstance(entry, ExecutedPick):
            self.pick_done(entry)

    def kit_started(self, kit: KitStart) -> None:
        state = WorkState(kit.kit + 1, kit.time / HOUR, self.strain)
        errors = []
        for obj in kit.objects:
            true = self.worker.mean_pick_duration(obj, self.nominal[obj], state)
            planned = self.model.planning_duration(Agent.HUMAN, obj, self.nominal[obj], kit.time)
            errors.append(abs(planned / true - 1))
        self.errors.append(float(np.mean(errors)))

    def pick_done(self, pick: ExecutedPick) -> None:
        self.model.observe(pick)
        if pick.agent == Agent.HUMAN:
            self.strain += self.worker.strain_of(pick.object)


def convergence(station: Station, profile: str, drift: bool) -> np.ndarray:
    """Kit by kit, the error over ``SEEDS`` shifts of ``KITS`` kits (rows: seeds)."""
    worker_station = with_worker(station, HumanProfile(profile=profile))
    nominal = {o.id: o.human_duration for o in station.objects}
    rows = []
    for seed in range(SEEDS):
        orders = station.orders(KITS, seed=seed)
        run = StationRun.of(worker_station, Mode.HUMAN, orders=orders, seed=seed)
        prior = Prior(noise_cv=worker_station.simulation.human.cv, drift=drift)
        recorder = Convergence(run.cell.human, nominal, LearnedDurations(prior))
        run.run(recorder)
        rows.append(recorder.errors)
    return np.array(rows)


def learning(station: Station) -> None:
    print(f"\nconvergence, the worker alone, {SEEDS} shifts of {KITS} kits per profile;")
    print("mean absolute relative error of D^h against the true means of each kit's objects:")
    header = "  profile   drift  kit 1   kit 10  kit 30  kit 100  first kit <= 10 %"
    print(header)
    for profile in HUMAN_PROFILES:
        for drift in (False, True):
            errors = convergence(station, profile, drift).mean(axis=0)
            below = np.flatnonzero(errors <= ERROR_TARGET)
            first = f"{below[0] + 1}" if below.size else "never"
            late = errors[CONVERGENCE_KIT - 1 :]
            first += "" if (late <= ERROR_TARGET).all() else " (not every kit after)"
            cells = "  ".join(f"{100 * errors[k - 1]:5.1f} %" for k in (1, 10, 30, KITS))
            print(f"  {profile:9} {'on ' if drift else 'off'}    {cells}  {first}")


REPLAN_TARGET = 0.05
REPLAN_KITS = 40


@dataclass
class TimedPlanner:
    """The station's planner, timed call by call."""

    planner: Callable[[Instance, Schedule | None], Schedule]
    seconds: list[float] = field(default_factory=list)

    def __call__(self, instance: Instance, hint: Schedule | None) -> Schedule:
        start = time.perf_counter()
        schedule = self.planner(instance, hint)
        self.seconds.append(time.perf_counter() - start)
        return schedule


class TimedLearned(LearnedDurations):
    """Learned durations that add up the time spent learning and estimating."""

    seconds = 0.0

    def observe(self, pick: ExecutedPick) -> bool:
        start = time.perf_counter()
        kept = super().observe(pick)
        self.seconds += time.perf_counter() - start
        return kept

    def planning_duration(self, agent: Agent, object_id: str, nominal: float, t: float) -> float:
        start = time.perf_counter()
        duration = super().planning_duration(agent, object_id, nominal, t)
        self.seconds += time.perf_counter() - start
        return duration

    def distribution(self, agent: Agent, object_id: str, nominal: float, t: float) -> Lognormal:
        start = time.perf_counter()
        distribution = super().distribution(agent, object_id, nominal, t)
        self.seconds += time.perf_counter() - start
        return distribution


def replanning(station: Station) -> None:
    """What learning adds to a re-plan: the time spent learning and estimating against the
    planner's, per plan, online on the `typical` worker (and the planner's own time with
    learned against nominal durations, whose grid is finer)."""
    worker_station = with_worker(station, HumanProfile(profile="typical"))
    orders = station.orders(REPLAN_KITS, seed=2)
    timings = {}
    for durations in PlanDurations:
        run = StationRun.of(worker_station, Mode.ONLINE, orders=orders, seed=2, durations=durations)
        planner = TimedPlanner(run.planner)
        learned = None
        if run.learned is not None:
            learned = TimedLearned(run.learned.human_prior, run.learned.robot_prior)
        simulate(run.kits, run.settings, run.cell, planner, learned=learned)
        timings[durations] = (planner.seconds, 0.0 if learned is None else learned.seconds)
    nominal, _ = timings[PlanDurations.NOMINAL]
    learned_plans, learning = timings[PlanDurations.LEARNED]
    per_plan = learning / len(learned_plans)
    plan = statistics.mean(learned_plans)
    verdict = "meets" if per_plan / plan <= REPLAN_TARGET else "misses"
    print(f"\nre-planning online, `typical` worker, {REPLAN_KITS} kits:")
    print(
        f"  nominal: {len(nominal)} plans, planner mean {1000 * statistics.mean(nominal):.2f} ms"
        f" (median {1000 * statistics.median(nominal):.2f} ms)"
    )
    print(
        f"  learned: {len(learned_plans)} plans, planner mean {1000 * plan:.2f} ms"
        f" (median {1000 * statistics.median(learned_plans):.2f} ms);"
        f" learning and estimating {1000 * per_plan:.3f} ms per plan"
    )
    print(
        f"  learning adds {100 * per_plan / plan:.1f} % to a plan's time ({verdict} the"
        f" {100 * REPLAN_TARGET:g} % target)"
    )


#: One profile field at a time, from `nominal`: how far online gets ahead of offline.
SWEEP: dict[str, tuple[dict[str, object], ...]] = {
    "bias_cv": tuple({"bias_cv": v} for v in (0.2, 0.4, 0.6, 0.8)),
    "duration_factor": tuple({"duration_factor": v} for v in (1.2, 1.5, 2.0, 3.0)),
    "cv": tuple({"cv": v} for v in (0.5, 0.8, 1.2)),
    "delays": tuple(
        {"delays": {"probability": p, "mean": 15.0, "cv": 0.5}} for p in (0.05, 0.1, 0.2)
    ),  # delays of 15 s on average, with these probabilities per pick
}


def sweep(station: Station, workers: int) -> None:
    """Online against offline, both on nominal plans (the thesis's comparison), as one field
    of the simulated worker moves away from `nominal` (3 cycles, 42 kits per variant)."""
    variants = [v for v in VARIANTS if v.name in ("online", "offline")]
    print("\nonline against offline on nominal plans, weighted medians (the thesis: Λ +19 %,")
    print("Δ -17 %), 3 cycles of 42 kits:")
    points: list[tuple[dict[str, object], str]] = [({}, "nominal")]
    for field_name, changes in SWEEP.items():
        for change in changes:
            value = change[field_name]
            shown = value["probability"] if isinstance(value, dict) else value
            points.append((change, f"{field_name} {shown}"))
    for change, label in points:
        profile = HumanProfile.model_validate({"profile": "nominal", **change})
        result = experiment(with_worker(station, profile), variants=variants, workers=workers)
        online, offline = result.metrics("online"), result.metrics("offline")
        medians = {
            index: change_percent(online.spread(index).median, offline.spread(index).median)
            for index in ("productivity", "cost")
        }
        overrun = result.overrun("offline")
        print(
            f"  {label:28} Λ median {medians['productivity']:+5.1f} %"
            f"  Δ median {medians['cost']:+5.1f} %  offline kits vs their plans {overrun:+5.1f} %"
        )


def main() -> None:
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    station = default_station()
    fitting(station)
    replanning(station)
    learning(station)
    if "--sweep" in sys.argv:
        sweep(station, default_workers())
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
