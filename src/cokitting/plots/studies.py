"""The figures of the alpha study (thesis Figs. 5.5, 5.6 and 5.7), of the worker study and of
the layout study."""

from __future__ import annotations

from collections.abc import Sequence

from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from cokitting.model import Schedule
from cokitting.plots.gantt import blocks_before_plan, draw_timeline
from cokitting.simulation.alpha_study import AlphaStudy, KitPlans
from cokitting.simulation.layout_study import LayoutStudy
from cokitting.simulation.worker_study import CONVERGING, WorkerStudy
from cokitting.station import Station

BASELINE_COLOR = "#d62728"
MAKESPAN_COLOR = "#d62728"
STRAIN_COLOR = "#1f77b4"


def tradeoff_scatter(study: AlphaStudy) -> Figure:
    """Fig. 5.5: makespan against total strain of every kit at every alpha, and the baseline."""
    figure = Figure(figsize=(4.2 * len(study.sizes), 4.0), layout="constrained")
    axes = figure.subplots(1, len(study.sizes), squeeze=False)[0]
    scatter = None
    for ax, size in zip(axes, study.sizes, strict=True):
        points = study.of(size)
        scatter = ax.scatter(
            [p.makespan for p in points],
            [p.strain for p in points],
            c=[p.alpha for p in points],
            cmap="viridis",
            vmin=0.0,
            vmax=1.0,
            s=10,
            alpha=0.6,
            label="with the robot",
        )
        baselines = {(p.kit, p.baseline_makespan, p.baseline_strain) for p in points}
        ax.scatter(
            [m for _, m, _ in baselines],
            [s for _, _, s in baselines],
            color=BASELINE_COLOR,
            s=12,
            marker="s",
            label="human alone",
        )
        ax.set_title(f"kits of {size} objects ({study.kits} kits)", fontsize=10)
        ax.set_xlabel("makespan [s]")
        ax.set_ylabel("total strain")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    if scatter is not None:
        figure.colorbar(scatter, ax=list(axes), label="alpha", shrink=0.9)
    return figure


def improvement_curves(study: AlphaStudy) -> Figure:
    """Fig. 5.6: the average improvement over the baseline of makespan and strain, by alpha."""
    figure = Figure(figsize=(4.2 * len(study.sizes), 3.6), layout="constrained")
    axes = figure.subplots(1, len(study.sizes), squeeze=False, sharey=True)[0]
    for ax, size in zip(axes, study.sizes, strict=True):
        rows = study.mean_improvements(size)
        alphas = [a for a, _, _ in rows]
        ax.plot(alphas, [m for _, m, _ in rows], "o-", color=MAKESPAN_COLOR, label="makespan")
        ax.plot(alphas, [s for _, _, s in rows], "o-", color=STRAIN_COLOR, label="total strain")
        ax.axhline(0.0, color="#555555", linewidth=0.8)
        ax.invert_xaxis()
        ax.set_title(f"kits of {size} objects", fontsize=10)
        ax.set_xlabel("alpha")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("average improvement over the human alone [%]")
    return figure


def _plan_key(schedule: Schedule) -> list[tuple[str, str, float]]:
    return sorted((p.object, p.agent.value, round(p.start, 6)) for p in schedule.picks)


def distinct_plans(kit: KitPlans) -> list[tuple[list[float], Schedule]]:
    """The kit's plans with the alphas that give each (consecutive alphas, same plan)."""
    groups: list[tuple[list[float], Schedule]] = []
    for alpha, schedule in kit.plans:
        if groups and _plan_key(groups[-1][1]) == _plan_key(schedule):
            groups[-1][0].append(alpha)
        else:
            groups.append(([alpha], schedule))
    return groups


def plans_per_alpha(kit: KitPlans) -> Figure:
    """Fig. 5.7: the kit's plan for each alpha (alphas giving the same plan are merged)."""
    panels = [("human alone", kit.baseline)] + [
        ("alpha = " + ", ".join(f"{a:g}" for a in alphas), schedule)
        for alphas, schedule in distinct_plans(kit)
    ]
    figure = Figure(figsize=(10, 1.9 * len(panels) + 0.4), layout="constrained")
    axes = figure.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    x_of = {o.id: o.x for o in kit.objects}
    blocks = blocks_before_plan(kit.instance(1.0))
    for ax, (label, schedule) in zip(axes, panels, strict=True):
        draw_timeline(ax, None, schedule.picks, x_of, blocks)
        ax.set_title(
            f"{label}: makespan {schedule.makespan:.2f} s, strain {schedule.strain:g}",
            fontsize=9,
        )
        ax.set_xlabel("")
    axes[-1].set_xlabel("time since the kit started [s]")
    return figure


