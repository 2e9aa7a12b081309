"""How long the alpha study takes (3 kit sizes x 10 alphas x 100 kits; target <= 60 s on
2 cores) and what it finds, and the experiment of section 5.3, on the bundled default
station; then how online compares with offline as the worker varies more, and what the
`expected` remaining time changes (12 cycles per human cv, about 165 kits per variant).
Writes its tables into docs/benchmarks.md."""

from __future__ import annotations

import statistics
import time

from _tables import markdown_table, published
from cokitting.execution import Cause, KitRecord, change_percent
from cokitting.model import Agent
from cokitting.simulation.alpha_study import AlphaStudy, alpha_study
from cokitting.simulation.cluster import ClusterKind, ClusterSpec, TaskRunner, open_runner
from cokitting.simulation.experiment import VARIANTS, Experiment, experiment
from cokitting.station import Station, default_station

ALPHA_TARGET_SECONDS = 60.0
SENSITIVITY_CYCLES = 12
HUMAN_CVS = (0.25, 0.5, 0.8)


def with_human_cv(station: Station, cv: float) -> Station:
    human = station.simulation.human.model_copy(update={"cv": cv})
    return station.model_copy(
        update={"simulation": station.simulation.model_copy(update={"human": human})}
    )


def robot_blocked(result: Experiment, variant: str) -> tuple[int, int, int]:
    """Robot-triggered re-plans, those of them where an object the robot can pick lies to
    the right of the late human (the robot could work on instead of waiting), all plans."""
    plans = [p for r in result.results(variant) for p in r.result.plans]
    blocked = [p for p in plans if p.cause == Cause.ROBOT_BLOCKED]
    elsewhere = sum(
        any(o.robot_can_pick and o.x > p.instance.human_x for o in p.instance.objects)
        for p in blocked
    )
    return len(blocked), elsewhere, len(plans)


def kits_of(result: Experiment, variant: str) -> list[KitRecord]:
    return [k for r in result.results(variant) for k in r.result.kits]


def sensitivity(station: Station, runner: TaskRunner) -> None:
    variants = [v for v in VARIANTS if v.name != "human"]
    rows = []
    for cv in HUMAN_CVS:
        result = experiment(
            with_human_cv(station, cv),
            cycles=SENSITIVITY_CYCLES,
            variants=variants,
            runner=runner,
        )
        offline = result.metrics("offline")
        row: list[object] = [cv, len(offline.kits), f"{result.overrun('offline'):+.1f} %"]
        for name in ("online", "online-expected"):
            m = result.metrics(name)
            blocked, elsewhere, plans = robot_blocked(result, name)
            median = change_percent(m.spread("cost").median, offline.spread("cost").median)
            row += [
                f"{change_percent(m.productivity, offline.productivity):+.1f} %",
                f"{median:+.1f} %",
                f"{blocked} of {plans} ({elsewhere})",
            ]
        pairs = zip(kits_of(result, "online"), kits_of(result, "online-expected"), strict=True)
        row.append(sum(abs(a.duration - b.duration) > 1e-9 for a, b in pairs))
        rows.append(row)
    print(
        f"{SENSITIVITY_CYCLES} cycles per human cv. Online and online-expected against "
        "offline: Λ and the weighted median of Δ; robot-triggered re-plans of all plans "
        "(in brackets: those with an object the robot can pick right of the late human); the "
        "kits whose duration differs between `zero` and `expected`.\n"
    )
    header = ["human cv", "kits per variant", "offline T̄ vs first plan"]
    for name in ("online", "expected"):
        header += [f"{name}: Λ", f"{name}: Δ median", f"{name}: robot-blocked re-plans"]
    print(markdown_table([*header, "kits that differ"], rows))


