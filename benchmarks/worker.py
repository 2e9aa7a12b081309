"""Learned durations: how fast the model fits and updates, and how fast it learns a worker.

Its tables go into docs/benchmarks.md (``--no-publish``: printed only).

* Fitting from 10 000 recorded picks (target <= 50 ms): from the executor's records, from a
  SQLite store (the query and the fit), from columns; the cost of one update (a pick, then
  the durations of a kit's objects for the next plan).
* Re-planning: what learning adds to a plan's time online (target <= 5 %), and the
  planner's own time on learned against nominal durations.
* Convergence: shifts of the simulated worker alone (every object of every kit picked by
  the worker, so every object is seen as often as it is ordered), the model fed each pick
  as it ends, starting empty; at each kit's start, the mean absolute relative error of the
  planning durations of its objects against the simulated worker's true means then (target
  <= 10 % within 30 kits on `typical`). With and without the drift term, on every profile.
* With ``--sweep``: online against offline on nominal plans as one field of the simulated
  worker moves away from `nominal` (what a worker would have to be for the thesis's gap).
* With ``--study``: the worker study at full size (`cokit study worker`), its table.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from _tables import markdown_table, published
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
from cokitting.simulation.cluster import (
    ClusterKind,
    ClusterSpec,
    TaskRunner,
    default_workers,
    open_runner,
)
from cokitting.simulation.experiment import VARIANTS, experiment
from cokitting.simulation.run import StationRun, simulate
from cokitting.simulation.worker_study import worker_study
from cokitting.station import Station, default_station
from cokitting.station.profiles import HUMAN_PROFILES, HumanProfile
from cokitting.store import OpenMode, RunConfig, RunKind, RunStore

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


def stored(picks: list[ExecutedPick], url: str, worker: str, station: str) -> None:
    """The picks as one run of ``worker`` in a store."""
    with RunStore(url) as store:
        writer = store.begin(
            kind=RunKind.SIMULATION,
            mode=Mode.ONLINE,
            station=station,
            config=RunConfig(),
            worker=worker,
        )
        with writer.closing():
            writer.record_all(picks)


def fitting(station: Station) -> None:
    picks = recorded_picks(station, FIT_PICKS, 1)
    humans = [p for p in picks if p.agent == Agent.HUMAN]
    with tempfile.TemporaryDirectory() as folder:
        url = f"sqlite:///{folder}/runs.db"
        stored(picks, url, "anna", station.name)
        with RunStore(url, mode=OpenMode.READ) as store:

            def from_the_store() -> LearnedDurations:
                model = LearnedDurations()
                model.observe_recorded(*store.worker_picks("anna", station.name).columns)
                return model

            from_store = best_ms(from_the_store)
            query = best_ms(lambda: store.worker_picks("anna", station.name))
    from_records = best_ms(lambda: fit(picks))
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
    model = fit(picks)
    kit = list(station.kit_objects().values())[:9]
    updates = []
    for k in range(2000):
        pick = picks[k % len(picks)]
        start = time.perf_counter()
        model.observe(pick)
        for obj in kit:
            model.planning_duration(Agent.HUMAN, obj.id, obj.human_duration, pick.end)
            model.distribution(Agent.HUMAN, obj.id, obj.human_duration, pick.end)
        updates.append(time.perf_counter() - start)
    verdict = "meets" if from_records <= FIT_TARGET_MS else "MISSES"
    print(
        f"Fitting a model from {FIT_PICKS} recorded picks ({len(humans)} the worker's, "
        f"the rest the robot's), best of 7 (target <= {FIT_TARGET_MS:g} ms: {verdict}):\n"
    )
    rows = [
        ("from the executor's records (`fit`)", f"{from_records:.1f}"),
        ("from a SQLite store: the query and the fit", f"{from_store:.1f}"),
        ("of which the query", f"{query:.1f}"),
        ("from columns, the worker's picks only", f"{from_columns:.1f}"),
        ("one pick at a time (`observe`)", f"{one_by_one:.1f}"),
    ]
    print(markdown_table(["how", "ms"], rows))
    print(
        f"\nOne update (a pick learned, then the planning durations and distributions of 9 "
        f"objects): median {statistics.median(updates) * 1e6:.0f} µs, p95 "
        f"{np.percentile(updates, 95) * 1e6:.0f} µs."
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
    print(
        f"The worker alone, {SEEDS} shifts of {KITS} kits per profile, the model fed each "
        "pick as it ends, from nothing: the mean absolute relative error of the planning "
        "durations of each kit's objects against the simulated worker's true means then "
        f"(target: <= 10 % within {CONVERGENCE_KIT} kits on `typical`).\n"
    )
    rows = []
    for profile in HUMAN_PROFILES:
        for drift in (False, True):
            errors = convergence(station, profile, drift).mean(axis=0)
            below = np.flatnonzero(errors <= ERROR_TARGET)
            first = f"{below[0] + 1}" if below.size else "never"
            late = errors[CONVERGENCE_KIT - 1 :]
            first += "" if (late <= ERROR_TARGET).all() else " (not every kit after)"
            cells = [f"{100 * errors[k - 1]:.1f} %" for k in (1, 10, 30, KITS)]
            rows.append((profile, "on" if drift else "off", *cells, first))
    print(
        markdown_table(
            ["profile", "drift", "kit 1", "kit 10", "kit 30", f"kit {KITS}", "first kit <= 10 %"],
            rows,
        )
    )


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
    verdict = "meets" if per_plan / plan <= REPLAN_TARGET else "MISSES"
    print(
        f"Online, the `typical` worker, {REPLAN_KITS} kits (seed 2): the planner's time per "
        "plan, and the time spent learning and estimating (every pick learned, every "
        "object's duration for every plan, every pick's distribution at its start):\n"
    )
    rows = [
        (
            "nominal",
            len(nominal),
            f"{1000 * statistics.mean(nominal):.2f}",
            f"{1000 * statistics.median(nominal):.2f}",
            "—",
        ),
        (
            "learned",
            len(learned_plans),
            f"{1000 * plan:.2f}",
            f"{1000 * statistics.median(learned_plans):.2f}",
            f"{1000 * per_plan:.3f}",
        ),
    ]
    print(
        markdown_table(
            ["durations", "plans", "planner mean [ms]", "median [ms]", "learning per plan [ms]"],
            rows,
        )
    )
    print(
        f"\nLearning adds {100 * per_plan / plan:.1f} % to a plan's time (target <= "
        f"{100 * REPLAN_TARGET:g} %: {verdict})."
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


def sweep(station: Station, runner: TaskRunner) -> None:
    """Online against offline, both on nominal plans (the thesis's comparison), as one field
    of the simulated worker moves away from `nominal` (3 cycles, 42 kits per variant)."""
    variants = [v for v in VARIANTS if v.name in ("online", "offline")]
    print(
        "Online against offline, both on nominal plans (the thesis's comparison; the thesis "
        "measured Λ +19 % and Δ -17 % in the weighted medians), as one field of the simulated "
        "worker moves away from `nominal` (3 cycles, 42 kits per variant; delays of 15 s on "
        "average, with the probability per pick given).\n"
    )
    points: list[tuple[dict[str, object], str]] = [({}, "nominal")]
    for field_name, changes in SWEEP.items():
        for change in changes:
            value = change[field_name]
            shown = value["probability"] if isinstance(value, dict) else value
            points.append((change, f"{field_name} {shown}"))
    rows = []
    for change, label in points:
        profile = HumanProfile.model_validate({"profile": "nominal", **change})
        result = experiment(with_worker(station, profile), variants=variants, runner=runner)
        online, offline = result.metrics("online"), result.metrics("offline")
        medians = [
            change_percent(online.spread(index).median, offline.spread(index).median)
            for index in ("productivity", "cost")
        ]
        rows.append(
            (label, *(f"{m:+.1f} %" for m in medians), f"{result.overrun('offline'):+.1f} %")
        )
    print(
        markdown_table(["worker", "Λ median", "Δ median", "offline kits against their plans"], rows)
    )


def study(station: Station, runner: TaskRunner, workers: int) -> None:
    """The worker study at full size (`cokit study worker`), its table."""
    started = time.perf_counter()
    result = worker_study(station, runner=runner)
    seconds = time.perf_counter() - started
    print(
        f"`cokit study worker`: {len(result.profiles)} profiles × "
        f"{len(result.shifts) // len(result.profiles)} shifts of "
        f"{result.kits} kits × {len(result.variants)} variants, {len(result.runs)} runs on "
        f"{workers} Dask workers in {seconds:.0f} s. Against offline-nominal; Δ on the nominal "
        "bounds; the error of the online-learned plans' D^h after 30 kits.\n"
    )
    rows = []
    for profile in result.profiles:
        base = result.metrics(profile, "offline-nominal")
        errors = result.convergence(profile)
        for name in result.variant_names:
            m = result.metrics(profile, name)
            cells = [profile, name]
            for index in ("productivity", "strain", "cost"):
                change = change_percent(m.mean(index), base.mean(index))
                cells.append(f"{m.mean(index):.4f} ({change:+.1f} %)")
            median = change_percent(m.spread("cost").median, base.spread("cost").median)
            cells.append(f"{median:+.1f} %")
            cells.append(f"{100 * errors[29]:.1f} %" if name == "online-learned" else "")
            rows.append(cells)
    print(
        markdown_table(
            ["profile", "variant", "Λ", "E", "Δ", "Δ median", "D^h error at kit 30"], rows
        )
    )


def main() -> None:
    publish = "--no-publish" not in sys.argv
    station = default_station()
    with published("worker-fit", publish):
        fitting(station)
    with published("worker-replan", publish):
        replanning(station)
    with published("worker-convergence", publish):
        learning(station)
    if "--sweep" not in sys.argv and "--study" not in sys.argv:
        return
    workers = default_workers()
    with open_runner(ClusterSpec(ClusterKind.LOCAL, workers=workers)) as runner:
        if "--sweep" in sys.argv:
            with published("worker-sweep", publish):
                sweep(station, runner)
        if "--study" in sys.argv:
            with published("worker-study", publish):
                study(station, runner, workers)


if __name__ == "__main__":
    main()
