"""The layout study: which slot of the rack each object should sit in.

A storage-assignment search scored by simulation. A candidate layout puts each object in a
slot that fits its box (`Station.with_layout`: its x and height there, its pick durations
there by the rack's pick times, whether the robot reaches it). A candidate is scored by
running the station's kit orders online (the thesis's re-planning) on the simulated
worker and robot, for several seeds, with the strain of each pick from the worker's
ergonomic function: ``Δ``, ``Λ`` and ``E`` over every kit of every seed, weighted by the
kit durations. ``Δ`` is computed with the bounds ``T_max``, ``S_max`` of each kit's first
schedule *on the station's own layout*, so that every candidate is measured on one scale
(a layout that slows every pick would otherwise raise its own bounds and look no worse).
Every candidate runs the same kits (drawn once, from the station's layout) with the same
simulated worker draws of each seed: the layouts are compared on common random numbers.

The search is a (μ + λ) evolution strategy: a population of layouts, evaluated a batch at a
time on the runner (each layout and seed a task); the best half of everything evaluated so
far are the parents of the next batch, each child a parent with one to three random
feasible moves (two objects swap slots that fit both, or an object moves to a free slot that
fits it). It starts from the station's layout and from the assignment of least *expected*
cost of a pick at each slot (a crude, myopic estimate: each object's share of
the kits times ``α`` its pick time plus ``1 - α`` its strain, each over the rack's mean,
halved for an object the robot can pick there, as if it took half of those picks). It stops
after ``evaluations`` layouts, or at the first batch that would start after
``time_budget`` seconds. Every random choice comes from the seed and every score is the
same on any runner, so the study gives the same answer for a seed and a number of
evaluations on any cluster; a time budget can only stop it earlier (the answer is then that
of the evaluations it made).

The best layout found is scored again, with the station's layout, on as many *other* seeds
(``held-out``): the search picked it for its scores on its own seeds, so those flatter it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from cokitting.execution import KitMetrics, Mode, RunMetrics
from cokitting.simulation.cluster import TaskRunner, run_all
from cokitting.simulation.defaults import LAYOUT_EVALUATIONS, LAYOUT_POPULATION, LAYOUT_SEEDS
from cokitting.simulation.experiment import StopPoints, cycle_seed
from cokitting.simulation.run import StationRun
from cokitting.simulation.worker_study import nominal_bounds
from cokitting.station import Station
from cokitting.station.slots import moved_durations

#: The seeds of the held-out check start here (the search's are 0, 1, ...).
HELD_OUT = 1000

#: A layout: (object id, slot id) in the station's object order.
Layout = tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Score:
    """A layout's indices over every kit of every seed (``Δ`` on the station's bounds)."""

    layout: Layout
    metrics: RunMetrics

    @property
    def cost(self) -> float:
        return self.metrics.cost

    def summary(self) -> dict[str, float]:
        return self.metrics.summary


@dataclass(frozen=True)
class Batch:
    """One batch of the search: how many layouts were evaluated by its end, the costs of
    its own layouts, and the best cost so far."""

    evaluations: int
    costs: tuple[float, ...]
    best: float


@dataclass(frozen=True)
class LayoutStudy:
    station: Station  # as given
    best: Station  # with the best layout found
    baseline: Score  # the station's layout, on the search's seeds
    start: Score  # the expected-cost assignment, on the search's seeds
    found: Score  # the best layout, on the search's seeds
    held_out: tuple[Score, Score]  # the station's and the best layout, on other seeds
    batches: tuple[Batch, ...]
    seeds: int
    kits: int  # per seed
    seed: int
    stopped_by: str  # "evaluations" or "time budget"

    @property
    def evaluations(self) -> int:
        return self.batches[-1].evaluations if self.batches else 0

    @property
    def moved(self) -> list[str]:
        """The objects the best layout puts elsewhere than the station does."""
        before = self.station.layout
        return [o for o, slot in self.best.layout.items() if before[o] != slot]

    def to_json(self) -> dict[str, object]:
        """``{"baseline", "best": {productivity, strain, cost}, "evaluations", "layout":
        [{object, slot, x, height}]}``: the indices on the held-out seeds."""
        baseline, best = self.held_out
        slots = {s.id: s for s in self.best.rack.slots}
        return {
            "baseline": baseline.summary(),
            "best": best.summary(),
            "evaluations": self.evaluations,
            "layout": [
                {
                    "object": obj,
                    "slot": slot,
                    "x": slots[slot].x,
                    "height": slots[slot].height,
                }
                for obj, slot in self.best.layout.items()
            ],
        }


@dataclass(frozen=True)
class _Trial:
    """One layout on one seed: a task of the runner."""

    station: Station  # the station's own layout: the bounds of Δ
    layout: Layout
    seed: int
    orders: tuple[tuple[str, ...], ...]


def _run_trial(trial: _Trial) -> tuple[KitMetrics, ...]:
    """A layout's kits on one seed, online; their indices with the station's bounds."""
    station = trial.station.with_layout(dict(trial.layout))
    run = StationRun.of(station, Mode.ONLINE, orders=trial.orders, seed=trial.seed)
    kits = nominal_bounds(trial.station, run.run(StopPoints()).kits)
    return RunMetrics.of(kits).kits


def expected_costs(
    station: Station, orders: Sequence[tuple[str, ...]]
) -> dict[tuple[str, str], float]:
    """The expected cost of each object at each slot that fits it (module docstring)."""
    strain = station.strain_function()
    share = dict.fromkeys(station.layout, 0.0)
    for order in orders:
        for object_id in order:
            share[object_id] += 1 / len(orders)
    slots = {s.id: s for s in station.rack.slots}
    picks = {}
    for obj in station.objects:
        assert obj.slot is not None
        for slot in station.rack.slots:
            if slot.fits(obj.size):
                human, robot = moved_durations(
                    weight=obj.weight,
                    human_duration=obj.human_duration,
                    robot_duration=obj.robot_duration,
                    robot_can_pick=obj.robot_can_pick,
                    source=slots[obj.slot],
                    target=slot,
                    times=station.rack.pick_times,
                    length=station.rack.length,
                )
                pick_strain = strain(station.worker.height, slot.height, obj.weight)
                picks[obj.id, slot.id] = (human, pick_strain, robot is not None)
    mean_time = float(np.mean([t for t, _, _ in picks.values()]))
    mean_strain = float(np.mean([e for _, e, _ in picks.values()])) or 1.0
    costs = {}
    for (object_id, slot_id), (human, pick_strain, robot_picks) in picks.items():
        cost = station.alpha * human / mean_time + (1 - station.alpha) * pick_strain / mean_strain
        costs[object_id, slot_id] = share[object_id] * (cost / 2 if robot_picks else cost)
    return costs


def expected_assignment(station: Station, orders: Sequence[tuple[str, ...]]) -> Layout:
    """The layout of least expected cost (`expected_costs`): each object in one slot that
    fits it, each slot holding at most one. An assignment problem, solved exactly as a
    minimum-cost flow (OR-Tools, milliseconds), so the same on every machine whatever its
    speed; the station's layout if no assignment exists."""
    from ortools.graph.python import min_cost_flow  # noqa: PLC0415 (seconds to import: when used)

    costs = expected_costs(station, orders)
    objects = list(station.layout)
    slots = [s.id for s in station.rack.slots]
    source, sink = len(objects) + len(slots), len(objects) + len(slots) + 1
    flow = min_cost_flow.SimpleMinCostFlow()
    for i in range(len(objects)):
        flow.add_arc_with_capacity_and_unit_cost(source, i, 1, 0)
    pairs = list(costs)
    arcs = [
        flow.add_arc_with_capacity_and_unit_cost(
            objects.index(obj), len(objects) + slots.index(slot), 1, round(1e6 * costs[obj, slot])
        )
        for obj, slot in pairs
    ]
    for j in range(len(slots)):
        flow.add_arc_with_capacity_and_unit_cost(len(objects) + j, sink, 1, 0)
    flow.set_node_supply(source, len(objects))
    flow.set_node_supply(sink, -len(objects))
    if flow.solve() != flow.OPTIMAL:
        return tuple(station.layout.items())
    placed = {o: s for (o, s), arc in zip(pairs, arcs, strict=True) if flow.flow(arc) == 1}
    return tuple((obj, placed[obj]) for obj in objects)


