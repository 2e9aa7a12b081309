"""The figures of executed runs: timelines, plan evolution (Fig. 5.10), box plots (Fig. 5.9).

Their margins are fixed, in inches: a layout engine (constrained layout) measured each of
the many small axes of a stacked timeline again and again, and cost twice the drawing
itself (most of the time of a live run's report).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.figure import Figure

from cokitting.execution import INDICES, ExecutedPick, KitRecord, PlanRecord, RunMetrics
from cokitting.model import Agent, Pick
from cokitting.plots.gantt import Block, draw_timeline

INDEX_LABELS = {
    "cost": "cost Δ (f̄ per kit)",
    "productivity": "productivity Λ (λ per kit) [obj/s]",
    "strain": "strain E (e per kit) [REBA per human pick]",
}


def _as_pick(pick: ExecutedPick, origin: float) -> Pick:
    return Pick(
        object=pick.object, agent=pick.agent, start=pick.start - origin, end=pick.end - origin
    )


def _stacked(figure: Figure, rows: int, *, top: float = 0.45, gap: float = 0.5) -> None:
    """Margins for ``rows`` axes one above the other, each with its title (inches)."""
    width, height = figure.get_size_inches()
    left, right, bottom = 0.8, 0.15, 0.55
    axes_height = (height - top - bottom - gap * (rows - 1)) / rows
    figure.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        top=1 - top / height,
        bottom=bottom / height,
        hspace=gap / axes_height,
    )


def executed_kits(kits: Sequence[KitRecord]) -> Figure:
    """The executed timeline of each kit, from its box change to its last pick."""
    figure = Figure(figsize=(10, 1.7 * len(kits) + 0.6))
    _stacked(figure, len(kits))
    axes = figure.subplots(len(kits), 1, squeeze=False, sharex=True)[:, 0]
    for ax, kit in zip(axes, kits, strict=True):
        x_of = {p.object: p.x for p in kit.picks}
        box = Block(Agent.HUMAN, 0.0, kit.box_change_end - kit.start, "box change")
        draw_timeline(ax, None, [_as_pick(p, kit.start) for p in kit.picks], x_of, [box])
        ax.set_title(
            f"kit {kit.kit + 1}: {kit.duration:.2f} s from {kit.start:.2f} s, {kit.plans} plan(s)",
            fontsize=9,
        )
        ax.set_xlabel("")
    axes[-1].set_xlabel("time since the kit started [s]")
    return figure


def plan_evolution(kit: KitRecord, plans: Sequence[PlanRecord]) -> Figure:
    """Fig. 5.10: the kit's first schedule and each re-plan, on the kit's clock.

    Grey: what was done or under way when the plan was made; coloured: what it planned.
    """
    figure = Figure(figsize=(10, 1.9 * len(plans) + 0.6))
    _stacked(figure, len(plans))
    axes = figure.subplots(len(plans), 1, squeeze=False, sharex=True)[:, 0]
    x_of = {o.id: o.x for o in plans[0].instance.objects}
    for ax, plan in zip(axes, plans, strict=True):
        at = plan.time - kit.start
        if plan.instance.first:  # the box change it plans around
            blocks = [Block(Agent.HUMAN, at, at + plan.instance.box_change_time, "box change")]
        else:
            blocks = [Block(Agent.HUMAN, 0.0, kit.box_change_end - kit.start, "box")]
        for p in kit.picks:
            if p.start < plan.time - 1e-9:
                end = min(p.end, plan.time) - kit.start
                label = p.object if p.end <= plan.time + 1e-9 else f"{p.object}…"
                blocks.append(Block(p.agent, p.start - kit.start, end, label))
        planned = [
            Pick(object=p.object, agent=p.agent, start=p.start + at, end=p.end + at)
            for p in plan.schedule.picks
        ]
        draw_timeline(ax, None, planned, x_of, blocks)
        ax.axvline(at, color="#444444", linestyle="--", linewidth=1)
        cause = plan.cause.value.replace("_", " ")
        fallback = " (fallback: human only)" if plan.fallback else ""
        ax.set_title(
            f"plan {plan.number} at {at:.2f} s ({cause}){fallback}: planned end "
            f"{(plan.schedule.makespan or 0.0) + at:.2f} s",
            fontsize=9,
        )
        ax.set_xlabel("")
    axes[-1].set_xlabel("time since the kit started [s]")
    return figure


def _box_stats(metrics: RunMetrics, index: str, label: str) -> dict[str, Any]:
    spread = metrics.spread(index)
    return {
        "label": label,
        "med": spread.median,
        "q1": spread.q1,
        "q3": spread.q3,
        "whislo": spread.low,
        "whishi": spread.high,
        "fliers": list(spread.outliers),
        "mean": metrics.mean(index),
    }


def weighted_boxplots(runs: Mapping[str, RunMetrics], indices: Sequence[str] = INDICES) -> Figure:
    """Fig. 5.9: per index, a box per run: weighted median (red), weighted quartiles, and
    whiskers to the furthest kits within 1.5 IQR; the diamond is the weighted mean."""
    figure = Figure(figsize=(4.2 * len(indices), 4.0))
    width = 4.2 * len(indices)
    figure.subplots_adjust(
        left=0.8 / width, right=1 - 0.2 / width, top=0.9, bottom=0.17, wspace=0.3
    )
    axes = figure.subplots(1, len(indices), squeeze=False)[0]
    for ax, index in zip(axes, indices, strict=True):
        stats = [_box_stats(metrics, index, name) for name, metrics in runs.items()]
        ax.bxp(
            stats,
            showmeans=True,
            medianprops={"color": "#d62728", "linewidth": 2},
            boxprops={"color": "#1f77b4"},
            meanprops={"marker": "D", "markerfacecolor": "#555555", "markeredgecolor": "none"},
        )
        ax.set_title(INDEX_LABELS.get(index, index), fontsize=10)
        ax.grid(axis="y", alpha=0.3)
        ax.tick_params(axis="x", labelrotation=15)
    return figure
