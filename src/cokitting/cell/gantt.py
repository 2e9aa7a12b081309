"""The live Gantt chart as a picture: the kit so far and the plan for the rest of it.

The supervisor's page draws the chart itself from `views.chart` (the server sends data,
not pictures); this server-side drawing of the same data, with the plan chart's own
timeline (`plots.gantt.draw_timeline`), is for reports and tools (``/api/gantt.svg``),
off the screens' hot path. What has been picked and what is under way (up to its expected
end) are grey blocks labelled with their object, also on the rack-position axis; the picks
still planned are coloured by agent as in every plan chart, and a line marks now.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from matplotlib.figure import Figure

from cokitting.cell.snapshot import CellSnapshot
from cokitting.cell.views import ChartBlock, chart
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
    return Block(agent, start, max(now, end, start + 0.1), _label(object_id), x)


def _pick(block: ChartBlock) -> Pick:
    assert block.object is not None
    return Pick(object=block.object, agent=block.agent, start=block.start, end=block.end)


def kit_so_far(cell: CellSnapshot) -> KitSoFar:
    """The chart of the kit under way (`views.chart`), as the drawing takes it."""
    view = chart(cell)
    done = [_pick(b) for b in view.blocks if b.state == "done" and b.object is not None]
    planned = [_pick(b) for b in view.blocks if b.state == "planned"]
    under_way = [
        Block(b.agent, b.start, b.end, "box change ✓", None)
        if b.state == "done"
        else task_block(b.agent, b.object, x=b.x, start=b.start, end=b.end, now=view.now)
        for b in view.blocks
        if b.state == "under_way" or (b.state == "done" and b.object is None)
    ]
    x_of = {o.id: o.x for o in cell.objects}
    return KitSoFar(x_of, done, under_way, planned, view.now, view.title)


def _label(object_id: str | None) -> str:
    return "box change" if object_id is None else f"{object_id} …"
