"""The reports of the studies: the alpha trade-off (5.2), the experiment (5.3), the worker, the
rack's layout."""

from __future__ import annotations

import statistics
from collections.abc import Mapping

from cokitting.execution import INDEX_SYMBOLS, INDICES, change_percent
from cokitting.plots.runs import plan_evolution, weighted_boxplots
from cokitting.plots.studies import (
    convergence_curves,
    improvement_curves,
    plans_per_alpha,
    rack_layouts,
    search_progress,
    tradeoff_scatter,
)
from cokitting.report.page import figure, number, page, paragraph, section, table
from cokitting.simulation.alpha_study import AlphaStudy
from cokitting.simulation.experiment import BASELINE, Experiment
from cokitting.simulation.layout_study import LayoutStudy, Score
from cokitting.simulation.worker_study import CONVERGING, WorkerStudy


def improvements(study: AlphaStudy) -> tuple[list[str], list[list[str]]]:
    """Average makespan and strain improvements per alpha and kit size (Fig. 5.6 as
    numbers): the headers and the rows, for this report's table and the command's."""
    headers = ["alpha"]
    for size in study.sizes:
        headers += [f"{size} objects: makespan", f"{size} objects: strain"]
    by_size = {size: study.mean_improvements(size) for size in study.sizes}
    rows = []
    for k, alpha in enumerate(study.alphas):
        row = [f"{alpha:g}"]
        for size in study.sizes:
            _, makespan, strain = by_size[size][k]
            row += [f"{makespan:+.1f} %", f"{strain:+.1f} %"]
        rows.append(row)
    return headers, rows


def improvement_table(study: AlphaStudy) -> str:
    return table(*improvements(study))


def kit_table(study: AlphaStudy) -> str:
    """Table 5.1: the one kit's baseline and plan makespan and strain for each alpha."""
    kit = study.table_kit
    headers = ["", "human alone", *(f"alpha {a:g}" for a, _ in kit.plans)]
    makespans = [number(kit.baseline.makespan, 2), *(number(s.makespan, 2) for _, s in kit.plans)]
    strains = [f"{kit.baseline.strain:g}", *(f"{s.strain:g}" for _, s in kit.plans)]
    return table(headers, [["makespan [s]", *makespans], ["total strain", *strains]])


def alpha_report(study: AlphaStudy, seconds: float | None = None) -> str:
    solve_ms = [p.solve_seconds * 1000 for p in study.points]
    timing = f" in {seconds:.1f} s" if seconds is not None else ""
    summary = (
        f"Station {study.station}: {study.kits} random kits of each of "
        f"{', '.join(map(str, study.sizes))} objects, alpha "
        f"{', '.join(f'{a:g}' for a in study.alphas)}, seed {study.seed}: {study.solves} first "
        f"schedules{timing} ({', '.join(f'{n} {s}' for s, n in study.statuses.items())}); "
        f"solve time per schedule: median {statistics.median(solve_ms):.1f} ms, "
        f"max {max(solve_ms):.1f} ms."
    )
    objects = " ".join(o.id for o in study.table_kit.objects)
    return page(
        "CoKitting: the alpha trade-off (thesis 5.2)",
        [
            paragraph(summary),
            section(
                "Makespan against total strain (Fig. 5.5)",
                figure(tradeoff_scatter(study), "makespan against strain"),
            ),
            section(
                "Average improvement over the human alone (Fig. 5.6)",
                figure(improvement_curves(study), "improvement curves"),
                improvement_table(study),
            ),
            section(
                f"One kit of {len(study.table_kit.objects)} objects ({objects}) (Table 5.1)",
                kit_table(study),
            ),
            section(
                "Its plans per alpha (Fig. 5.7)",
                figure(plans_per_alpha(study.table_kit), "plans per alpha"),
            ),
        ],
    )


def experiment_table(result: Experiment) -> str:
    """Per variant: the pooled indices, and their change against human-only and offline."""
    headers = ["variant", "kits"]
    for index in INDICES:
        headers += [INDEX_SYMBOLS[index], f"{INDEX_SYMBOLS[index]} median"]
    headers += ["Λ vs human", "E vs human", "Δ vs human", "T̄ vs first plan"]
    has_offline = "offline" in result.variant_names
    if has_offline:
        headers += ["Λ vs offline", "Δ median vs offline"]
    base = result.metrics(BASELINE) if BASELINE in result.variant_names else None
    offline = result.metrics("offline") if has_offline else None
    rows = []
    for name in result.variant_names:
        m = result.metrics(name)
        row: list[object] = [name, len(m.kits)]
        for index in INDICES:
            row += [number(m.mean(index)), number(m.spread(index).median)]
        for index in INDICES:
            row.append(f"{change_percent(m.mean(index), base.mean(index)):+.1f} %" if base else "—")
        row.append(f"{result.overrun(name):+.1f} %")
        if offline is not None:
            row += [
                f"{change_percent(m.productivity, offline.productivity):+.1f} %",
                f"{change_percent(m.spread('cost').median, offline.spread('cost').median):+.1f} %",
            ]
        rows.append(row)
    return table(headers, rows)


