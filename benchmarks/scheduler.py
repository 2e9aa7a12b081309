"""Scheduler benchmark: solve latency per kit size and backend, large kits, what each
technique buys, warm-started re-plans inside a simulated online run, and, per kit family
(`cokitting.scheduling.generate`): proof times, time limits kept, and the plan's quality
when the time runs out.

Every figure is one complete `solve()` call, end to end: building the problem and the
model, solving, reading the result. Prints Markdown tables with the machine's load (a
figure that depends on the time limit also says how much CPU the solve got) and writes
them into docs/benchmarks.md (not with --quick).

    python benchmarks/scheduler.py                 # everything (some hours)
    python benchmarks/scheduler.py --only latency  # one section
    python benchmarks/scheduler.py --quick         # a smoke run with few instances

The quality figures compare against reference plans cached in
``benchmarks/scheduler_references.json``: each kit's best plan of a long CP-SAT run
(`REFERENCE_SECONDS`, 2 workers, the default options; status ``optimal`` when proven), or a
better plan any later run found. ``--only references`` fills the cache; the other
sections compute what is missing.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import random
import statistics
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

from _tables import published
from cokitting.execution import Mode, SolverPlanner
from cokitting.model import Instance, Schedule, Status
from cokitting.scheduling import build_problem, solve
from cokitting.scheduling.cpsat import CpSatOptions, solve_cpsat
from cokitting.scheduling.deadline import Deadline
from cokitting.scheduling.generate import FAMILIES, Family, family_instance, random_instance
from cokitting.scheduling.problem import TimeGrid
from cokitting.scheduling.solution import to_schedule
from cokitting.simulation.run import cell_for, simulate
from cokitting.station import default_station


@dataclass(frozen=True)
class Timing:
    seconds: list[float]
    proven: int

    @property
    def median_ms(self) -> float:
        return statistics.median(self.seconds) * 1000

    @property
    def p95_ms(self) -> float:
        ordered = sorted(self.seconds)
        return ordered[min(len(ordered) - 1, round(0.95 * (len(ordered) - 1)))] * 1000

    @property
    def max_ms(self) -> float:
        return max(self.seconds) * 1000

    def row(self, *labels: str) -> str:
        cells = [
            *labels,
            f"{self.median_ms:.1f}",
            f"{self.p95_ms:.1f}",
            f"{self.max_ms:.1f}",
            f"{self.proven}/{len(self.seconds)}",
        ]
        return "| " + " | ".join(cells) + " |"


HEADER = "| {} | median [ms] | p95 [ms] | max [ms] | proven optimal |"


def instances(n: int, count: int, seed: int = 0) -> list[Instance]:
    """Random kits like the thesis's: first schedules and re-plans, alpha 0..1, 20 % the
    robot cannot pick (see `cokitting.scheduling.generate`)."""
    rng = random.Random(1000 * n + seed)
    return [random_instance(rng, n) for _ in range(count)]


def timed(run: Callable[[Instance], Schedule], kits: Iterable[Instance]) -> Timing:
    seconds, proven = [], 0
    for instance in kits:
        started = time.perf_counter()
        schedule = run(instance)
        seconds.append(time.perf_counter() - started)
        proven += schedule.status == Status.OPTIMAL
    return Timing(seconds, proven)


def latency(count: int, milp_limit: float, milp_large: int) -> None:
    """Median and p95 of one solve per kit size and backend (issue 2, issue 6)."""
    print("\n### Solve latency, end to end\n")
    print(HEADER.format("objects | backend"))
    print("|---|---|---|---|---|---|")
    medians: dict[tuple[int, str], Timing] = {}
    for n in (3, 6, 9, 12, 20):
        kits = instances(n, count)
        medians[n, "cpsat"] = cpsat = timed(partial(solve, solver="cpsat", time_limit=10), kits)
        print(cpsat.row(str(n), "cpsat"), flush=True)
        milp_kits = kits if n <= 9 else kits[:milp_large]
        limit = milp_limit if n <= 9 else min(milp_limit, 30.0)
        milp = timed(partial(solve, solver="milp", time_limit=limit), milp_kits)
        medians[n, "milp"] = milp
        note = "" if n <= 9 else f" (first {len(milp_kits)} kits, {limit:g} s limit)"
        print(milp.row(str(n), "milp" + note), flush=True)
    ratios = [
        m / c for m, c in zip(medians[9, "milp"].seconds, medians[9, "cpsat"].seconds, strict=True)
    ]
    print(
        f"\nAt 9 objects cpsat is {statistics.median(ratios):.0f}x faster than milp "
        f"(median of the per-kit ratios; smallest ratio {min(ratios):.0f}x)."
    )


def large(count: int, references: References) -> None:
    """40-object kits within 1 s against the best plan of a long run (issue 6)."""
    print(f"\n### 40-object kits within 1 s ({load()})\n")
    print(
        "| kit | alpha | first | 1 s: status | time [ms] | objective | proven gap "
        f"| best known ({references.seconds:g} s, 2 workers) | off best known |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    offs, times, proven_count = [], [], 0
    for k, instance in enumerate(instances(40, count)):
        started = time.perf_counter()
        quick = solve(instance, time_limit=1.0)
        times.append(time.perf_counter() - started)
        assert quick.objective is not None
        references.offer(instance, quick.objective)
        best = references.best(instance)
        status = references.kits[references.key(instance)]["status"]
        off = (quick.objective - best) / best
        gap = (quick.objective - (quick.bound or 0.0)) / quick.objective
        offs.append(off)
        proven_count += quick.status == Status.OPTIMAL
        print(
            f"| {k} | {instance.alpha:g} | {instance.first} | {quick.status} | "
            f"{times[-1] * 1000:.0f} | {quick.objective:.4f} | {gap:.2%} | {best:.4f} "
            f"({status}) | {off:.2%} |",
            flush=True,
        )
    within = sum(off <= 0.02 for off in offs)
    print(
        f"\n{within}/{len(offs)} within 2 % of the best known "
        f"(median {statistics.median(offs):.2%}, worst {max(offs):.2%}); "
        f"{proven_count}/{len(offs)} proven optimal within the second; "
        f"time median {statistics.median(times) * 1000:.0f} ms, max {max(times) * 1000:.0f} ms."
    )


def ablation(count: int) -> None:
    """What each strengthening of the CP-SAT model buys, added one after the other."""
    off = {
        "position_cliques": False,
        "work_bounds": False,
        "lp_search": False,
        "symmetry_breaking": False,
        "heuristic_hint": False,
        "decomposition": False,
        "local_search": False,
        "master_plans": False,
    }
    added = [
        ("pairwise no-overlaps, default search (the issue-2 model)", []),
        ("+ work bounds on the makespan", ["work_bounds"]),
        (
            "+ one no-overlap per rack position (cliques), with their work bounds",
            ["position_cliques"],
        ),
        ("+ LP-guided search", ["lp_search"]),
        ("+ symmetry breaking among identical objects", ["symmetry_breaking"]),
        ("+ the heuristic's plan as a first solution", ["heuristic_hint"]),
        ("+ the assignment master first, from 10 objects", ["decomposition"]),
        ("+ the local search after the first master round, from 10 objects", ["local_search"]),
        ("+ each master assignment's best plan looked for (the default)", ["master_plans"]),
    ]
    steps: list[tuple[str, CpSatOptions, bool]] = []
    for label, switched_on in added:
        off.update(dict.fromkeys(switched_on, True))
        steps.append((label, CpSatOptions(**off), False))
    assert steps[-1][1] == CpSatOptions()
    steps.append(("the default on a 1 ms grid instead of the exact one", CpSatOptions(), True))
    print("\n### What each technique buys (cpsat, 5 s limit)\n")
    print(HEADER.format("objects | model"))
    print("|---|---|---|---|---|---|")
    for n in (9, 20):
        kits = instances(n, count, seed=7)
        for label, options, millisecond_grid in steps:

            def run(
                instance: Instance, options: CpSatOptions = options, fine: bool = millisecond_grid
            ) -> Schedule:
                problem = build_problem(instance)
                if fine:
                    problem = replace(problem, grid=TimeGrid(0.001, exact=True))
                return to_schedule(problem, solve_cpsat(problem, 5.0, options=options))

            print(timed(run, kits).row(str(n), label), flush=True)


def warm_start(kits: int, size: int) -> None:
    """Re-plan latency inside a simulated online run, with and without the previous plan."""
    station = default_station()
    orders = station.random_orders(kits, size, size, seed=3)
    runs = station.kits_for(orders)
    print(
        f"\n### Re-plans inside a simulated online run ({kits} kits of {size} objects, "
        "default station)\n"
    )
    print(HEADER.format("re-plans"))
    print("|---|---|---|---|---|")
    for warm in (False, True):
        planner = TimedPlanner(warm)
        settings = station.settings(Mode.ONLINE)
        simulate(runs, settings, cell_for(station, 3), planner=planner)
        label = "warm-started from the plan replaced" if warm else "cold (heuristic first plan)"
        timing = Timing(planner.seconds, planner.proven)
        print(timing.row(f"{label}, {len(planner.seconds)} re-plans"), flush=True)


class TimedPlanner:
    """The executor's planner, timing its re-plans; ``warm`` passes the previous plan on."""

    def __init__(self, warm: bool) -> None:
        self.warm = warm
        self.seconds: list[float] = []
        self.proven = 0
        self.plan = SolverPlanner("cpsat", 10.0)

    def __call__(self, instance: Instance, hint: Schedule | None) -> Schedule:
        started = time.perf_counter()
        schedule = self.plan(instance, hint if self.warm else None)
        if not instance.first:
            self.seconds.append(time.perf_counter() - started)
            self.proven += schedule.status == Status.OPTIMAL
        return schedule