def neighbour(station: Station, layout: Layout, rng: np.random.Generator) -> Layout:
    """``layout`` with one random feasible move: two objects swap slots that fit both, or
    an object moves to a free slot that fits it (the layout itself if none is possible)."""
    sizes = {o.id: o.size for o in station.objects}
    slots = {s.id: s for s in station.rack.slots}
    where = dict(layout)
    held = {slot: obj for obj, slot in layout}
    free = [s.id for s in station.rack.slots if s.id not in held]
    objects = list(where)
    for _ in range(len(objects)):  # an object that can move at all
        obj = objects[int(rng.integers(len(objects)))]
        here = slots[where[obj]]
        targets = [s for s in free if slots[s].fits(sizes[obj])]
        targets += [
            where[other]
            for other in objects
            if other != obj and slots[where[other]].fits(sizes[obj]) and here.fits(sizes[other])
        ]
        if targets:
            target = targets[int(rng.integers(len(targets)))]
            other = held.get(target)
            where[obj] = target
            if other is not None:
                where[other] = here.id
            return tuple((o, where[o]) for o in objects)
    return layout


def _mutated(station: Station, parent: Layout, rng: np.random.Generator, moves: int) -> Layout:
    child = parent
    for _ in range(moves):
        child = neighbour(station, child, rng)
    return child


