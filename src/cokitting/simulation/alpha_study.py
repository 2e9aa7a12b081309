"""The alpha trade-off of thesis section 5.2: first schedules of random kits, alpha 1 to 0.1.

For each kit size and each of ``kits`` random kits of that size, the kit's first schedule is
solved for every alpha, and compared with the human-only plan (the baseline): its makespan
and total strain (Fig. 5.5), their average percentage improvements (Fig. 5.6). One kit is
also solved alone for the table of its plans per alpha (Table 5.1, Fig. 5.7).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

from cokitting.execution import SolverPlanner, change_percent
from cokitting.model import Instance, KitObject, Schedule
from cokitting.scheduling import human_only_plan
from cokitting.simulation.cluster import TaskRunner, raise_if_stopped, run_all
from cokitting.simulation.defaults import ALPHA_KIT_SIZES, ALPHA_KITS_PER_SIZE
from cokitting.station import Station, StrainFunction

#: alpha from 1.0 down to 0.1 in steps of 0.1, as in the thesis.
ALPHAS = tuple(round(1.0 - 0.1 * k, 1) for k in range(10))
#: The size of the kit of Table 5.1 and Fig. 5.7.
TABLE_KIT_SIZE = 8


@dataclass(frozen=True)
class KitTask:
    """One kit to solve for every alpha (a task, sent to a worker)."""

    size: int
    kit: int
    objects: tuple[KitObject, ...]
    alphas: tuple[float, ...]
    box_change_time: float
    planner: SolverPlanner


@dataclass(frozen=True)
class AlphaPoint:
    """The first schedule of one kit at one alpha, and the kit's human-only baseline."""

    size: int
    kit: int
    alpha: float
    status: str
    makespan: float
    strain: float
    objective: float
    solve_seconds: float
    baseline_makespan: float
    baseline_strain: float

    @property
    def makespan_improvement(self) -> float:
        """Percent of the baseline makespan saved (negative: slower than the human alone)."""
        return -change_percent(self.makespan, self.baseline_makespan)

    @property
    def strain_improvement(self) -> float:
        """Percent of the baseline strain taken off the worker."""
        return -change_percent(self.strain, self.baseline_strain)


@dataclass(frozen=True)
class KitPlans:
    """One kit's baseline and its first schedule for each alpha (Table 5.1, Fig. 5.7)."""

    objects: tuple[KitObject, ...]
    box_change_time: float
    baseline: Schedule
    plans: tuple[tuple[float, Schedule], ...]

    def instance(self, alpha: float) -> Instance:
        return Instance(objects=self.objects, alpha=alpha, box_change_time=self.box_change_time)


def solve_for_alphas(
    objects: tuple[KitObject, ...],
    alphas: Sequence[float],
    box_change_time: float,
    planner: SolverPlanner,
) -> KitPlans:
    """The kit's first schedule at each alpha, each search started from the previous plan."""
    plans: list[tuple[float, Schedule]] = []
    hint: Schedule | None = None
    for alpha in alphas:
        raise_if_stopped()
        instance = Instance(objects=objects, alpha=alpha, box_change_time=box_change_time)
        schedule = planner(instance, hint)
        plans.append((alpha, schedule))
        hint = schedule if schedule.solved else None
    baseline = human_only_plan(
        Instance(objects=objects, alpha=alphas[0], box_change_time=box_change_time)
    )
    return KitPlans(objects, box_change_time, baseline, tuple(plans))


def solve_kit(task: KitTask) -> list[AlphaPoint]:
    """Every alpha of one kit (a worker's unit of work)."""
    kit = solve_for_alphas(task.objects, task.alphas, task.box_change_time, task.planner)
    assert kit.baseline.makespan is not None and kit.baseline.strain is not None
    points = []
    for alpha, schedule in kit.plans:
        if not schedule.solved:
            raise RuntimeError(f"kit {task.kit} of size {task.size}: {schedule.status} at {alpha}")
        assert schedule.makespan is not None and schedule.strain is not None
        assert schedule.objective is not None
        points.append(
            AlphaPoint(
                size=task.size,
                kit=task.kit,
                alpha=alpha,
                status=schedule.status.value,
                makespan=schedule.makespan,
                strain=schedule.strain,
                objective=schedule.objective,
                solve_seconds=schedule.solve_seconds,
                baseline_makespan=kit.baseline.makespan,
                baseline_strain=kit.baseline.strain,
            )
        )
    return points


@dataclass(frozen=True)
class AlphaStudy:
    """Every point of the study, and the one kit tabulated."""

    station: str
    sizes: tuple[int, ...]
    alphas: tuple[float, ...]
    kits: int
    seed: int
    points: tuple[AlphaPoint, ...]
    table_kit: KitPlans

    def of(self, size: int, alpha: float | None = None) -> list[AlphaPoint]:
        return [p for p in self.points if p.size == size and (alpha is None or p.alpha == alpha)]

    def mean_improvements(self, size: int) -> list[tuple[float, float, float]]:
        """``(alpha, makespan %, strain %)``: the average improvements of Fig. 5.6."""
        rows = []
        for alpha in self.alphas:
            points = self.of(size, alpha)
            rows.append(
                (
                    alpha,
                    sum(p.makespan_improvement for p in points) / len(points),
                    sum(p.strain_improvement for p in points) / len(points),
                )
            )
        return rows

    def to_json(self) -> str:
        """The study's data file: every point, with the set-up it was made on."""
        return json.dumps(
            {
                "station": self.station,
                "seed": self.seed,
                "alphas": list(self.alphas),
                "points": [asdict(p) for p in self.points],
            }
        )

    @property
    def solves(self) -> int:
        return len(self.points)

    @property
    def statuses(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for p in self.points:
            counts[p.status] = counts.get(p.status, 0) + 1
        return counts


def alpha_study(
    station: Station,
    *,
    strain: StrainFunction | None = None,
    kits: int = ALPHA_KITS_PER_SIZE,
    sizes: Sequence[int] = ALPHA_KIT_SIZES,
    alphas: Sequence[float] = ALPHAS,
    seed: int = 0,
    runner: TaskRunner | None = None,
    planner: SolverPlanner | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> AlphaStudy:
    """Run the study on ``station``: ``kits`` random kits per size, each kit a task of
    ``runner`` (default: in this process); ``progress(done, total)`` counts the kits solved."""
    planner = planner or SolverPlanner(station.simulation.solver, station.simulation.time_limit)
    objects = station.kit_objects(strain)
    tasks = []
    for size in sizes:
        for k, order in enumerate(station.random_orders(kits, size, size, seed)):
            tasks.append(
                KitTask(
                    size=size,
                    kit=k,
                    objects=tuple(objects[i] for i in order),
                    alphas=tuple(alphas),
                    box_change_time=station.box_change_time,
                    planner=planner,
                )
            )
    results = run_all(solve_kit, tasks, runner=runner, progress=progress)
    table_size = min(TABLE_KIT_SIZE, len(station.objects))
    [table_order] = station.random_orders(1, table_size, table_size, seed)
    table_kit = solve_for_alphas(
        tuple(objects[i] for i in table_order), tuple(alphas), station.box_change_time, planner
    )
    return AlphaStudy(
        station=station.name,
        sizes=tuple(sizes),
        alphas=tuple(alphas),
        kits=kits,
        seed=seed,
        points=tuple(p for points in results for p in points),
        table_kit=table_kit,
    )
