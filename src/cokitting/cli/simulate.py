"""`cokit simulate`, `cokit runs` and `cokit report`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cokitting.bounds import MAX_KITS
from cokitting.cli.app import (
    DbOption,
    SeedOption,
    StationArgument,
    commands,
    fail,
    maybe_store,
    opened_store,
    station_of,
)
from cokitting.cli.worker import DurationsOption, WorkerModelOption
from cokitting.execution import HumanRemaining, Mode
from cokitting.signals import exit_status


@commands.command("simulate")
def simulate_command(
    station_file: StationArgument = None,
    *,
    mode: Annotated[Mode, typer.Option(help="Who decides: human alone, one plan, re-plans.")] = (
        Mode.ONLINE
    ),
    kits: Annotated[
        int | None, typer.Option(min=1, max=MAX_KITS, help="Kits to make (default: the station's).")
    ] = None,
    seed: SeedOption = 0,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the indices and kits as one JSON object.")
    ] = False,
    human_remaining: Annotated[
        HumanRemaining | None,
        typer.Option(help="The human's remaining time at robot re-plans (default: station's)."),
    ] = None,
    db: DbOption = None,
    store_runs: Annotated[
        bool, typer.Option("--store/--no-store", help="Record the run in the store.")
    ] = True,
    report: Annotated[
        Path | None, typer.Option(help="Also write the run's HTML report to this file.")
    ] = None,
    durations: DurationsOption = None,
    worker_model: WorkerModelOption = None,
) -> None:
    """Simulate kits on a simulated clock, against the human alone; record the run."""
    from cokitting.cli.console import KitLog, err, out, summary_table
    from cokitting.cli.worker import chosen_durations, model_to_start_from
    from cokitting.execution import PlanDurations
    from cokitting.learning import document
    from cokitting.report import write_run_report
    from cokitting.simulation import run_with_baseline

    station = station_of(station_file)
    if report is not None and not store_runs:
        fail("--report needs the run store: drop --no-store")
    plans = chosen_durations(station, durations, worker_model)
    try:
        orders = station.orders(kits, seed)
    except ValueError as exc:
        fail(f"--kits: {exc}")
    log = KitLog(err, len(orders))
    with maybe_store(db, store_runs) as store:
        learned, started_from = None, None
        if plans == PlanDurations.LEARNED and mode != Mode.HUMAN:
            learned, from_file = model_to_start_from(station, store, worker_model)
            if from_file is not None:
                started_from = document(learned, from_file.worker, from_file.station)
        try:
            recorded = run_with_baseline(
                station,
                mode,
                orders=orders,
                seed=seed,
                human_remaining=human_remaining,
                store=store,
                observer=log,
                durations=plans,
                learned_from=learned,
                worker_model=started_from,
            )
        except KeyboardInterrupt as interrupt:
            err.print("interrupted: the run keeps what it recorded")
            raise typer.Exit(exit_status(interrupt)) from None
        if report is not None and store is not None and recorded.run_id is not None:
            write_run_report(store, recorded.run_id, report)
    if as_json:
        print(recorded.result.to_json())
        return
    baseline = None if mode == Mode.HUMAN else recorded.baseline.metrics
    title = f"{mode.value} simulation of {station.name}: {len(orders)} kits, seed {seed}"
    out.print(summary_table(title, recorded.result.metrics, baseline))
    if store is not None:
        baseline_note = (
            "" if recorded.baseline_id is None else f" (baseline run {recorded.baseline_id})"
        )
        out.print(f"run {recorded.run_id}{baseline_note} in {store.shown_url}")
    if report is not None:
        out.print(f"report: {report}")


@commands.command("runs")
def runs_command(
    db: DbOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object per run.")] = False,
) -> None:
    """List the stored runs, newest first."""
    from rich.table import Table

    from cokitting.cli.console import print_wide

    with opened_store(db) as store:
        runs = store.runs()
    if as_json:
        for r in runs:
            print(r.to_json())
        return
    table = Table(title=f"{len(runs)} runs in {store.shown_url}")
    for column in ("run", "created", "kind", "mode", "label", "seed", "status", "kits"):
        table.add_column(column, justify="right" if column in ("run", "seed", "kits") else "left")
    for column in ("Λ", "E", "Δ", "base"):
        table.add_column(column, justify="right")
    for r in runs:
        m = r.metrics
        table.add_row(
            str(r.id),
            r.created_at.strftime("%m-%d %H:%M"),
            r.kind,
            r.mode,
            r.label,
            "—" if r.seed is None else str(r.seed),
            r.status,
            str(r.kits),
            *(f"{m[i]:.3f}" if i in m else "—" for i in ("productivity", "strain", "cost")),
            "—" if r.baseline_id is None else str(r.baseline_id),
        )
    print_wide(table)


@commands.command("report")
def report_command(
    run: Annotated[int, typer.Argument(help="The run's number (see cokit runs).")],
    db: DbOption = None,
    output: Annotated[
        Path | None, typer.Option("--out", help="The HTML file (default out/run-RUN.html).")
    ] = None,
) -> None:
    """Write the self-contained HTML report of a stored run."""
    from cokitting.cli.console import out
    from cokitting.report import write_run_report

    path = output or Path("out") / f"run-{run}.html"
    with opened_store(db) as store:  # a run not in it fails the command there
        write_run_report(store, run, path)
    out.print(f"report: {path}")