def cycles_table(result: Experiment) -> str:
    headers = ["cycle", "variant", "kits", "objects", *(INDEX_SYMBOLS[i] for i in INDICES), "plans"]
    rows = []
    for cycle in range(result.cycles):
        for name in result.variant_names:
            [run] = [r for r in result.results(name) if r.cycle == cycle]
            m = run.result.metrics
            rows.append(
                [
                    cycle,
                    name,
                    len(m.kits),
                    sum(k.objects for k in m.kits),
                    *(number(m.mean(i)) for i in INDICES),
                    len(run.result.plans),
                ]
            )
    return table(headers, rows, text_columns=2)


def experiment_report(
    result: Experiment,
    run_ids: Mapping[tuple[int, str], int] | None = None,
    seconds: float | None = None,
) -> str:
    timing = f" in {seconds:.1f} s" if seconds is not None else ""
    sections = [
        paragraph(
            f"Station {result.station}: {result.cycles} cycles of random kits, every variant "
            f"on the same kits and the same simulated worker, seed {result.seed}{timing}. "
            "online-expected re-plans with the expected remaining time of the human's pick "
            "instead of 0 when the robot is blocked (chapter 6)."
        ),
        section(
            "Indices over every kit of every cycle",
            experiment_table(result)
            + paragraph(
                "T̄ vs first plan: how much longer the kits took than their first plans "
                "expected (all kits pooled); re-planning online can win back at most that "
                "part of offline's time."
            ),
        ),
        section(
            "Weighted box plots (Fig. 5.9)",
            figure(
                weighted_boxplots({n: result.metrics(n) for n in result.variant_names}),
                "weighted box plots",
            ),
        ),
        section("Per cycle", cycles_table(result)),
    ]
    online = result.results("online")
    if online:
        run = online[0].result
        kit = max(run.kits, key=lambda k: (k.plans, -k.kit))
        plans = [p for p in run.plans if p.kit == kit.kit]
        sections.append(
            section(
                f"Plan evolution of kit {kit.kit + 1} of cycle {online[0].cycle}, online "
                "(Fig. 5.10)",
                figure(plan_evolution(kit, plans), "plan evolution"),
            )
        )
    if run_ids:
        rows = [(c, v, run_id) for (c, v), run_id in sorted(run_ids.items())]
        sections.append(
            section("Stored runs (cokit report RUN)", table(["cycle", "variant", "run"], rows, 2))
        )
    return page("CoKitting: the experiment of thesis 5.3, simulated", sections)


def worker_table(study: WorkerStudy) -> str:
    """Per profile and variant: the indices, against the human alone and offline-nominal."""
    headers = ["profile", "variant", "kits", *(INDEX_SYMBOLS[i] for i in INDICES)]
    headers += ["Λ median", "Δ median", "Λ vs human", "Λ vs offline-nominal"]
    headers += ["Δ median vs offline-nominal"]
    rows = []
    for profile in study.profiles:
        base = study.metrics(profile, BASELINE) if BASELINE in study.variant_names else None
        offline = study.metrics(profile, "offline-nominal")
        for name in study.variant_names:
            m = study.metrics(profile, name)
            versus_human = change_percent(m.productivity, base.productivity) if base else None
            cost_median = change_percent(m.spread("cost").median, offline.spread("cost").median)
            rows.append(
                [
                    profile,
                    name,
                    len(m.kits),
                    *(number(m.mean(i)) for i in INDICES),
                    number(m.spread("productivity").median),
                    number(m.spread("cost").median),
                    "—" if versus_human is None else f"{versus_human:+.1f} %",
                    f"{change_percent(m.productivity, offline.productivity):+.1f} %",
                    f"{cost_median:+.1f} %",
                ]
            )
    return table(headers, rows, text_columns=2)


def convergence_table(study: WorkerStudy, kits: tuple[int, ...] = (1, 10, 30, 100)) -> str:
    headers = ["profile", *(f"kit {k}" for k in kits), "first kit at <= 10 %"]
    rows = []
    for profile in study.profiles:
        errors = study.convergence(profile)
        below = [k + 1 for k, e in enumerate(errors) if e <= 0.10]
        cells = [f"{100 * errors[k - 1]:.1f} %" if k <= len(errors) else "—" for k in kits]
        rows.append([profile, *cells, below[0] if below else "never"])
    return table(headers, rows)


