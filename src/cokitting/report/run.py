"""The report of one stored run: its set-up, its indices against the baseline, its plans."""

from __future__ import annotations

from pathlib import Path

from cokitting.execution import (
    INDEX_NAMES,
    INDICES,
    KitMetrics,
    RunMetrics,
    WorkerChose,
    change_percent,
    run_violations,
)
from cokitting.plots.runs import executed_kits, plan_evolution, weighted_boxplots
from cokitting.report.page import (
    details,
    figure,
    number,
    page,
    paragraph,
    section,
    table,
)
from cokitting.store import (
    RobotPickResolvedNote,
    RunStore,
    StoredRun,
    describe,
    what_happened,
)

#: How many kits the report draws one by one.
TIMELINE_KITS = 8


def _set_up(run: StoredRun) -> str:
    s = run.summary
    config = s.config
    rows = [
        ("run", s.id),
        ("kind", s.kind),
        ("mode", s.mode),
        ("station", s.station),
        ("seed", s.seed if s.seed is not None else "—"),
        ("human remaining time at robot re-plans", config.human_remaining.value),
        ("label", s.label or "—"),
        ("baseline (human only)", "—" if s.baseline_id is None else f"run {s.baseline_id}"),
        ("status", s.status + (f" ({s.note})" if s.note and s.note != s.status else "")),
        ("created", s.created_at.isoformat(timespec="seconds")),
        ("finished", s.finished_at.isoformat(timespec="seconds") if s.finished_at else "—"),
        ("kits finished", f"{len(run.kits)} of {len(run.kit_starts)} started"),
        ("plans", len(run.plans)),
    ]
    return table(["", "value"], rows, text_columns=2)


def _indices(metrics: RunMetrics, baseline: RunMetrics | None) -> str:
    headers = ["index", "this run", "weighted median", "weighted Q1", "weighted Q3"]
    if baseline is not None:
        headers += ["human only", "change"]
    rows = []
    for index in INDICES:
        spread = metrics.spread(index)
        row: list[object] = [
            INDEX_NAMES[index],
            number(metrics.mean(index)),
            number(spread.median),
            number(spread.q1),
            number(spread.q3),
        ]
        if baseline is not None:
            row += [
                number(baseline.mean(index)),
                f"{change_percent(metrics.mean(index), baseline.mean(index)):+.1f} %",
            ]
        rows.append(row)
    return table(headers, rows)


def _kits_table(run: StoredRun) -> str:
    rows = []
    for kit in run.kits:
        m = KitMetrics.of(kit)
        rows.append(
            (
                kit.kit + 1,
                " ".join(kit.objects),
                number(kit.start, 2),
                number(kit.end, 2),
                number(m.duration, 2),
                m.human_picks,
                f"{m.total_strain:g}",
                number(m.productivity),
                number(m.strain, 3),
                number(m.cost),
                kit.plans,
            )
        )
    headers = ["kit", "objects", "start [s]", "end [s]", "T̄ [s]", "human picks", "Γ̄"]
    return table([*headers, "λ", "e", "f̄", "plans"], rows, text_columns=2)


def _plans_table(run: StoredRun) -> str:
    rows = [
        (
            p.kit + 1,
            p.number,
            p.cause.value,
            number(p.time, 3),
            p.schedule.status.value + (" → human only" if p.fallback else ""),
            p.schedule.solver,
            f"{p.schedule.solve_seconds * 1000:.1f}",
            number(p.schedule.objective),
            number(p.schedule.makespan, 2),
            "yes" if p.instance.first else "no",
            number(p.instance.human_remaining, 3),
            number(p.instance.robot_remaining, 3),
        )
        for p in run.plans
    ]
    headers = ["kit", "plan", "cause", "time [s]", "status", "solver", "solve [ms]"]
    headers += ["objective", "makespan [s]", "F", "T_rem^h", "T_rem^r"]
    return table(headers, rows, text_columns=0)


def _events_table(run: StoredRun) -> str:
    rows = [(number(e.time, 3), e.kit + 1, e.kind.value, describe(e)) for e in run.notes]
    return table(["time [s]", "kit", "event", "detail"], rows, text_columns=0)


