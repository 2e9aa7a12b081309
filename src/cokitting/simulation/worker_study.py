"""The worker study: what plans that learn the worker buy, for each kind of simulated worker.

For each bundled worker profile (`station.profiles`), shifts of random kits (6-9 objects
each, at least 100 kits) over several seeds, in five variants: ``human`` (the worker alone),
``offline-nominal`` and ``online-nominal`` (plans with the station's ``D^h`` and ``D^r``, as
the thesis's), ``offline-learned`` and ``online-learned`` (plans with durations learned from
the shift's own picks, starting from nothing at the shift's start). Every variant of a
(profile, seed) runs the same kits with the same simulated worker; the kits and the worker's
draws of a seed are the same across profiles too.

The cost ``Δ`` of every variant is computed with the bounds ``T_max``, ``S_max`` of the
kit's first schedule on nominal durations, so that the variants are compared on one scale
(a plan on learned durations of a slower worker has a larger ``T_max``, which would
otherwise make its cost look smaller). The convergence is the mean absolute relative error
of the ``D^h`` that the ``online-learned`` plans used at each kit's start against the
simulated worker's true means then, for the kit's objects, averaged over the seeds.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cokitting.execution import Cause, KitRecord, Mode, PlanDurations, RunMetrics
from cokitting.learning import HOUR
from cokitting.model import Agent, Instance
from cokitting.scheduling import build_problem
from cokitting.simulation.agents import WorkState
from cokitting.simulation.cluster import TaskRunner
from cokitting.simulation.defaults import WORKER_KITS, WORKER_SEEDS
from cokitting.simulation.experiment import (
    BASELINE,
    CycleRun,
    ExperimentRun,
    cycle_seed,
    run_cycles,
)
from cokitting.simulation.run import StationRun, cell_for
from cokitting.station import RandomKits, Station, StrainFunction
from cokitting.station.profiles import HUMAN_PROFILES, HumanProfile
from cokitting.store import ExperimentTag, RunConfig, RunKind

PROFILES = tuple(HUMAN_PROFILES)


@dataclass(frozen=True)
class WorkerVariant:
    name: str
    mode: Mode
    durations: PlanDurations


VARIANTS = (
    WorkerVariant(BASELINE, Mode.HUMAN, PlanDurations.NOMINAL),
    WorkerVariant("offline-nominal", Mode.OFFLINE, PlanDurations.NOMINAL),
    WorkerVariant("online-nominal", Mode.ONLINE, PlanDurations.NOMINAL),
    WorkerVariant("offline-learned", Mode.OFFLINE, PlanDurations.LEARNED),
    WorkerVariant("online-learned", Mode.ONLINE, PlanDurations.LEARNED),
)
#: The variant whose plans' durations the convergence follows.
CONVERGING = "online-learned"


def profile_station(station: Station, profile: str) -> Station:
    """``station`` with the bundled simulated worker ``profile``, whose runs are recorded as
    the worker ``simulated-<profile>`` (so that they never mix with a real worker's picks)."""
    simulation = station.simulation.model_copy(update={"human": HumanProfile(profile=profile)})
    worker = station.worker.model_copy(update={"id": f"simulated-{profile}"})
    return station.model_copy(update={"simulation": simulation, "worker": worker})


def shift_orders(station: Station, kits: int, seed: int) -> list[tuple[str, ...]]:
    """A shift's random kits (the station's sizes, 6-9 objects by default)."""
    spec = station.kits.random or RandomKits()
    return station.random_orders(kits, spec.min_objects, spec.max_objects, seed)


@dataclass(frozen=True)
class Shift:
    """One profile on one seed: the group of runs that share kits and simulated worker."""

    profile: str
    seed: int  # the index of the seed (0, 1, ...)
    worker_seed: int  # the seed of its kits and its simulated worker
    station: Station  # with the profile's worker


@dataclass(frozen=True)
class WorkerStudy:
    station: str
    kits: int
    seed: int
    profiles: tuple[str, ...]
    variants: tuple[WorkerVariant, ...]
    shifts: tuple[Shift, ...]  # by the runs' cycle index
    runs: tuple[ExperimentRun, ...]

    @property
    def variant_names(self) -> list[str]:
        return [v.name for v in self.variants]

    def results(self, profile: str, variant: str) -> list[ExperimentRun]:
        return [
            r for r in self.runs if r.variant == variant and self.shifts[r.cycle].profile == profile
        ]

    def metrics(self, profile: str, variant: str) -> RunMetrics:
        """The indices over every kit of every shift of one profile and variant, ``Δ`` on
        the nominal first schedules' bounds."""
        kits = [
            k
            for r in self.results(profile, variant)
            for k in nominal_bounds(self.shifts[r.cycle].station, r.result.kits)
        ]
        return RunMetrics.of(kits)

    def convergence(self, profile: str) -> list[float]:
        """Kit by kit, the error of the ``online-learned`` plans' ``D^h`` (mean over seeds)."""
        rows = [duration_errors(self.shifts[r.cycle], r) for r in self.results(profile, CONVERGING)]
        return list(np.mean(np.array(rows), axis=0)) if rows else []

    def to_json(self) -> dict[str, Any]:
        """``{"variants": [{profile, variant, productivity, strain, cost}], "convergence":
        [{profile, kit, duration_error}]}``; kits numbered from 1."""
        variants = []
        for profile in self.profiles:
            for name in self.variant_names:
                m = self.metrics(profile, name)
                variants.append(
                    {
                        "profile": profile,
                        "variant": name,
                        "productivity": m.productivity,
                        "strain": m.strain,
                        "cost": m.cost,
                    }
                )
        convergence = [
            {"profile": profile, "kit": kit + 1, "duration_error": float(error)}
            for profile in self.profiles
            for kit, error in enumerate(self.convergence(profile))
        ]
        return {"variants": variants, "convergence": convergence}


def nominal_bounds(station: Station, kits: Sequence[KitRecord]) -> list[KitRecord]:
    """The kits with the bounds ``T_max``, ``S_max`` of their first schedule on the
    station's nominal durations (what a nominal variant recorded anyway)."""
    objects = station.kit_objects()
    bounded = []
    for kit in kits:
        instance = Instance(
            objects=tuple(objects[o] for o in kit.objects),
            alpha=kit.alpha,
            box_change_time=station.box_change_time,
            first=True,
        )
        problem = build_problem(instance)
        bounded.append(replace(kit, t_max=problem.t_max, s_max=problem.s_max))
    return bounded


def duration_errors(shift: Shift, run: ExperimentRun) -> list[float]:
    """Kit by kit, the mean absolute relative error of the ``D^h`` of the kit's first plan
    against the simulated worker's true means at the kit's start."""
    human = cell_for(shift.station, shift.worker_seed).human
    nominal = {o.id: o.human_duration for o in shift.station.objects}
    picks = [p for p in run.result.picks if p.agent == Agent.HUMAN]
    errors = []
    for plan in (p for p in run.result.plans if p.cause == Cause.KIT_START):
        strain = sum(human.strain_of(p.object) for p in picks if p.kit < plan.kit)
        state = WorkState(plan.kit + 1, plan.time / HOUR, strain)
        true = [human.mean_pick_duration(o.id, nominal[o.id], state) for o in plan.instance.objects]
        planned = [o.human_duration for o in plan.instance.objects]
        errors.append(float(np.mean(np.abs(np.array(planned) / np.array(true) - 1))))
    return errors


def worker_study(
    station: Station,
    *,
    strain: StrainFunction | None = None,
    profiles: Sequence[str] = PROFILES,
    kits: int = WORKER_KITS,
    seeds: int = WORKER_SEEDS,
    seed: int = 0,
    variants: Sequence[WorkerVariant] = VARIANTS,
    runner: TaskRunner | None = None,
    progress: Callable[[int, int], None] | None = None,
    on_run: Callable[[ExperimentRun], None] | None = None,
    store: str | None = None,
) -> WorkerStudy:
    """Run every variant on every shift (profile and seed), each run a task of ``runner``
    (default: in this process) in the experiment's fan-out; ``store``: a database URL the
    runs are written into as they happen (kind ``worker-study``, worker ``simulated-<profile>``)."""
    unknown = [p for p in profiles if p not in HUMAN_PROFILES]
    if unknown:
        raise ValueError(f"unknown profile(s) {unknown}; bundled: {', '.join(HUMAN_PROFILES)}")
    strains = station.strains(strain)
    shifts: list[Shift] = []
    tasks: list[CycleRun] = []
    for profile in profiles:
        for index in range(seeds):
            worker_seed = cycle_seed(seed, index)
            shift = Shift(profile, index, worker_seed, profile_station(station, profile))
            orders = shift_orders(station, kits, worker_seed)
            group = len(shifts)
            shifts.append(shift)
            for variant in variants:
                config = RunConfig.of(
                    shift.station,
                    variant.mode,
                    orders=orders,
                    seed=worker_seed,
                    human_remaining=shift.station.simulation.human_remaining,
                    strains=strains,
                    durations=variant.durations,
                ).model_copy(
                    update={
                        "experiment": ExperimentTag(
                            cycle=group, variant=variant.name, seed=seed, profile=profile
                        )
                    }
                )
                run = StationRun.of(
                    shift.station,
                    variant.mode,
                    orders=orders,
                    seed=worker_seed,
                    strain=strain,
                    human_remaining=shift.station.simulation.human_remaining,
                    durations=variant.durations,
                )
                task = CycleRun(
                    group,
                    variant.name,
                    worker_seed,
                    config,
                    run,
                    kind=RunKind.WORKER_STUDY,
                    worker=shift.station.worker.id,
                    group=f"{profile} seed {index}",
                )
                tasks.append(task)
    runs = run_cycles(
        station,
        tasks,
        study="worker study",
        runner=runner,
        store=store,
        progress=progress,
        on_run=on_run,
    )
    names = [v.name for v in variants]
    runs.sort(key=lambda r: (r.cycle, names.index(r.variant)))
    return WorkerStudy(
        station.name, kits, seed, tuple(profiles), tuple(variants), tuple(shifts), tuple(runs)
    )