# ---- kit families: proof times, time limits kept, quality when the time runs out -------

#: The long run that makes a reference plan (2 workers, the default options).
REFERENCE_SECONDS = 30.0
REFERENCES = Path(__file__).with_name("scheduler_references.json")
#: Kit sizes and time limits of the quality targets (issue 10).
ANYTIME = ((20, 0.5), (40, 1.0))


def load() -> str:
    return f"load {os.getloadavg()[0]:.2f}"


def family_kits(family: Family, n: int, count: int) -> list[Instance]:
    """``count`` kits of ``family``, the same on every run."""
    rng = random.Random(f"{family}/{n}")
    return [family_instance(family, rng, n) for _ in range(count)]


class References:
    """The best known plan of each kit, kept in a file (``path``) so that reruns are cheap."""

    def __init__(self, path: Path | None = REFERENCES, seconds: float = REFERENCE_SECONDS) -> None:
        self.path, self.seconds = path, seconds
        self.kits: dict[str, dict[str, object]] = (
            json.loads(path.read_text(encoding="utf-8"))["kits"]
            if path is not None and path.exists()
            else {}
        )

    @staticmethod
    def key(instance: Instance) -> str:
        return hashlib.sha256(instance.to_json().encode()).hexdigest()[:16]

    def best(self, instance: Instance) -> float:
        """The kit's best known objective, made by a long run if there is none yet."""
        key = self.key(instance)
        if key not in self.kits:
            started = time.perf_counter()
            problem = build_problem(instance)
            solution = solve_cpsat(problem, self.seconds, options=CpSatOptions(workers=2))
            schedule = to_schedule(problem, solution)
            assert schedule.objective is not None
            self.kits[key] = {
                "objective": schedule.objective,
                "status": str(schedule.status),
                "bound": schedule.bound,
                "made": f"cpsat, 2 workers, {self.seconds:g} s limit, "
                f"{time.perf_counter() - started:.1f} s, {load()}",
            }
            self.save()
        return float(self.kits[key]["objective"])  # type: ignore[arg-type]

    def offer(self, instance: Instance, objective: float) -> None:
        """Keep a better plan than the reference, found by any run."""
        key = self.key(instance)
        if objective < self.best(instance) - 1e-12:
            self.kits[key] |= {"objective": objective, "status": "best known"}
            self.save()

    def save(self) -> None:
        if self.path is None:
            return
        about = (
            "Best known objective of each benchmark kit (key: sha256 of the instance JSON). "
            f"Made by a {REFERENCE_SECONDS:g} s CP-SAT run with 2 workers (benchmarks/"
            "scheduler.py, References); 'best known' when a later run found better."
        )
        text = json.dumps({"about": about, "kits": self.kits}, indent=1, sort_keys=True)
        self.path.write_text(text + "\n", encoding="utf-8")


