"""What `cokit` shows on a terminal: results on stdout; progress, notes and errors on stderr.

A simulated run shows a line per kit as it ends, and the summary. The summary shows the
indices of section 5.3 against the human alone and, beside them, the worker's total strain
per kit: ``E`` is the strain per human pick, so a plan that gives the robot some of the
worst picks and some of the mildest can leave ``E`` where it was while the worker's total
strain falls.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from rich.console import Console
from rich.markup import escape

from cokitting.execution.indices import HIGHER_IS_BETTER, INDEX_NAMES

if TYPE_CHECKING:  # imported where used: a command's --help imports none of them
    from rich.table import Table

    from cokitting.execution import KitRecord, Record, RunMetrics

#: Results go to stdout; progress, notes and errors to stderr.
out = Console(highlight=False, soft_wrap=True)
err = Console(stderr=True, highlight=False)


@dataclass
class KitLog:
    """A `Recorder` that prints one line per finished kit (progress of a run)."""

    console: Console
    total: int
    replans: int = field(default=0)

    def record(self, record: Record, /) -> None:
        from cokitting.execution import KitRecord, KitStart, PlanRecord

        match record:
            case KitStart():
                self.replans = 0
            case PlanRecord(number=number) if number > 0:
                self.replans += 1
            case KitRecord():
                self._kit_done(record)

    def _kit_done(self, kit: KitRecord) -> None:
        from cokitting.execution import KitMetrics

        m = KitMetrics.of(kit)
        robot = len(kit.picks) - m.human_picks
        self.console.print(
            f"kit {kit.kit + 1}/{self.total}: {m.objects} objects ({robot} by the robot) in "
            f"{m.duration:.1f} s, {self.replans} re-plans, λ {m.productivity:.3f}/s, "
            f"e {m.strain:.2f}, f̄ {m.cost:.3f}",
            highlight=False,
            soft_wrap=True,
        )


def summary_table(title: str, metrics: RunMetrics, baseline: RunMetrics | None) -> Table:
    """The run's indices, against the human-only baseline."""
    from rich.table import Table

    from cokitting.execution import INDICES, change_percent

    table = Table(title=title)
    for column in ("index", "this run", "human only", "change", "weighted median"):
        table.add_column(column, justify="left" if column == "index" else "right")
    for index in INDICES:
        value = metrics.mean(index)
        if baseline is None:
            base, change = "—", "—"
        else:
            percent = change_percent(value, baseline.mean(index))
            better = (percent > 0) == HIGHER_IS_BETTER[index] or percent == 0
            base = f"{baseline.mean(index):.4f}"
            change = f"[{'green' if better else 'red'}]{percent:+.1f} %[/]"
        table.add_row(
            escape(INDEX_NAMES[index]),
            f"{value:.4f}",
            base,
            change,
            f"{metrics.spread(index).median:.4f}",
        )
    # E is per human pick: it can stay put while the robot takes strain off the worker
    total = _mean_total_strain(metrics)
    if baseline is None:
        base, change = "—", "—"
    else:
        percent = change_percent(total, _mean_total_strain(baseline))
        base = f"{_mean_total_strain(baseline):.2f}"
        change = f"[{'green' if percent <= 0 else 'red'}]{percent:+.1f} %[/]"
    table.add_row("strain per kit Γ̄ (mean)", f"{total:.2f}", base, change, "")
    return table


def _mean_total_strain(metrics: RunMetrics) -> float:
    """The worker's total strain ``Γ̄_i`` of a kit, averaged over the kits."""
    return sum(k.total_strain for k in metrics.kits) / len(metrics.kits) if metrics.kits else 0.0


@contextmanager
def progress_bar(label: str, *, transient: bool = True) -> Iterator[Callable[[int, int], None]]:
    """A progress bar on stderr, fed ``(done, total)``: the library's progress callback."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    with Progress(
        TextColumn(label),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=err,
        transient=transient,
    ) as bar:
        task = bar.add_task(label, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update


def print_wide(table: Table) -> None:
    """Print a table on stdout at least 150 columns wide, so that it never folds or cuts."""
    Console(highlight=False, soft_wrap=True, width=max(out.width, 150)).print(table)
