"""The studies on Dask: the overhead of the Dask runner on one machine, and what the layout
study finds per evaluation budget.

1. The experiment study (`cokit study experiment`, 3 cycles x 4 variants) in this process
   (``--cluster none``) against a local Dask cluster of 1 and of 2 workers, side by side in
   one run: the cluster's start-up counted apart, the runs alternated (in process, 1, 2,
   then the other way round) ``--repeats`` times, medians compared. Target: 1 Dask worker
   within 10 % of the in-process runner. Every measurement must give the same indices.
2. The layout study on the bundled station (2 Dask workers): the improvement of the best
   layout over the station's own, on the held-out seeds, for several evaluation budgets.

Writes its tables into docs/benchmarks.md (blocks cluster-overhead and layout-budget).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable

from _tables import markdown_table, published
from cokitting.execution import change_percent
from cokitting.simulation.cluster import ClusterKind, ClusterSpec, TaskRunner, open_runner
from cokitting.simulation.experiment import Experiment, experiment
from cokitting.simulation.layout_study import layout_study
from cokitting.station import Station, default_station

TARGET_PERCENT = 10.0
RUNNERS = {
    "in process": ClusterSpec(ClusterKind.NONE),
    "Dask, 1 worker": ClusterSpec(ClusterKind.LOCAL, workers=1),
    "Dask, 2 workers": ClusterSpec(ClusterKind.LOCAL, workers=2),
}


def _timed(
    spec: ClusterSpec, study: Callable[[TaskRunner], Experiment]
) -> tuple[float, float, list[object]]:
    """(seconds of the study, seconds to start the runner, every run's outcome)."""
    started = time.perf_counter()
    with open_runner(spec) as runner:
        up = time.perf_counter()
        result = study(runner)
        seconds = time.perf_counter() - up
    return seconds, up - started, [run.outcome for run in result.runs]


def overhead(station: Station, repeats: int, cycles: int) -> None:
    loads = [os.getloadavg()[0]]
    seconds: dict[str, list[float]] = {name: [] for name in RUNNERS}
    starts: dict[str, list[float]] = {name: [] for name in RUNNERS}
    outcomes: dict[str, list[list[object]]] = {name: [] for name in RUNNERS}
    for repeat in range(repeats):
        order = list(RUNNERS) if repeat % 2 == 0 else list(reversed(RUNNERS))
        for name in order:
            took, up, outcome = _timed(
                RUNNERS[name], lambda runner: experiment(station, cycles=cycles, runner=runner)
            )
            seconds[name].append(took)
            starts[name].append(up)
            outcomes[name].append(outcome)
            loads.append(os.getloadavg()[0])
            print(f"{name}: {took:.1f} s (+ {up:.1f} s to start)", file=sys.stderr)
    reference = outcomes["in process"][0]
    same = all(o == reference for runs in outcomes.values() for o in runs)
    base = statistics.median(seconds["in process"])
    rows = []
    for name in RUNNERS:
        took, up = statistics.median(seconds[name]), statistics.median(starts[name])
        ratio = took / base
        rows.append(
            (name, f"{took:.1f}", f"{up:.1f}", f"{ratio:.2f}", f"{100 * (ratio - 1):+.1f} %",
             f"{100 * ((took + up) / base - 1):+.1f} %")
        )  # fmt: skip
    one = statistics.median(seconds["Dask, 1 worker"]) / base - 1
    verdict = "within" if 100 * one <= TARGET_PERCENT else "OVER"
    print(
        f"The experiment study ({cycles} cycles x 4 variants, {len(reference)} runs) on each "
        f"runner in one process, median of {repeats} alternated repeat(s); load average "
        f"(1 min) {min(loads):.1f} to {max(loads):.1f} during the runs (other work on the "
        f"machine), {os.cpu_count()} cores. Same indices of every kit of every run on every "
        f"runner: {'yes' if same else 'NO'}. 1 Dask worker against in process: "
        f"{100 * one:+.1f} % ({verdict} the {TARGET_PERCENT:.0f} % target).\n"
    )
    print(
        markdown_table(
            [
                "runner",
                "study [s]",
                "cluster start [s]",
                "vs in process",
                "overhead",
                "with the start",
            ],
            rows,
        )
    )


def budgets(station: Station, evaluations: list[int], seeds: int, kits: int) -> None:
    loads = [os.getloadavg()[0]]
    rows = []
    start = 0.0
    with open_runner(ClusterSpec(ClusterKind.LOCAL, workers=2)) as runner:
        for budget in evaluations:
            started = time.perf_counter()
            study = layout_study(station, evaluations=budget, seeds=seeds, kits=kits, runner=runner)
            took = time.perf_counter() - started
            loads.append(os.getloadavg()[0])
            baseline, best = study.held_out
            search = change_percent(study.found.cost, study.baseline.cost)
            start = change_percent(study.start.cost, study.baseline.cost)
            cells = [budget, f"{took:.0f}", f"{search:+.1f} %"]
            for index in ("cost", "productivity", "strain"):
                value = best.metrics.mean(index)
                cells.append(
                    f"{value:.4f} ({change_percent(value, baseline.metrics.mean(index)):+.1f} %)"
                )
            cells.append(len(study.moved))
            rows.append(cells)
            print(f"{budget} evaluations: {took:.0f} s", file=sys.stderr)
    print(
        f"`cokit study layout` on the bundled station, {seeds} seeds of {kits} kits per layout, "
        f"batches of 8, seed 0, on 2 Dask workers; load average (1 min) {min(loads):.1f} to "
        f"{max(loads):.1f}. The held-out columns: the best layout against the station's own "
        f"on {seeds} other seeds (other kits, other draws of the worker). The expected-cost "
        f"assignment the search starts from: Δ {start:+.1f} % "
        "on the search's seeds.\n"
    )
    print(
        markdown_table(
            [
                "evaluations",
                "time [s]",
                "Δ on the search's seeds",
                "Δ held-out",
                "Λ held-out",
                "E held-out",
                "objects moved",
            ],
            rows,
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--cycles", type=int, default=3)
    parser.add_argument("--budgets", default="8,24,48", help="comma-separated evaluations")
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--kits", type=int, default=6)
    parser.add_argument("--only", choices=["overhead", "layout"], default=None)
    parser.add_argument("--no-publish", action="store_true", help="only print")
    options = parser.parse_args()
    station = default_station()
    if options.only in (None, "overhead"):
        with published("cluster-overhead", enabled=not options.no_publish):
            overhead(station, options.repeats, options.cycles)
    if options.only in (None, "layout"):
        with published("layout-budget", enabled=not options.no_publish):
            budgets(
                station, [int(b) for b in options.budgets.split(",")], options.seeds, options.kits
            )


if __name__ == "__main__":
    main()