@dataclass(frozen=True)
class Run:
    """One timed solve: wall and CPU seconds, status, objective."""

    wall: float
    cpu: float
    status: Status
    objective: float


def timed_solve(
    instance: Instance, limit: float, solver: str = "cpsat", options: CpSatOptions | None = None
) -> Run:
    """`solve` (or CP-SAT with ``options``), timed from its first step to its answer."""
    cpu, started = time.process_time(), time.perf_counter()
    if options is None:
        schedule = solve(instance, solver=solver, time_limit=limit)
    else:
        deadline = Deadline(started + limit)
        problem = build_problem(instance)
        schedule = to_schedule(problem, solve_cpsat(problem, deadline, options=options))
    wall = time.perf_counter() - started
    assert schedule.objective is not None or not schedule.solved
    objective = schedule.objective if schedule.objective is not None else math.inf
    return Run(wall, time.process_time() - cpu, schedule.status, objective)


def quantile(values: list[float], q: float) -> float:
    """The nearest-rank quantile: the smallest value with at least ``q`` of them at or below."""
    ordered = sorted(values)
    return ordered[max(0, math.ceil(q * len(ordered)) - 1)]


def families(count: int, limit: float) -> None:
    """Proof times per family: 20-object kits against the 9-object median (issue 10)."""
    print(f"\n### Proof times per kit family (cpsat, {limit:g} s limit; {load()})\n")
    print(
        "| family | 9 objects: median [ms] | 20 objects: median [ms] | p95 [ms] | max [ms] "
        "| proven | p95 / 9-object median | 20 objects: CPU p95 [ms] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    plain = CpSatOptions(strong_propagation=False)
    for family, label, options in [
        *((family, str(family), None) for family in FAMILIES),
        (Family.PACKING, "packing, without the strong propagation", plain),
    ]:
        small = [timed_solve(k, limit, options=options) for k in family_kits(family, 9, count)]
        big = [timed_solve(k, limit, options=options) for k in family_kits(family, 20, count)]
        base = statistics.median(r.wall for r in small)
        walls = [r.wall for r in big]
        print(
            f"| {label} | {base * 1000:.0f} | {statistics.median(walls) * 1000:.0f} | "
            f"{quantile(walls, 0.95) * 1000:.0f} | {max(walls) * 1000:.0f} | "
            f"{sum(r.status == Status.OPTIMAL for r in big)}/{len(big)} | "
            f"{quantile(walls, 0.95) / base:.0f}x | "
            f"{quantile([r.cpu for r in big], 0.95) * 1000:.0f} |",
            flush=True,
        )
    print(f"\n({load()} at the end)")


def overrun(count: int) -> None:
    """How far past its time limit `solve` returns, per backend, family and size (issue 10)."""
    sizes = {"cpsat": (10, 20, 40, 70, 100, 150, 200), "milp": (10, 20, 40, 100)}
    limits = (0.1, 0.5, 1.0)
    for solver, kit_sizes in sizes.items():
        timed_solve(family_kits(Family.THESIS, 5, 1)[0], 1.0, solver)  # the process warmed up
        print(
            f"\n### Time limits kept: {solver}, time limits {', '.join(map(str, limits))} s, "
            f"{count} kits per family, size and limit ({load()})\n"
        )
        print("| family | " + " | ".join(f"{n} objects: p99 / max [ms]" for n in kit_sizes) + " |")
        print("|---|" + "---|" * len(kit_sizes))
        every: list[float] = []
        for family in FAMILIES:
            cells = []
            for n in kit_sizes:
                overs = [
                    timed_solve(kit, limit, solver).wall - limit
                    for kit in family_kits(family, n, count)
                    for limit in limits
                ]
                every += overs
                cells.append(f"{quantile(overs, 0.99) * 1000:+.0f} / {max(overs) * 1000:+.0f}")
            print(f"| {family} | " + " | ".join(cells) + " |", flush=True)
        print(
            f"\nAll {len(every)} solves: overrun p99 {quantile(every, 0.99) * 1000:+.0f} ms, "
            f"max {max(every) * 1000:+.0f} ms ({load()} at the end)."
        )


def quality(
    kits: list[Instance],
    limit: float,
    references: References,
    options: CpSatOptions | None = None,
) -> tuple[list[float], list[Run]]:
    """Each kit solved within ``limit``: how far off its best known plan, and the run."""
    offs, runs = [], []
    for kit in kits:
        run = timed_solve(kit, limit, options=options)
        references.offer(kit, run.objective)
        best = references.best(kit)
        offs.append((run.objective - best) / best)
        runs.append(run)
    return offs, runs


def anytime(counts: dict[int, int], references: References) -> None:
    """The plan's distance from the best known when the time runs out (issue 10)."""
    for n, limit in ANYTIME:
        print(
            f"\n### Quality at the time limit: {n}-object kits, {limit:g} s, "
            f"{counts[n]} kits per family ({load()})\n"
        )
        print(
            "| family | proven | off the best known: p95 | max | mean | "
            "kits within the target | CPU / wall |"
        )
        print("|---|---|---|---|---|---|---|")
        target = 0.01 if n <= 20 else 0.02
        for family in FAMILIES:
            offs, runs = quality(family_kits(family, n, counts[n]), limit, references)
            print(
                f"| {family} | {sum(r.status == Status.OPTIMAL for r in runs)}/{len(runs)} | "
                f"{quantile(offs, 0.95):.2%} | {max(offs):.2%} | {statistics.mean(offs):.2%} | "
                f"{sum(o <= target for o in offs)}/{len(offs)} | "
                f"{sum(r.cpu for r in runs) / sum(r.wall for r in runs):.2f} |",
                flush=True,
            )
        print(f"\n({load()} at the end; target: within {target:.0%} at p95, 3 % at worst)")


def steps(counts: dict[int, int], references: References) -> None:
    """What each step of the anytime search buys, added one after another (issue 10)."""
    added: list[tuple[str, dict[str, object]]] = [
        ("heuristic, master rounds checking their bound, full search (issue 6)", {}),
        ("+ the local search over the agents' sequences", {"local_search": True}),
        ("+ each master assignment's best plan looked for, capped", {"master_plans": True}),
        (
            "+ each master assignment's decoded plan polished, its bound check capped "
            "(from 30 objects, with a packing order)",
            {"master_polish": True},
        ),
        ("+ a large-neighbourhood search around the best plan", {"neighbourhoods": True}),
        (
            "+ each round's bound checked in time order first, then the assignment's best "
            "plan, and the large-neighbourhood search after the first round (from 30 objects, "
            "with a packing order)",
            {"packing_rounds": True},
        ),
        (
            "+ a plan within 2 % of each round's bound asked for before that (from 30 objects, "
            "with a packing order)",
            {"slack_checks": True},
        ),
        (
            "+ each assignment also planned in time order, the best of up to 100 plans "
            "polished (from 30 to 100 objects, with a packing order; the default)",
            {"time_order_plans": True},
        ),
        ("+ 2 CP-SAT workers (its portfolio and LNS; not the default)", {"workers": 2}),
    ]
    options: dict[str, object] = {
        "local_search": False,
        "master_plans": False,
        "master_polish": False,
        "neighbourhoods": False,
        "packing_rounds": False,
        "slack_checks": False,
        "time_order_plans": False,
    }
    print(f"\n### What each anytime step buys ({load()})\n")
    print("| kits | search | proven | off the best known: p95 | max | mean |")
    print("|---|---|---|---|---|---|")
    for n, limit in ANYTIME:
        kits = [k for f in FAMILIES for k in family_kits(f, n, counts[n])]
        current = dict(options)
        for label, switch in added:
            current.update(switch)
            offs, runs = quality(kits, limit, references, CpSatOptions(**current))  # type: ignore[arg-type]
            proven = sum(r.status == Status.OPTIMAL for r in runs)
            print(
                f"| {n} objects, {limit:g} s, {len(kits)} kits | {label} | {proven}/{len(kits)} | "
                f"{quantile(offs, 0.95):.2%} | {max(offs):.2%} | {statistics.mean(offs):.2%} |",
                flush=True,
            )
    print(f"\n({load()} at the end)")


def unseen_packing(n: int, count: int, seeds: str = "unseen") -> list[Instance]:
    """Kits of the packing family from other seeds than the benchmark's own: ``unseen``
    (the steps up to packing_rounds were not tried on them, slack_checks and the plans in
    time order were made on them), ``fresh`` (the plans in time order were made on them)
    or ``late`` (no step was tried on them)."""
    rng = random.Random(f"{seeds}/{Family.PACKING}/{n}")
    return [family_instance(Family.PACKING, rng, n) for _ in range(count)]


def fresh_packing(n: int, count: int) -> list[Instance]:
    return unseen_packing(n, count, "fresh")


def late_packing(n: int, count: int) -> list[Instance]:
    return unseen_packing(n, count, "late")


def one_chain(n: int, count: int, seeds: str = "chain") -> list[Instance]:
    """Kits the generator does not make: the thesis's kits with half their objects, drawn
    at random, in one packing chain (the generator's packing orders are short); seeds
    ``chain`` (the plans in time order were made on them) or ``latechain`` (not tried)."""
    rng = random.Random(f"{seeds}/{n}")
    kits = []
    for _ in range(count):
        data = random_instance(rng, n, first=rng.random() < 0.5).model_dump(
            mode="json", exclude_none=True
        )
        chain = rng.sample([o["id"] for o in data["objects"]], n // 2)
        after = dict(itertools.pairwise(chain))
        for o in data["objects"]:
            if o["id"] in after:
                o["before"] = [after[o["id"]]]
        kits.append(Instance.model_validate(data))
    return kits


def late_chain(n: int, count: int) -> list[Instance]:
    return one_chain(n, count, "latechain")


def unseen(count: int, references: References) -> None:
    """The anytime quality on kits its steps were not tried on while they were made."""
    print(f"\n### Quality at the time limit on kits the steps were not tried on ({load()})\n")
    print(
        "| kits | objects, limit | proven | off the best known: p95 | max | mean "
        "| kits within the target |"
    )
    print("|---|---|---|---|---|---|---|")
    chain_count = max(2, count * 5 // 8)
    for label, make, kit_count in (
        ("`packing`, other seeds (slack_checks, plans in time order made on them)",
         unseen_packing, count),
        ("`packing`, fresh seeds (plans in time order made on them)", fresh_packing, count),
        ("`packing`, late seeds (no step tried on them)", late_packing, count),
        ("half the objects in one packing chain (plans in time order made on them)",
         one_chain, chain_count),
        ("half the objects in one packing chain, late seeds (no step tried on them)",
         late_chain, chain_count),
    ):  # fmt: skip
        for n, limit in ANYTIME:
            offs, runs = quality(make(n, kit_count), limit, references)
            target = 0.01 if n <= 20 else 0.02
            print(
                f"| {label} | {n}, {limit:g} s | "
                f"{sum(r.status == Status.OPTIMAL for r in runs)}/{len(runs)} | "
                f"{quantile(offs, 0.95):.2%} | {max(offs):.2%} | {statistics.mean(offs):.2%} | "
                f"{sum(o <= target for o in offs)}/{len(offs)} |",
                flush=True,
            )
    kits = unseen_packing(20, count + 4)
    runs = [timed_solve(kit, 10.0) for kit in kits]
    walls = [run.wall for run in runs]
    print(
        f"\nProof times of {len(kits)} 20-object `packing` kits of other seeds (10 s limit): "
        f"median {statistics.median(walls) * 1000:.0f} ms, p95 {quantile(walls, 0.95) * 1000:.0f}"
        f" ms, max {max(walls) * 1000:.0f} ms, "
        f"{sum(run.status == Status.OPTIMAL for run in runs)}/{len(runs)} proven."
    )
    print(f"\n({load()} at the end)")


def fill_references(counts: dict[int, int], references: References) -> None:
    kits = [k for n, _ in ANYTIME for f in FAMILIES for k in family_kits(f, n, counts[n])]
    for k, kit in enumerate(kits):
        references.best(kit)
        print(f"\rreferences: {k + 1}/{len(kits)}", end="", flush=True)
    proven = sum(references.kits[references.key(k)]["status"] == "optimal" for k in kits)
    print(f"\n{proven}/{len(kits)} references proven optimal")


SECTIONS = (
    "latency",
    "large",
    "ablation",
    "warm",
    "families",
    "overrun",
    "anytime",
    "steps",
    "unseen",
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=(*SECTIONS, "references"), action="append")
    parser.add_argument("--quick", action="store_true", help="few instances, a smoke run")
    parser.add_argument("--count", type=int, default=30, help="instances per size")
    parser.add_argument("--milp-limit", type=float, default=120.0)
    args = parser.parse_args()
    count = 3 if args.quick else args.count
    sections = args.only or SECTIONS
    started = time.perf_counter()
    docs = not args.quick
    if "latency" in sections:
        with published("scheduler-sizes", docs):
            latency(count, 5.0 if args.quick else args.milp_limit, 2 if args.quick else 5)
    references = References(None, 5.0) if args.quick else References()
    if "large" in sections:
        with published("scheduler-large", docs):
            large(2 if args.quick else count, references)
    if "ablation" in sections:
        with published("scheduler-ablation", docs):
            ablation(count)
    if "warm" in sections:
        with published("scheduler-warm", docs):
            warm_start(2 if args.quick else 12, 12 if args.quick else 20)
    counts = {20: 2, 40: 1} if args.quick else {20: 20, 40: 8}
    if "references" in sections:
        fill_references(counts, references)
    if "families" in sections:
        with published("scheduler-families", docs):
            families(3 if args.quick else 20, 10.0)
    if "overrun" in sections:
        with published("scheduler-overrun", docs):
            overrun(1 if args.quick else 5)
    if "anytime" in sections:
        with published("scheduler-anytime", docs):
            anytime(counts, references)
    if "steps" in sections:
        with published("scheduler-steps", docs):
            steps({20: 1, 40: 1} if args.quick else {20: 6, 40: 3}, references)
    if "unseen" in sections:
        with published("scheduler-unseen", docs):
            unseen(2 if args.quick else 16, references)
    print(f"\n(benchmark took {time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
