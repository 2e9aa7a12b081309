"""`cokit demo`: the main job on embedded defaults — an online kitting run, reported."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cokitting.bounds import MAX_KITS
from cokitting.cli.app import DbOption, SeedOption, commands, old_spellings, opened_store

DEMO_KITS = 12
DEMO_SEED = 1


@commands.command("demo", cls=old_spellings({"--out": "--out-dir"}))
def demo_command(
    out_dir: Annotated[Path, typer.Option("--out-dir", help="Folder for the report.")] = Path(
        "out/demo"
    ),
    kits: Annotated[int, typer.Option(min=1, max=MAX_KITS, help="Kits to make.")] = DEMO_KITS,
    seed: SeedOption = DEMO_SEED,
    db: DbOption = None,
) -> None:
    """Simulate an online run of the bundled station against the human alone, and report it.

    Each kit is shown as it ends (on stderr), then the summary (on stdout); the report is
    written to the folder."""
    from cokitting.cli.console import KitLog, err, out, summary_table
    from cokitting.execution import Mode
    from cokitting.report import write_run_report
    from cokitting.simulation import run_with_baseline
    from cokitting.station import default_station

    station = default_station()
    orders = station.orders(kits, seed)
    err.print(
        f"Online simulation of the {station.name} station: {kits} kits of "
        f"{sum(map(len, orders))} objects, alpha {station.alpha:g}, seed {seed}",
        soft_wrap=True,
    )
    with opened_store(db, write=True) as store:
        recorded = run_with_baseline(
            station,
            Mode.ONLINE,
            orders=orders,
            seed=seed,
            store=store,
            observer=KitLog(err, kits),
        )
        assert recorded.run_id is not None
        out.print(
            summary_table(
                f"run {recorded.run_id} against the human alone (run {recorded.baseline_id})",
                recorded.result.metrics,
                recorded.baseline.metrics,
            )
        )
        path = write_run_report(store, recorded.run_id, out_dir / f"run-{recorded.run_id}.html")
    out.print(f"report: {path}  (runs stored in {store.shown_url})")
