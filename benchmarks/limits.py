"""Bounded work: a kit of the maximum size (`cokitting.bounds.MAX_KIT_OBJECTS`) solved within
its time limit and within a stated memory, by both backends, on kits of the generator's kind
and of kinds it was not designed for; and a kit one object larger refused by name.

Every solve runs in a fresh interpreter, so that its peak memory (the process's maximum
resident set, `resource.getrusage`, which counts the solvers' own C++ memory as well) is its
own. The wall time is the `solve()` call's, end to end (the backend's solver library loaded
before, as a cell or a study loads it once); the ratio is that time over the limit. The
load average is printed with the table.

    python benchmarks/limits.py              # every family, both backends, 0.5 s and 10 s
    python benchmarks/limits.py --quick      # a smoke run: small kits, no publishing
"""

from __future__ import annotations

import argparse
import json
import math
import random
import resource
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

from _tables import markdown_table, published
from cokitting.bounds import MAX_KIT_OBJECTS, MAX_PICK_SECONDS, MAX_STRAIN
from cokitting.model import Instance, InstanceError, KitObject, parse_instance
from cokitting.scheduling import backend, solve
from cokitting.scheduling.generate import Family, family_instance

#: The memory a solve at the maximum size must stay within (peak resident set).
MEMORY_LIMIT_MB = 512
#: The limits: the live cell's per plan, and the default of `cokit schedule`.
TIME_LIMITS = (0.5, 10.0)
SOLVERS = ("cpsat", "milp")
#: How far past its limit a solve may return, seconds: CP-SAT stops within a few tens of ms;
#: the MILP's HiGHS answers its interrupt less promptly (the scheduler's overrun table).
OVERRUN_ALLOWED = {"cpsat": 0.25, "milp": 1.0}


def _objects(
    rng: random.Random, n: int, draw: Callable[[random.Random, int], dict[str, Any]]
) -> tuple[KitObject, ...]:
    return tuple(KitObject(id=str(k), **draw(rng, k)) for k in range(n))


def _instance(objects: tuple[KitObject, ...], alpha: float = 0.8) -> Instance:
    return Instance(objects=objects, alpha=alpha, box_change_time=10.0)


def _long_picks(rng: random.Random, k: int) -> dict[str, Any]:
    """Picks of 10 minutes to the hour the bounds allow, on a 1 ms grid."""
    human = round(rng.uniform(600, MAX_PICK_SECONDS), 3)
    return dict(
        x=round(rng.uniform(0, 1.6), 2),
        human_duration=human,
        robot_duration=min(MAX_PICK_SECONDS, round(human * rng.uniform(0.5, 2), 3)),
        strain=rng.randint(1, 12),
    )


def _one_spot(rng: random.Random, k: int) -> dict[str, Any]:
    """Every object at one place on the rack: no order from the positions."""
    human = round(rng.uniform(3, 8), 1)
    return dict(x=0.8, human_duration=human, robot_duration=round(human * 1.5, 1), strain=5)


def _no_grid(rng: random.Random, k: int) -> dict[str, Any]:
    """Durations of full float precision: no exact time grid."""
    human = rng.uniform(3, 8)
    return dict(
        x=rng.uniform(0, 1.6),
        human_duration=human,
        robot_duration=human * rng.uniform(0.3, 3),
        strain=rng.uniform(0, MAX_STRAIN),
    )


def _fast_robot(rng: random.Random, k: int) -> dict[str, Any]:
    """A robot ten times faster than the worker, every object in its reach, strains at the top."""
    human = round(rng.uniform(3, 8), 1)
    return dict(
        x=round(rng.uniform(0, 1.6), 2),
        human_duration=human,
        robot_duration=round(human / 10, 2),
        strain=MAX_STRAIN,
    )