def convergence_curves(study: WorkerStudy, target: float = 0.10) -> Figure:
    """Per profile, kit by kit: the error of the learned ``D^h`` the online plans used."""
    figure = Figure(figsize=(7.5, 4.0), layout="constrained")
    ax = figure.subplots()
    for profile in study.profiles:
        errors = study.convergence(profile)
        ax.plot(range(1, len(errors) + 1), [100 * e for e in errors], label=profile)
    ax.axhline(100 * target, color="#555555", linewidth=0.8, linestyle="--", label="10 %")
    ax.set_xlabel("kit of the shift")
    ax.set_ylabel("mean |D^h planned / true mean - 1| [%]")
    ax.set_title(f"learned durations, {CONVERGING} (mean over seeds)", fontsize=10)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return figure


def _draw_rack(ax: Axes, station: Station, moved: Sequence[str], title: str) -> ScalarMappable:
    """One layout, front view: each slot at its x and shelf, its object's id, coloured by
    the strain of a pick there; hatched where the robot cannot pick the object."""
    strains = station.strains()
    held = {o.slot: o for o in station.objects}
    colours, norm = colormaps["RdYlGn_r"], Normalize(1, 12)
    width, height = 0.16, 20.0
    for slot in station.rack.slots:
        obj = held.get(slot.id)
        corner = (slot.x - width / 2, slot.height - height / 2)
        if obj is None:
            ax.add_patch(Rectangle(corner, width, height, fill=False, linestyle=":"))
            continue
        ax.add_patch(
            Rectangle(
                corner,
                width,
                height,
                facecolor=colours(norm(strains[obj.id])),
                edgecolor="black",
                linewidth=2.2 if obj.id in moved else 0.6,
                hatch="" if obj.robot_picks else "///",
            )
        )
        ax.text(slot.x, slot.height, obj.id, ha="center", va="center", fontsize=8)
    ax.set_xlim(-0.15, station.rack.length + 0.05)
    heights = [s.height for s in station.rack.slots]
    ax.set_ylim(min(heights) - 25, max(heights) + 25)
    ax.axvline(station.rack.length, color="#555555", linewidth=0.8)
    ax.text(-0.12, min(heights) - 18, "◀ box, worker", fontsize=8)
    ax.text(station.rack.length - 0.02, min(heights) - 18, "robot ▶", ha="right", fontsize=8)
    ax.set_xlabel("x along the rack [m]")
    ax.set_ylabel("shelf height [cm]")
    ax.set_title(title, fontsize=10)
    return ScalarMappable(norm, colours)


def rack_layouts(study: LayoutStudy) -> Figure:
    """The rack before (the station's layout) and after (the best found), drawn."""
    figure = Figure(figsize=(11.0, 4.2), layout="constrained")
    before, after = figure.subplots(1, 2, sharey=True)
    _draw_rack(before, study.station, (), f"{study.station.name}: as given")
    scale = _draw_rack(after, study.best, study.moved, f"best found ({len(study.moved)} moved)")
    figure.colorbar(scale, ax=[before, after], label="strain of a pick there (REBA)")
    return figure


def search_progress(study: LayoutStudy) -> Figure:
    """Each batch's costs and the best so far, against the layouts evaluated."""
    figure = Figure(figsize=(7.5, 4.0), layout="constrained")
    ax = figure.subplots()
    for batch in study.batches:
        ax.scatter([batch.evaluations] * len(batch.costs), batch.costs, s=8, color="#999999")
    ax.step(
        [b.evaluations for b in study.batches],
        [b.best for b in study.batches],
        where="post",
        color=STRAIN_COLOR,
        label="best so far",
    )
    ax.axhline(study.baseline.cost, color=BASELINE_COLOR, linestyle="--", label="as given")
    ax.set_xlabel("layouts evaluated")
    ax.set_ylabel("Δ (on the search's seeds)")
    ax.set_title("the search (grey: each batch's layouts)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return figure