def worker_report(
    study: WorkerStudy,
    run_ids: Mapping[tuple[int, str], int] | None = None,
    seconds: float | None = None,
) -> str:
    timing = f" in {seconds:.1f} s" if seconds is not None else ""
    seeds = len(study.shifts) // max(len(study.profiles), 1)
    sections = [
        paragraph(
            f"Station {study.station}: for each simulated worker profile, {seeds} shift(s) of "
            f"{study.kits} random kits, seed {study.seed}{timing}; every variant of a shift on "
            "the same kits and the same simulated worker. The learned variants start each "
            "shift from nothing (nominal) and learn from its picks. Δ is computed with the "
            "bounds of each kit's first schedule on nominal durations, for every variant."
        ),
        section("Indices over every kit of every shift", worker_table(study)),
        section(
            f"How fast the plans learn the worker ({CONVERGING})",
            figure(convergence_curves(study), "convergence of the learned durations"),
            convergence_table(study),
            paragraph(
                "The error is the mean absolute relative error of the D^h of each kit's first "
                "plan against the simulated worker's true mean pick durations at the kit's "
                "start, for the kit's objects, averaged over the seeds."
            ),
        ),
    ]
    for profile in study.profiles:
        boxes = {n: study.metrics(profile, n) for n in study.variant_names}
        sections.append(
            section(
                f"Weighted box plots: {profile}",
                figure(weighted_boxplots(boxes), f"weighted box plots, {profile}"),
            )
        )
    if run_ids:
        labels = {
            r.cycle: f"{s.profile} seed {s.seed}"
            for r in study.runs
            for s in [study.shifts[r.cycle]]
        }
        rows = [(labels[c], v, run_id) for (c, v), run_id in sorted(run_ids.items())]
        sections.append(
            section("Stored runs (cokit report RUN)", table(["shift", "variant", "run"], rows, 2))
        )
    return page("CoKitting: the worker study (learned durations)", sections)


def layout_table(study: LayoutStudy) -> str:
    """The indices of the station's layout, the starting assignment and the best found."""
    baseline, best = study.held_out
    rows: list[tuple[str, str, Score]] = [
        ("as given", "search", study.baseline),
        ("expected-cost assignment (start)", "search", study.start),
        ("best found", "search", study.found),
        ("as given", "held-out", baseline),
        ("best found", "held-out", best),
    ]
    headers = ["layout", "seeds", "kits", *(INDEX_SYMBOLS[i] for i in INDICES), "Δ median"]
    headers += ["Λ vs as given", "Δ vs as given"]
    cells = []
    for name, seeds, score in rows:
        reference = study.baseline if seeds == "search" else baseline
        m = score.metrics
        cells.append(
            [
                name,
                seeds,
                len(m.kits),
                *(number(m.mean(i)) for i in INDICES),
                number(m.spread("cost").median),
                f"{change_percent(m.productivity, reference.metrics.productivity):+.1f} %",
                f"{change_percent(m.cost, reference.metrics.cost):+.1f} %",
            ]
        )
    return table(headers, cells, text_columns=2)


def moves_table(study: LayoutStudy) -> str:
    before = study.station.layout
    slots = {s.id: s for s in study.best.rack.slots}
    rows = [
        (obj, before[obj], slot, f"{slots[slot].x:g}", f"{slots[slot].height:g}")
        for obj, slot in study.best.layout.items()
        if before[obj] != slot
    ]
    return table(["object", "from", "to", "x [m]", "height [cm]"], rows, text_columns=3)


def layout_report(study: LayoutStudy, seconds: float | None = None, written: str = "") -> str:
    timing = f" in {seconds:.1f} s" if seconds is not None else ""
    baseline, best = study.held_out
    cost = change_percent(best.metrics.cost, baseline.metrics.cost)
    sections = [
        paragraph(
            f"Station {study.station.name}: {study.evaluations} layouts evaluated (stopped "
            f"by the {study.stopped_by}){timing}, each on {study.seeds} seed(s) of "
            f"{study.kits} kits run online, the same kits and simulated worker for every "
            f"layout; seed {study.seed}. Δ with the bounds of each kit's first schedule on "
            "the station's own layout. On held-out seeds (other kits, other draws of the "
            f"worker) the best layout changes Δ by {cost:+.1f} % against the layout as given."
            + (f" Written as a station file: {written}." if written else "")
        ),
        section(
            "The rack before and after",
            figure(rack_layouts(study), "the rack before and after"),
            paragraph(
                "Colour: the REBA score of a pick of that object there (the worker's "
                "ergonomic function); hatched: the robot cannot pick it there; a thick "
                "edge: an object the best layout moved; dotted: an empty slot."
            ),
            moves_table(study),
        ),
        section("Indices over every kit", layout_table(study)),
        section(
            "Weighted box plots, held-out seeds (Fig. 5.9)",
            figure(
                weighted_boxplots({"as given": baseline.metrics, "best found": best.metrics}),
                "weighted box plots",
            ),
        ),
        section("The search", figure(search_progress(study), "the search's progress")),
    ]
    return page("CoKitting: the layout study (where each object sits)", sections)