FAMILIES: dict[str, Callable[[random.Random, int], Instance]] = {
    "generator: thesis": lambda rng, n: family_instance(Family.THESIS, rng, n, first=True),
    "generator: packing order": lambda rng, n: family_instance(Family.PACKING, rng, n),
    "generator: pinned": lambda rng, n: family_instance(Family.PINNED, rng, n),
    "long picks (to 1 h, 1 ms grid)": lambda rng, n: _instance(_objects(rng, n, _long_picks)),
    "one spot on the rack": lambda rng, n: _instance(_objects(rng, n, _one_spot)),
    "no time grid, any strain": lambda rng, n: _instance(_objects(rng, n, _no_grid), 0.3),
    "fast robot, strains 15": lambda rng, n: _instance(_objects(rng, n, _fast_robot), 0.5),
}


def measure(family: str, n: int, solver: str, limit: float) -> dict[str, Any]:
    """One solve in this process (a fresh one): its figures."""
    instance = FAMILIES[family](random.Random(n), n)
    backend(solver)  # its solver library loaded once per process, as in a cell, before timing
    started = time.perf_counter()
    schedule = solve(instance, solver=solver, time_limit=limit)
    wall = time.perf_counter() - started
    peak_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # kB on Linux
    return {
        "wall": wall,
        "status": schedule.status.value,
        "objective": schedule.objective,
        "peak_mb": peak_kb / 1024,
    }


def in_fresh_process(family: str, n: int, solver: str, limit: float) -> dict[str, Any]:
    arguments = ["--one", family, str(n), solver, str(limit)]
    done = subprocess.run(
        [sys.executable, __file__, *arguments], check=True, capture_output=True, text=True
    )
    return json.loads(done.stdout)


def refusal(n: int) -> str:
    """What parsing a kit of ``n`` objects says."""
    data = json.loads(FAMILIES["one spot on the rack"](random.Random(0), 1).to_json())
    data["objects"] = [{**data["objects"][0], "id": str(k)} for k in range(n)]
    try:
        parse_instance(data)
    except InstanceError as exc:
        return str(exc)
    return "accepted"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small kits, no publishing")
    parser.add_argument("--one", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        family, n, solver, limit = args.one
        print(json.dumps(measure(family, int(n), solver, float(limit))))
        return
    n = 20 if args.quick else MAX_KIT_OBJECTS
    rows = []
    worst_overrun = dict.fromkeys(SOLVERS, -math.inf)
    worst_memory = 0.0
    with published("limits", enabled=not args.quick):
        print(f"### A kit of {n} objects (the maximum) within its time limit\n")
        for family in FAMILIES:
            for solver in SOLVERS:
                for limit in TIME_LIMITS:
                    got = in_fresh_process(family, n, solver, limit)
                    ratio = got["wall"] / limit
                    worst_overrun[solver] = max(worst_overrun[solver], got["wall"] - limit)
                    worst_memory = max(worst_memory, got["peak_mb"])
                    objective = "—" if got["objective"] is None else f"{got['objective']:.3f}"
                    wall, peak = f"{got['wall']:.2f}", f"{got['peak_mb']:.0f}"
                    row = [family, solver, f"{limit:g}", wall, f"{ratio:.2f}"]
                    rows.append([*row, got["status"], objective, peak])
        header = ["kit family", "backend", "limit [s]", "wall [s]", "wall / limit", "status",
                  "objective (human alone: 1)", "peak memory [MB]"]  # fmt: skip
        print(markdown_table(header, rows))
        print()
        overruns = ", ".join(
            f"{solver} {1000 * worst_overrun[solver]:+.0f} ms (allowed "
            f"+{1000 * OVERRUN_ALLOWED[solver]:.0f} ms)"
            for solver in SOLVERS
        )
        print(
            f"Worst overrun of the limit: {overruns}; worst peak memory {worst_memory:.0f} MB "
            f"(stated limit {MEMORY_LIMIT_MB} MB)."
        )
        print(f"\nA kit of {n + 1} objects: `{refusal(n + 1)[:120]}`")
    over = [s for s in SOLVERS if worst_overrun[s] > OVERRUN_ALLOWED[s]]
    if over or worst_memory > MEMORY_LIMIT_MB:
        sys.exit(f"over the bounds: {over or 'memory'} ({worst_memory:.0f} MB)")


if __name__ == "__main__":
    main()