def alpha_tables(study: AlphaStudy, seconds: float, workers: int) -> None:
    verdict = "within" if seconds <= ALPHA_TARGET_SECONDS else "OVER"
    statuses = ", ".join(f"{n} {status}" for status, n in sorted(study.statuses.items()))
    print(
        f"{study.solves} first schedules ({len(study.sizes)} sizes x {len(study.alphas)} alphas "
        f"x {study.kits} kits; {statuses}) on {workers} Dask workers in {seconds:.1f} s "
        f"({verdict} the {ALPHA_TARGET_SECONDS:.0f} s target).\n"
    )
    solves = []
    for size in study.sizes:
        solve_ms = sorted(p.solve_seconds * 1000 for p in study.of(size))
        p95 = solve_ms[int(0.95 * len(solve_ms))]
        solves.append(
            (size, f"{statistics.median(solve_ms):.1f}", f"{p95:.1f}", f"{solve_ms[-1]:.1f}")
        )
    print(markdown_table(["objects", "solve median [ms]", "p95 [ms]", "max [ms]"], solves))
    print("\nAverage improvement over the human alone (makespan, strain):\n")
    by_size = {size: study.mean_improvements(size) for size in study.sizes}
    rows = [
        [
            f"{alpha:.1f}",
            *(f"{by_size[n][k][1]:+.1f} %, {by_size[n][k][2]:+.1f} %" for n in study.sizes),
        ]
        for k, alpha in enumerate(study.alphas)
    ]
    print(markdown_table(["alpha", *(f"{n} objects" for n in study.sizes)], rows))
    kit = study.table_kit
    objects = " ".join(o.id for o in kit.objects)
    print(f"\nThe kit of Table 5.1 (objects {objects}):\n")
    plans = [("human alone", kit.baseline)] + [(f"{alpha:.1f}", s) for alpha, s in kit.plans]
    print(
        markdown_table(
            ["alpha", "makespan [s]", "strain", "robot picks"],
            [
                (
                    label,
                    f"{s.makespan:.2f}",
                    f"{s.strain:g}",
                    sum(p.agent == Agent.ROBOT for p in s.picks),
                )
                for label, s in plans
            ],
        )
    )


def experiment_tables(station: Station, runner: TaskRunner) -> None:
    started = time.perf_counter()
    result = experiment(station, runner=runner)
    seconds = time.perf_counter() - started
    workers = runner.workers
    plans = sum(len(r.result.plans) for r in result.runs)
    kits = sum(len(r.result.kits) for r in result.runs)
    print(
        f"{result.cycles} cycles x {len(result.variants)} variants: {len(result.runs)} runs, "
        f"{kits} kits, {plans} plans on {workers} Dask workers in {seconds:.1f} s.\n"
    )
    human = result.metrics("human")
    rows = []
    for name in result.variant_names:
        m = result.metrics(name)

        def vs(value: float, baseline: float, digits: int, own: bool = name == "human") -> str:
            cell = f"{value:.{digits}f}"
            return cell if own else f"{cell} ({change_percent(value, baseline):+.1f} %)"

        rows.append(
            (
                name,
                len(m.kits),
                vs(m.productivity, human.productivity, 4),
                vs(m.strain, human.strain, 3),
                vs(m.cost, human.cost, 4),
                f"{m.spread('cost').median:.4f}",
                f"{result.overrun(name):+.1f} %",
            )
        )
    header = ["variant", "kits", "Λ [objects/s]", "E", "Δ", "Δ weighted median"]
    print(markdown_table([*header, "T̄ vs first plan"], rows))
    offline, online = result.metrics("offline"), result.metrics("online")
    productivity = change_percent(online.productivity, offline.productivity)
    median = change_percent(online.spread("cost").median, offline.spread("cost").median)
    strain = change_percent(online.strain, offline.strain)
    print(
        f"\nOnline against offline: Λ {productivity:+.1f} %, Δ weighted median {median:+.1f} %, "
        f"E {strain:+.1f} %."
    )


def main() -> None:
    station = default_station()
    with open_runner(ClusterSpec(ClusterKind.LOCAL)) as runner:  # every core, as cokit study
        with published("studies-alpha"):
            started = time.perf_counter()
            study = alpha_study(station, runner=runner)
            alpha_tables(study, time.perf_counter() - started, runner.workers)
        with published("studies-experiment"):
            experiment_tables(station, runner)
        with published("studies-sensitivity"):
            sensitivity(station, runner)


if __name__ == "__main__":
    main()
