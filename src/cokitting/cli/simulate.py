"""`cokit simulate`, `cokit study alpha|experiment`, `cokit runs` and `cokit report`."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from cokitting.cli.app import app, err, fail, out
from cokitting.execution import INDICES, HumanRemaining, KitMetrics, Mode, change_percent
from cokitting.report import alpha_report, experiment_report, write_run_report
from cokitting.simulation.alpha_study import ALPHAS, KIT_SIZES, KITS_PER_SIZE, alpha_study
from cokitting.simulation.console import KitLog, summary_table
from cokitting.simulation.experiment import BASELINE, CYCLES, MIN_OBJECTS, Experiment
from cokitting.simulation.experiment import experiment as run_experiment
from cokitting.simulation.recorded import run_with_baseline
from cokitting.simulation.run import SimulationResult
from cokitting.station import Station, StationError, load_station
from cokitting.store import OpenMode, RunStore, StoreError

SHORT_LABELS = {"productivity": "Λ [obj/s]", "strain": "E", "cost": "Δ"}
ConfigArgument = Annotated[
    Path | None,
    typer.Argument(help="Station file (YAML); without one, the bundled default station."),
]
DbOption = Annotated[
    str | None,
    typer.Option("--db", help="Database URL; default $COKIT_DB, else sqlite:///cokit-runs.db."),
]
SeedOption = Annotated[
    int,
    typer.Option(min=0, max=2**63 - 1, help="Seed of the kits and the simulated agents."),
]
WorkersOption = Annotated[
    int | None, typer.Option(min=1, help="Processes to run on (default: every core).")
]


def _station(config: Path | None) -> Station:
    try:
        return load_station(config)
    except StationError as exc:
        fail(str(exc))


@contextmanager
def _store(url: str | None, mode: OpenMode = OpenMode.READ) -> Iterator[RunStore]:
    """The store, to read (it must exist) or to write (it is created if missing)."""
    try:
        store = RunStore(url, mode=mode)
    except StoreError as exc:
        fail(str(exc))
    try:
        yield store
    finally:
        store.close()


@contextmanager
def _maybe_store(url: str | None, enabled: bool) -> Iterator[RunStore | None]:
    if not enabled:
        yield None
        return
    with _store(url, OpenMode.WRITE) as store:
        yield store


def _print_wide(table: Table) -> None:
    """Print a table on stdout at least 150 columns wide, so that it never folds or cuts."""
    Console(highlight=False, soft_wrap=True, width=max(out.width, 150)).print(table)


def simulation_json(result: SimulationResult) -> dict[str, Any]:
    """The JSON of ``cokit simulate --json``: the indices, and every kit as executed."""
    metrics = result.metrics
    return {
        "metrics": {
            "productivity": metrics.productivity,
            "strain": metrics.strain,
            "cost": metrics.cost,
            "kits": [_kit_metrics(m) for m in metrics.kits],
        },
        "kits": [
            {
                "kit": kit.kit,
                "objects": list(kit.objects),
                "start": kit.start,
                "end": kit.end,
                "picks": [
                    {
                        "object": p.object,
                        "agent": p.agent.value,
                        "start": p.start,
                        "end": p.end,
                        "x": p.x,
                    }
                    for p in sorted(kit.picks, key=lambda p: (p.start, p.agent))
                ],
            }
            for kit in result.kits
        ],
    }


def _kit_metrics(m: KitMetrics) -> dict[str, Any]:
    return {
        "kit": m.kit,
        "productivity": m.productivity,
        "strain": m.strain,
        "cost": m.cost,
        "duration": m.duration,
    }


@app.command("simulate")
def simulate_command(
    config: ConfigArgument = None,
    *,
    mode: Annotated[Mode, typer.Option(help="Who decides: human alone, one plan, re-plans.")] = (
        Mode.ONLINE
    ),
    kits: Annotated[
        int | None, typer.Option(min=1, help="Kits to make (default: the station's).")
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
) -> None:
    """Simulate kits on a simulated clock, against the human alone; record the run."""
    station = _station(config)
    if report is not None and not store_runs:
        fail("--report needs the run store: drop --no-store")
    try:
        orders = station.orders(kits, seed)
    except ValueError as exc:
        fail(f"--kits: {exc}")
    log = KitLog(err, len(orders))
    with _maybe_store(db, store_runs) as store:
        try:
            recorded = run_with_baseline(
                station,
                mode,
                orders=orders,
                seed=seed,
                human_remaining=human_remaining,
                store=store,
                observer=log,
            )
        except KeyboardInterrupt:
            err.print("interrupted: the run keeps what it recorded")
            raise typer.Exit(130) from None
        if report is not None and store is not None and recorded.run_id is not None:
            write_run_report(store, recorded.run_id, report)
    if as_json:
        print(json.dumps(simulation_json(recorded.result)))
        return
    baseline = None if mode == Mode.HUMAN else recorded.baseline.metrics
    title = f"{mode.value} simulation of {station.name}: {len(orders)} kits, seed {seed}"
    out.print(summary_table(title, recorded.result.metrics, baseline))
    if store is not None:
        baseline_note = (
            "" if recorded.baseline_id is None else f" (baseline run {recorded.baseline_id})"
        )
        out.print(f"run {recorded.run_id}{baseline_note} in {store.url}")
    if report is not None:
        out.print(f"report: {report}")


@app.command("runs")
def runs_command(
    db: DbOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON object per run.")] = False,
) -> None:
    """List the stored runs, newest first."""
    with _store(db) as store:
        runs = store.runs()
    if as_json:
        for r in runs:
            print(
                json.dumps(
                    {
                        "id": r.id,
                        "created_at": r.created_at.isoformat(),
                        "kind": r.kind,
                        "mode": r.mode,
                        "station": r.station,
                        "seed": r.seed,
                        "label": r.label,
                        "status": r.status,
                        "kits": r.kits,
                        "baseline": r.baseline_id,
                        "metrics": r.metrics,
                    }
                )
            )
        return
    table = Table(title=f"{len(runs)} runs in {store.url}")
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
    _print_wide(table)


@app.command("report")
def report_command(
    run: Annotated[int, typer.Argument(help="The run's number (see cokit runs).")],
    db: DbOption = None,
    output: Annotated[
        Path | None, typer.Option("--out", help="The HTML file (default out/run-RUN.html).")
    ] = None,
) -> None:
    """Write the self-contained HTML report of a stored run."""
    path = output or Path("out") / f"run-{run}.html"
    with _store(db) as store:
        try:
            write_run_report(store, run, path)
        except StoreError as exc:
            fail(str(exc))
    out.print(f"report: {path}")


study_app = typer.Typer(help="The studies of chapter 5 on a station.", no_args_is_help=True)
app.add_typer(study_app, name="study")


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        fail(f"--sizes: {text!r} is not a comma-separated list of kit sizes")
    if not sizes or min(sizes) < 1:
        fail(f"--sizes: {text!r}: give kit sizes of at least 1")
    return sizes


@study_app.command("alpha")
def study_alpha_command(
    config: ConfigArgument = None,
    *,
    kits: Annotated[int, typer.Option(min=1, help="Random kits per kit size.")] = KITS_PER_SIZE,
    sizes: Annotated[str, typer.Option(help="Kit sizes, comma-separated.")] = ",".join(
        map(str, KIT_SIZES)
    ),
    seed: SeedOption = 0,
    workers: WorkersOption = None,
    output: Annotated[Path, typer.Option("--out", help="Folder for the report and data.")] = Path(
        "out/study-alpha"
    ),
) -> None:
    """The alpha trade-off of thesis 5.2: Figs. 5.5-5.7 and Table 5.1 on a station."""
    station = _station(config)
    kit_sizes = _sizes(sizes)
    if max(kit_sizes) > len(station.objects):
        fail(
            f"--sizes: the station has {len(station.objects)} objects, fewer than {max(kit_sizes)}"
        )
    started = time.perf_counter()
    try:
        study = alpha_study(
            station, kits=kits, sizes=kit_sizes, seed=seed, workers=workers, console=err
        )
    except KeyboardInterrupt:
        # the study plans first schedules and executes none: it has no run for the store
        err.print(f"interrupted: nothing written to {output}")
        raise typer.Exit(130) from None
    except BrokenProcessPool:
        fail(f"a worker process died (killed, or out of memory): nothing written to {output}", 1)
    seconds = time.perf_counter() - started
    output.mkdir(parents=True, exist_ok=True)
    page = output / "alpha-study.html"
    page.write_text(alpha_report(study, seconds), encoding="utf-8")
    data = output / "alpha-study.json"
    data.write_text(
        json.dumps(
            {
                "station": study.station,
                "seed": study.seed,
                "alphas": list(study.alphas),
                "points": [
                    {
                        "size": p.size,
                        "kit": p.kit,
                        "alpha": p.alpha,
                        "makespan": p.makespan,
                        "strain": p.strain,
                        "objective": p.objective,
                        "status": p.status,
                        "solve_seconds": p.solve_seconds,
                        "baseline_makespan": p.baseline_makespan,
                        "baseline_strain": p.baseline_strain,
                    }
                    for p in study.points
                ],
            }
        ),
        encoding="utf-8",
    )
    table = Table(title=f"average improvement over the human alone ({kits} kits per size)")
    table.add_column("alpha", justify="right")
    for size in study.sizes:
        table.add_column(f"{size}: makespan", justify="right")
        table.add_column(f"{size}: strain", justify="right")
    rows = {size: study.mean_improvements(size) for size in study.sizes}
    for k, alpha in enumerate(ALPHAS):
        cells = [f"{alpha:g}"]
        for size in study.sizes:
            _, makespan, strain = rows[size][k]
            cells += [f"{makespan:+.1f} %", f"{strain:+.1f} %"]
        table.add_row(*cells)
    _print_wide(table)
    kit = study.table_kit
    kit_table = Table(title=f"one kit ({' '.join(o.id for o in kit.objects)}), as Table 5.1")
    for column in ("alpha", "makespan [s]", "total strain"):
        kit_table.add_column(column, justify="right")
    kit_table.add_row("human alone", f"{kit.baseline.makespan:.2f}", f"{kit.baseline.strain:g}")
    for alpha, schedule in kit.plans:
        kit_table.add_row(f"{alpha:g}", f"{schedule.makespan:.2f}", f"{schedule.strain:g}")
    _print_wide(kit_table)
    out.print(f"{study.solves} schedules in {seconds:.1f} s; report: {page}; data: {data}")


@study_app.command("experiment")
def study_experiment_command(
    config: ConfigArgument = None,
    *,
    cycles: Annotated[int, typer.Option(min=1, help="Kitting cycles.")] = CYCLES,
    objects: Annotated[
        int, typer.Option(min=1, help="Objects to pick per cycle, at least.")
    ] = MIN_OBJECTS,
    seed: SeedOption = 0,
    workers: WorkersOption = None,
    db: DbOption = None,
    store_runs: Annotated[
        bool, typer.Option("--store/--no-store", help="Record every run in the store.")
    ] = True,
    output: Annotated[Path, typer.Option("--out", help="Folder for the report.")] = Path(
        "out/study-experiment"
    ),
) -> None:
    """The experiment of thesis 5.3: online vs offline vs human-only, Figs. 5.9 and 5.10."""
    station = _station(config)
    with _maybe_store(db, store_runs) as store:
        url = None if store is None else store.url  # checked here; each worker writes to it
    started = time.perf_counter()
    try:
        result = run_experiment(
            station,
            cycles=cycles,
            min_objects=objects,
            seed=seed,
            workers=workers,
            console=err,
            store=url,
        )
    except KeyboardInterrupt:
        kept = "" if url is None else f"; {url} keeps every run as far as it went"
        err.print(f"interrupted{kept}")
        raise typer.Exit(130) from None
    except BrokenProcessPool:
        kept = "" if url is None else f"; the runs it was making are marked failed in {url}"
        fail(f"a worker process died (killed, or out of memory){kept}", status=1)
    seconds = time.perf_counter() - started
    run_ids = {(r.cycle, r.variant): r.run_id for r in result.runs if r.run_id is not None}
    output.mkdir(parents=True, exist_ok=True)
    page = output / "experiment.html"
    page.write_text(experiment_report(result, run_ids, seconds), encoding="utf-8")
    _print_wide(_variants_table(result))
    out.print(f"{len(result.runs)} runs in {seconds:.1f} s; report: {page}")


def _variants_table(result: Experiment) -> Table:
    """Each variant's indices over every kit of every cycle, and their change from human-only."""
    base = result.metrics(BASELINE)
    kits = len(base.kits)
    table = Table(title=f"{result.cycles} cycles, {kits} kits, against the human alone")
    table.add_column("variant")
    for index in INDICES:
        table.add_column(SHORT_LABELS[index], justify="right")
        table.add_column("change", justify="right")
    table.add_column("Δ median", justify="right")
    table.add_column("T̄ vs first plan", justify="right")
    for name in result.variant_names:
        m = result.metrics(name)
        cells = [name]
        for index in INDICES:
            change = change_percent(m.mean(index), base.mean(index))
            cells += [f"{m.mean(index):.4f}", f"{change:+.1f} %"]
        cells += [f"{m.spread('cost').median:.4f}", f"{result.overrun(name):+.1f} %"]
        table.add_row(*cells)
    return table
