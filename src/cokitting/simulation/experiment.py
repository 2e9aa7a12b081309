"""The experiment of thesis section 5.3, simulated: online against offline against human-only.

Three cycles of random kits (6–9 objects each, as many kits as it takes to pick at least
100 objects per cycle), alpha from the station (0.8 in the thesis). Every variant runs the
same kits with the same simulated worker (the same seed), so that the differences come from
the scheduling alone. Besides the thesis's three, the variant ``online-expected`` re-plans
online with the expected remaining time of the human's pick instead of 0 (chapter 6).

With a database URL, each worker writes its run into the store as it happens, so a run that
fails or is interrupted keeps what it recorded, marked so. A run is written once: a run
that a worker had begun when it died is not begun again elsewhere (it is marked failed).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from cokitting.execution import (
    Fanout,
    HumanRemaining,
    Mode,
    PlanDurations,
    Record,
    RunMetrics,
    change_percent,
)
from cokitting.simulation.cluster import TaskRunner, WorkerLostError, raise_if_stopped, run_all
from cokitting.simulation.defaults import EXPERIMENT_CYCLES, EXPERIMENT_MIN_OBJECTS
from cokitting.simulation.run import SimulationResult, StationRun
from cokitting.station import RandomKits, Station, StrainFunction
from cokitting.store import ExperimentTag, RunConfig, RunKind, RunStatus, RunStore


@dataclass(frozen=True)
class Variant:
    name: str
    mode: Mode
    human_remaining: HumanRemaining = HumanRemaining.ZERO


VARIANTS = (
    Variant("online", Mode.ONLINE, HumanRemaining.ZERO),
    Variant("online-expected", Mode.ONLINE, HumanRemaining.EXPECTED),
    Variant("offline", Mode.OFFLINE),
    Variant("human", Mode.HUMAN),
)
BASELINE = "human"


@dataclass(frozen=True)
class CycleRun:
    """One variant on one cycle, with what a stored run needs to know of its set-up."""

    cycle: int
    variant: str
    seed: int
    config: RunConfig
    run: StationRun
    store: str | None = None  # the database URL the worker writes the run into
    run_id: int | None = None  # the run created (queued) for it there
    kind: RunKind = RunKind.EXPERIMENT
    worker: str = ""  # whose picks the run records
    group: str = ""  # how its label names the cycle (by default "cycle N")

    @property
    def label(self) -> str:
        return f"{self.group or f'cycle {self.cycle}'} {self.variant}"


@dataclass(frozen=True)
class ExperimentRun:
    cycle: int
    variant: str
    seed: int
    config: RunConfig
    result: SimulationResult
    run_id: int | None = None  # in the store, when there is one

    @property
    def outcome(self) -> tuple[object, ...]:
        """What the run found: every index of every kit, and what was picked by whom and
        when (what a study's same answer on any runner means)."""
        return (
            self.cycle,
            self.variant,
            self.result.metrics.kits,
            self.result.end,
            self.result.kits,
        )


class StopPoints:
    """A `Recorder` that records nothing: after each record, a run stops here on Ctrl-C."""

    def record(self, record: Record, /) -> None:
        raise_if_stopped()


def _simulate(task: CycleRun) -> ExperimentRun:
    """One run, on a worker: written to its stored run as it happens, if any."""
    if task.store is None or task.run_id is None:
        result = task.run.run(StopPoints())
        return ExperimentRun(task.cycle, task.variant, task.seed, task.config, result)
    with RunStore(task.store) as store:
        if store.summary(task.run_id).status != RunStatus.QUEUED:
            raise WorkerLostError(
                f"run {task.run_id} ({task.label}) was under way on a worker that died"
            )
        with store.writer(task.run_id).closing() as writer:
            result = task.run.run(Fanout((writer, StopPoints())))
    return ExperimentRun(task.cycle, task.variant, task.seed, task.config, result, task.run_id)


def _queue_runs(
    url: str, station: Station, tasks: list[CycleRun], created: list[int]
) -> list[CycleRun]:
    """Create each task's run in the store, queued, linked to its cycle's human-only run
    (the tasks list the human-only runs first); ``created`` gets their ids as they come."""
    baselines: dict[int, int] = {}
    queued = []
    with RunStore(url) as store:
        for task in tasks:
            writer = store.begin(
                kind=task.kind,
                mode=task.run.settings.mode,
                station=station.name,
                seed=task.seed,
                config=task.config,
                label=task.label,
                baseline_id=baselines.get(task.cycle),
                status=RunStatus.QUEUED,
                worker=task.worker,
            )
            created.append(writer.run_id)
            if task.variant == BASELINE:
                baselines[task.cycle] = writer.run_id
            queued.append(replace(task, store=url, run_id=writer.run_id))
    return queued


def run_cycles(
    station: Station,
    tasks: list[CycleRun],
    *,
    study: str,
    runner: TaskRunner | None = None,
    store: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_run: Callable[[ExperimentRun], None] | None = None,
) -> list[ExperimentRun]:
    """Every task on ``runner`` (default: in this process), the human-only runs first (they
    take no solver time, and are their cycle's baselines); with ``store``, each created
    there first (queued) and written as it happens. If the tasks stop early, the runs under way keep
    what they recorded (interrupted or failed; failed too if their worker process died),
    and the runs never started are removed."""
    tasks = sorted(tasks, key=lambda t: t.variant != BASELINE)
    created: list[int] = []
    try:
        if store is not None:
            tasks = _queue_runs(store, station, tasks, created)
        return run_all(
            _simulate,
            tasks,
            runner=runner,
            progress=progress,
            on_result=(lambda _, run: on_run(run)) if on_run else None,
        )
    except BaseException as exc:
        if store is not None:  # drop the runs never started; a run left running lost its worker
            with RunStore(store) as database:
                database.abandon(created, f"the {study} stopped: {type(exc).__name__} {exc}")
        raise


def cycle_seed(seed: int, cycle: int) -> int:
    """The seed of one cycle: its kits and its simulated worker (the same for every variant)."""
    return int(np.random.SeedSequence([seed, cycle]).generate_state(1)[0])


def cycle_orders(
    station: Station, cycle: int, seed: int, min_objects: int = EXPERIMENT_MIN_OBJECTS
) -> list[tuple[str, ...]]:
    """Random kits for one cycle, as many as it takes to pick at least ``min_objects``."""
    spec = station.kits.random or RandomKits()
    enough = math.ceil(min_objects / spec.min_objects)
    drawn = station.random_orders(
        enough, spec.min_objects, spec.max_objects, cycle_seed(seed, cycle)
    )
    orders: list[tuple[str, ...]] = []
    for order in drawn:
        if sum(len(o) for o in orders) >= min_objects:
            break
        orders.append(order)
    return orders


@dataclass(frozen=True)
class Experiment:
    station: str
    cycles: int
    seed: int
    variants: tuple[Variant, ...]
    runs: tuple[ExperimentRun, ...]

    def results(self, variant: str) -> list[ExperimentRun]:
        return [r for r in self.runs if r.variant == variant]

    def metrics(self, variant: str) -> RunMetrics:
        """The indices over every kit of every cycle of one variant."""
        return RunMetrics.of([k for r in self.results(variant) for k in r.result.kits])

    def overrun(self, variant: str) -> float:
        """How much longer than their first plans said the kits of a variant took, in
        percent of the planned makespans (all kits pooled): what re-planning can win back."""
        kits = [k for r in self.results(variant) for k in r.result.kits]
        firsts = [p for r in self.results(variant) for p in r.result.plans if p.number == 0]
        planned = sum(p.schedule.makespan or 0.0 for p in firsts)
        return change_percent(sum(k.duration for k in kits), planned)

    @property
    def variant_names(self) -> list[str]:
        return [v.name for v in self.variants]


def experiment(
    station: Station,
    *,
    strain: StrainFunction | None = None,
    cycles: int = EXPERIMENT_CYCLES,
    min_objects: int = EXPERIMENT_MIN_OBJECTS,
    seed: int = 0,
    variants: Sequence[Variant] = VARIANTS,
    runner: TaskRunner | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_run: Callable[[ExperimentRun], None] | None = None,
    store: str | None = None,
    durations: PlanDurations | None = None,
) -> Experiment:
    """Run every variant on every cycle, each run a task of ``runner`` (default: in this
    process); ``on_run`` sees each run end, ``progress(done, total)`` counts them.
    ``durations``: what the plans assume (by default the station's); learned durations
    start from nothing at each cycle's start (nominal), and learn from its picks.

    ``store``: a database URL. Each run is created there first (queued, linked to its
    cycle's human-only run), then written as it happens by its worker. If the experiment
    stops early, the runs under way keep what they recorded (interrupted or failed; failed
    too if their worker died), and the runs never started are removed.
    """
    strains = station.strains(strain)
    tasks = []
    for cycle in range(cycles):
        orders = cycle_orders(station, cycle, seed, min_objects)
        worker_seed = cycle_seed(seed, cycle)
        for variant in variants:
            config = RunConfig.of(
                station,
                variant.mode,
                orders=orders,
                seed=worker_seed,
                human_remaining=variant.human_remaining,
                strains=strains,
                durations=station.plan_durations(durations),
            ).model_copy(
                update={"experiment": ExperimentTag(cycle=cycle, variant=variant.name, seed=seed)}
            )
            run = StationRun.of(
                station,
                variant.mode,
                orders=orders,
                seed=worker_seed,
                strain=strain,
                human_remaining=variant.human_remaining,
                durations=durations,
            )
            task = CycleRun(cycle, variant.name, worker_seed, config, run, worker=station.worker.id)
            tasks.append(task)
    runs = run_cycles(
        station,
        tasks,
        study="experiment",
        runner=runner,
        store=store,
        progress=progress,
        on_run=on_run,
    )
    runs.sort(key=lambda r: (r.cycle, [v.name for v in variants].index(r.variant)))
    return Experiment(station.name, cycles, seed, tuple(variants), tuple(runs))