def _decisions_table(run: StoredRun) -> str:
    """The people's say in a live run: the worker's picks given or taken, the supervisor's
    answers about robot picks ("" when there is none)."""
    rows: list[tuple[float, int, str, str]] = []
    for record in run.inputs:
        if isinstance(record.event, WorkerChose):
            words = what_happened(record.event)
            rows.append((record.time, record.kit + 1, "worker", words))
    for note in run.notes:
        if isinstance(note, RobotPickResolvedNote):
            rows.append((note.time, note.kit + 1, "supervisor", describe(note)))
    if not rows:
        return ""
    shown = [(number(t, 3), kit, who, what) for t, kit, who, what in sorted(rows)]
    return table(["time [s]", "kit", "who", "decision"], shown, text_columns=0)


def run_report(run: StoredRun, baseline: StoredRun | None = None) -> str:
    """The self-contained HTML report of ``run``, compared with its human-only ``baseline``."""
    s = run.summary
    sections = [section("Set-up", _set_up(run))]
    if not run.kits:
        sections.append(paragraph("No kit was finished: there are no indices to show.", "bad"))
        return page(f"CoKitting run {s.id}: {s.mode} on {s.station}", sections)
    metrics = run.run_metrics
    base = _baseline_of_the_same_kits(run, baseline)
    violations = run_violations(run.kits)
    safety = (
        paragraph("Executed timeline checked: no agent overlaps itself, no crossing.", "ok")
        if not violations
        else paragraph("Executed timeline violations: " + "; ".join(violations), "bad")
    )
    boxes = {f"run {s.id} ({s.mode})": metrics}
    if base is not None and baseline is not None:
        boxes[f"human only (run {baseline.summary.id})"] = base
    same = (
        ""
        if base is None or baseline is None or len(base.kits) == len(baseline.kits)
        else f" The human-only figures are those of the {len(base.kits)} kits this run "
        f"finished, of the baseline's {len(baseline.kits)}."
    )
    sections += [
        section(
            "Indices (thesis 5.3)",
            _indices(metrics, base),
            paragraph(
                "Λ, E and Δ weight each kit by its duration T̄ (box change start to last pick "
                "end); the box plots show weighted medians (red) and quartiles." + same,
                "note",
            ),
            figure(weighted_boxplots(boxes), "weighted box plots", tight=False),
            safety,
        ),
        section("Kits", _kits_table(run)),
    ]
    busiest = max(run.kits, key=lambda k: (k.plans, -k.kit))
    kit_plans = [p for p in run.plans if p.kit == busiest.kit]
    if kit_plans:
        sections.append(
            section(
                f"Plan evolution of kit {busiest.kit + 1} (Fig. 5.10)",
                figure(
                    plan_evolution(busiest, kit_plans),
                    f"plans of kit {busiest.kit + 1}",
                    tight=False,
                ),
            )
        )
    shown = run.kits[:TIMELINE_KITS]
    sections.append(
        section(
            f"Executed timelines (kits {shown[0].kit + 1}–{shown[-1].kit + 1} of {len(run.kits)})",
            figure(executed_kits(shown), "executed kits", tight=False),
        )
    )
    if run.unfinished_kits:
        unfinished = ", ".join(str(k.kit + 1) for k in run.unfinished_kits)
        sections.append(paragraph(f"Kits started but not finished: {unfinished}.", "bad"))
    decisions = _decisions_table(run)
    if decisions:
        sections.append(section("Decisions of the worker and the supervisor", decisions))
    sections += [
        section("Plans", details(f"{len(run.plans)} plans", _plans_table(run))),
        section("Events", details(f"{len(run.notes)} events", _events_table(run))),
    ]
    return page(f"CoKitting run {s.id}: {s.mode} on {s.station}", sections)


def _baseline_of_the_same_kits(run: StoredRun, baseline: StoredRun | None) -> RunMetrics | None:
    """The baseline's indices over the kits that ``run`` finished: all of them for a whole
    run, the first ones for a run that was interrupted or failed."""
    if baseline is None:
        return None
    finished = {(k.kit, k.objects) for k in run.kits}
    kits = [k for k in baseline.kits if (k.kit, k.objects) in finished]
    return RunMetrics.of(kits) if kits else None


def write_run_report(store: RunStore, run_id: int, path: Path) -> Path:
    """Write the report of stored run ``run_id`` (with its baseline, if it has one) to ``path``."""
    run = store.load(run_id)
    baseline_id = run.summary.baseline_id
    baseline = store.load(baseline_id) if baseline_id not in (None, run_id) else None
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(run_report(run, baseline), encoding="utf-8")
    return path
