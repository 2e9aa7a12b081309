"""The supervisor's live Gantt chart: the kit so far and the plan for the rest of it.

Drawn with the plan chart's own timeline (`plots.gantt.draw_timeline`): what has been
picked and what is under way (up to its expected end) are grey blocks labelled with their
object, also on the rack-position axis; the picks still planned are coloured by agent as
in every plan chart, and a line marks now. `kit_so_far` makes the chart's data from a
snapshot of the coordinator's state.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from matplotlib.figure import Figure

from cokitting.cell.snapshot import CellSnapshot
from cokitting.cell.views import planned_picks
from cokitting.model import Agent, Pick
from cokitting.plots.figures import figure_svg
from cokitting.plots.gantt import Block, draw_timeline


@dataclass(frozen=True)
class KitSoFar:
    """The kit as the chart shows it; times are seconds from the kit's start."""

    x_of: Mapping[str, float]
    done: Sequence[Pick]
    under_way: Sequence[Block]
    planned: Sequence[Pick]
    now: float
    title: str


def live_gantt(kit: KitSoFar) -> Figure:
    figure = Figure(figsize=(10, 4.6), layout="constrained")
    rows, positions = figure.subplots(2, 1, sharex=True, height_ratios=[1.3, 1])
    blocks = [
        Block(p.agent, p.start, p.end, f"{p.object} ✓", kit.x_of.get(p.object)) for p in kit.done
    ]
    draw_timeline(rows, positions, kit.planned, kit.x_of, [*blocks, *kit.under_way])
    for axis in (rows, positions):
        axis.axvline(kit.now, color="#c0392b", linewidth=1.5)
    rows.text(kit.now, 1.75, " now", color="#c0392b", fontsize=8, va="center")
    rows.set_title(kit.title, fontsize=10)
    return figure


def live_gantt_svg(kit: KitSoFar) -> str:
    """The chart as an SVG element, to put in a page."""
    svg = figure_svg(live_gantt(kit))
    return svg[svg.index("<svg") :]


def task_block(
    agent: Agent, object_id: str | None, *, x: float | None, start: float, end: float, now: float
) -> Block:
    """A task under way: the box change (``object_id`` None) or a pick at ``x``, from its
    start to its expected ``end``, or to now if it runs late."""
    label = "box change" if object_id is None else f"{object_id} …"
    return Block(agent, start, max(now, end, start + 0.1), label, x)


def kit_so_far(cell: CellSnapshot) -> KitSoFar:
    """The chart of the kit under way: its picks done, its tasks under way, the plan's rest."""
    now = cell.now - cell.kit_start
    done = [
        Pick(
            object=p.object,
            agent=p.agent,
            start=p.start - cell.kit_start,
            end=p.end - cell.kit_start,
        )
        for p in cell.picks
    ]
    under_way = [
        task_block(
            agent,
            task.object,
            x=None if task.object is None else task.x,
            start=task.start - cell.kit_start,
            end=task.start + task.nominal - cell.kit_start,
            now=now,
        )
        for agent, task in ((Agent.HUMAN, cell.human), (Agent.ROBOT, cell.robot))
        if task is not None
    ]
    planned = [
        Pick(object=p.object, agent=p.agent, start=p.start, end=p.end) for p in planned_picks(cell)
    ]
    title = f"kit {cell.kit + 1} of {cell.kits}"
    if cell.plan is not None:
        plan = cell.plan
        title += f" — plan {plan.number} ({plan.cause.value}, {plan.schedule.status.value})"
    x_of = {o.id: o.x for o in cell.objects}
    return KitSoFar(x_of, done, under_way, planned, now, title)