def layout_study(
    station: Station,
    *,
    evaluations: int = LAYOUT_EVALUATIONS,
    time_budget: float | None = None,
    seeds: int = LAYOUT_SEEDS,
    kits: int | None = None,
    population: int = LAYOUT_POPULATION,
    seed: int = 0,
    runner: TaskRunner | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> LayoutStudy:
    """Search the station's layouts (module docstring): at most ``evaluations`` layouts
    (the station's and the expected-cost assignment among them), each on ``seeds`` seeds
    of ``kits`` kits (default: the station's), a batch of ``population`` at a time on
    ``runner`` (default: in this process). ``progress(done, total)`` counts the layouts,
    and the held-out check as two more."""
    if not station.rack.slots:
        raise ValueError("the station lists no slots (rack.slots): there is no layout to search")
    if evaluations < 2:
        raise ValueError(
            f"evaluations: at least 2 (the station's layout and one other), got {evaluations}"
        )
    if population < 2:
        raise ValueError(f"population: at least 2, got {population}")
    started = time.monotonic()
    rng = np.random.default_rng([seed, len(station.objects)])
    trial_seeds = [cycle_seed(seed, k) for k in range(seeds)]
    held_out_seeds = [HELD_OUT + k for k in range(seeds)]
    orders = {s: tuple(station.orders(kits, seed=s)) for s in trial_seeds + held_out_seeds}
    all_orders = [order for s in trial_seeds for order in orders[s]]
    baseline_layout = tuple(station.layout.items())
    start_layout = expected_assignment(station, all_orders)

    scores: dict[Layout, Score] = {}
    batches: list[Batch] = []

    def evaluate(
        layouts: Sequence[Layout], on_seeds: Sequence[int], done_before: int
    ) -> list[Score]:
        trials = [_Trial(station, layout, s, orders[s]) for layout in layouts for s in on_seeds]

        def counted(done: int, _total: int) -> None:
            if progress is not None:
                progress(done_before + done // len(on_seeds), evaluations + 2)

        results = run_all(_run_trial, trials, runner=runner, progress=counted)
        per_layout = len(on_seeds)
        return [
            Score(
                layout,
                RunMetrics(
                    tuple(k for r in results[i * per_layout : (i + 1) * per_layout] for k in r)
                ),
            )
            for i, layout in enumerate(layouts)
        ]

    def ranked() -> list[Score]:
        return sorted(scores.values(), key=lambda sc: (sc.cost, sc.layout))

    pending = list(dict.fromkeys([baseline_layout, start_layout]))
    stopped_by = "evaluations"
    while len(scores) < evaluations:
        if batches and time_budget is not None and time.monotonic() - started >= time_budget:
            stopped_by = "time budget"
            break
        parents = ranked()[: max(1, population // 2)]
        attempts = 0
        while len(pending) < population and attempts < 20 * population:
            attempts += 1
            parent = parents[int(rng.integers(len(parents)))].layout if parents else start_layout
            child = _mutated(station, parent, rng, int(rng.integers(1, 4)))
            if child not in scores and child not in pending:
                pending.append(child)
        batch = pending[: evaluations - len(scores)]
        pending = []
        if not batch:
            break  # every neighbour of the best was evaluated
        for score in evaluate(batch, trial_seeds, len(scores)):
            scores[score.layout] = score
        batches.append(
            Batch(len(scores), tuple(scores[layout].cost for layout in batch), ranked()[0].cost)
        )
    found = ranked()[0]
    checked = evaluate([baseline_layout, found.layout], held_out_seeds, evaluations)
    return LayoutStudy(
        station=station,
        best=station.with_layout(dict(found.layout)),
        baseline=scores[baseline_layout],
        start=scores.get(start_layout, scores[baseline_layout]),
        found=found,
        held_out=(checked[0], checked[1]),
        batches=tuple(batches),
        seeds=seeds,
        kits=len(orders[trial_seeds[0]]),
        seed=seed,
        stopped_by=stopped_by,
    )
