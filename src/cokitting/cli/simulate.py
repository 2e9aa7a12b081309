"""`cokit simulate`, `cokit study alpha|experiment|worker`, `cokit runs` and `cokit report`."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cokitting.bounds import MAX_KIT_OBJECTS, MAX_KITS
from cokitting.cli.app import (
    ClusterOption,
    DbOption,
    SeedOption,
    StationArgument,
    WorkersOption,
    command_group,
    commands,
    fail,
    maybe_store,
    old_spellings,
    opened_store,
    station_of,
)
from cokitting.cli.worker import DurationsOption, WorkerModelOption
from cokitting.execution import HumanRemaining, Mode
from cokitting.signals import exit_status
from cokitting.simulation.alpha_study import KIT_SIZES, KITS_PER_SIZE
from cokitting.simulation.experiment import CYCLES, MIN_OBJECTS
from cokitting.simulation.layout_study import EVALUATIONS, POPULATION
from cokitting.simulation.layout_study import SEEDS as LAYOUT_SEEDS
from cokitting.simulation.worker_study import KITS, SEEDS

if TYPE_CHECKING:
    from rich.table import Table

    from cokitting.simulation.experiment import Experiment
    from cokitting.simulation.layout_study import LayoutStudy
    from cokitting.simulation.worker_study import WorkerStudy

SHORT_LABELS = {"productivity": "Λ [obj/s]", "strain": "E", "cost": "Δ"}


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
        out.print(f"run {recorded.run_id}{baseline_note} in {store.url}")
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
    from cokitting.store import StoreError

    path = output or Path("out") / f"run-{run}.html"
    with opened_store(db) as store:
        try:
            write_run_report(store, run, path)
        except StoreError as exc:
            fail(str(exc))
    out.print(f"report: {path}")


study_app = command_group(
    name="study", help="The studies of chapter 5 on a station.", no_args_is_help=True
)


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        fail(f"--sizes: {text!r} is not a comma-separated list of kit sizes")
    if not sizes or min(sizes) < 1 or max(sizes) > MAX_KIT_OBJECTS:
        fail(f"--sizes: {text!r}: give kit sizes from 1 to {MAX_KIT_OBJECTS}")
    return sizes


@study_app.command("alpha", cls=old_spellings({"--out": "--out-dir"}))
def study_alpha_command(
    station_file: StationArgument = None,
    *,
    kits: Annotated[
        int, typer.Option(min=1, max=MAX_KITS, help="Random kits per kit size.")
    ] = KITS_PER_SIZE,
    sizes: Annotated[str, typer.Option(help="Kit sizes, comma-separated.")] = ",".join(
        map(str, KIT_SIZES)
    ),
    seed: SeedOption = 0,
    cluster: ClusterOption = "local",
    workers: WorkersOption = None,
    out_dir: Annotated[
        Path, typer.Option("--out-dir", help="Folder for the report and data.")
    ] = Path("out/study-alpha"),
) -> None:
    """The alpha trade-off of thesis 5.2: Figs. 5.5-5.7 and Table 5.1 on a station."""
    from rich.table import Table

    from cokitting.cli.cluster import study_runner, study_stops
    from cokitting.cli.console import out, print_wide, progress_bar
    from cokitting.report import alpha_report
    from cokitting.simulation.alpha_study import ALPHAS, alpha_study

    station = station_of(station_file)
    kit_sizes = _sizes(sizes)
    if max(kit_sizes) > len(station.objects):
        fail(
            f"--sizes: the station has {len(station.objects)} objects, fewer than {max(kit_sizes)}"
        )
    started = time.perf_counter()
    label = f"alpha study: {kits * len(kit_sizes)} kits × {len(ALPHAS)} alphas"
    # the study plans first schedules and executes none: it has no run for the store
    with (
        study_stops(unwritten=out_dir),
        study_runner(cluster, workers) as runner,
        progress_bar(label, transient=False) as progress,
    ):
        study = alpha_study(
            station, kits=kits, sizes=kit_sizes, seed=seed, runner=runner, progress=progress
        )
    seconds = time.perf_counter() - started
    out_dir.mkdir(parents=True, exist_ok=True)
    page = out_dir / "alpha-study.html"
    page.write_text(alpha_report(study, seconds), encoding="utf-8")
    data = out_dir / "alpha-study.json"
    data.write_text(study.to_json(), encoding="utf-8")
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
    print_wide(table)
    kit = study.table_kit
    kit_table = Table(title=f"one kit ({' '.join(o.id for o in kit.objects)}), as Table 5.1")
    for column in ("alpha", "makespan [s]", "total strain"):
        kit_table.add_column(column, justify="right")
    kit_table.add_row("human alone", f"{kit.baseline.makespan:.2f}", f"{kit.baseline.strain:g}")
    for alpha, schedule in kit.plans:
        kit_table.add_row(f"{alpha:g}", f"{schedule.makespan:.2f}", f"{schedule.strain:g}")
    print_wide(kit_table)
    out.print(f"{study.solves} schedules in {seconds:.1f} s; report: {page}; data: {data}")


@study_app.command("experiment", cls=old_spellings({"--out": "--out-dir"}))
def study_experiment_command(
    station_file: StationArgument = None,
    *,
    cycles: Annotated[int, typer.Option(min=1, max=MAX_KITS, help="Kitting cycles.")] = CYCLES,
    objects: Annotated[
        int, typer.Option(min=1, max=MAX_KIT_OBJECTS, help="Objects to pick per cycle, at least.")
    ] = MIN_OBJECTS,
    seed: SeedOption = 0,
    cluster: ClusterOption = "local",
    workers: WorkersOption = None,
    db: DbOption = None,
    store_runs: Annotated[
        bool, typer.Option("--store/--no-store", help="Record every run in the store.")
    ] = True,
    out_dir: Annotated[Path, typer.Option("--out-dir", help="Folder for the report.")] = Path(
        "out/study-experiment"
    ),
    durations: DurationsOption = None,
) -> None:
    """The experiment of thesis 5.3: online vs offline vs human-only, Figs. 5.9 and 5.10.
    With learned durations, each cycle's plans learn from its own picks, from nominal."""
    from cokitting.cli.cluster import study_runner, study_stops
    from cokitting.cli.console import out, print_wide, progress_bar
    from cokitting.report import experiment_report
    from cokitting.simulation.experiment import VARIANTS
    from cokitting.simulation.experiment import experiment as run_experiment

    station = station_of(station_file)
    with maybe_store(db, store_runs) as store:
        url = None if store is None else store.url  # checked here; each worker writes to it
    started = time.perf_counter()
    label = f"experiment: {cycles} cycles × {len(VARIANTS)} variants"
    with (
        study_stops(url),
        study_runner(cluster, workers, store=url) as runner,
        progress_bar(label, transient=False) as progress,
    ):
        result = run_experiment(
            station,
            cycles=cycles,
            min_objects=objects,
            seed=seed,
            runner=runner,
            progress=progress,
            store=url,
            durations=durations,
        )
    seconds = time.perf_counter() - started
    run_ids = {(r.cycle, r.variant): r.run_id for r in result.runs if r.run_id is not None}
    out_dir.mkdir(parents=True, exist_ok=True)
    page = out_dir / "experiment.html"
    page.write_text(experiment_report(result, run_ids, seconds), encoding="utf-8")
    print_wide(_variants_table(result))
    out.print(f"{len(result.runs)} runs in {seconds:.1f} s; report: {page}")


def _variants_table(result: Experiment) -> Table:
    """Each variant's indices over every kit of every cycle, and their change from human-only."""
    from rich.table import Table

    from cokitting.execution import INDICES, change_percent
    from cokitting.simulation.experiment import BASELINE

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


@study_app.command("worker")
def study_worker_command(
    station_file: StationArgument = None,
    *,
    profile: Annotated[
        list[str] | None,
        typer.Option(
            "--profile",
            help="A simulated worker profile (nominal, typical, novice, tiring); repeat it "
            "for several (default: all).",
        ),
    ] = None,
    kits: Annotated[int, typer.Option(min=1, max=MAX_KITS, help="Kits per shift.")] = KITS,
    seeds: Annotated[
        int, typer.Option(min=1, max=MAX_KITS, help="Shifts per profile, one per seed.")
    ] = SEEDS,
    seed: SeedOption = 0,
    cluster: ClusterOption = "local",
    workers: WorkersOption = None,
    db: DbOption = None,
    store_runs: Annotated[
        bool, typer.Option("--store/--no-store", help="Record every run in the store.")
    ] = True,
    out_dir: Annotated[
        Path, typer.Option("--out-dir", help="Folder for the report and data.")
    ] = Path("out/study-worker"),
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the indices and the convergence as JSON.")
    ] = False,
) -> None:
    """What plans that learn the worker buy: every variant of nominal and learned durations,
    online and offline, for each simulated worker profile."""
    import json

    from cokitting.cli.cluster import study_runner, study_stops
    from cokitting.cli.console import out, print_wide, progress_bar
    from cokitting.report import worker_report
    from cokitting.simulation.worker_study import PROFILES, VARIANTS, worker_study
    from cokitting.station.profiles import HUMAN_PROFILES

    station = station_of(station_file)
    profiles = tuple(dict.fromkeys(profile or PROFILES))
    unknown = [p for p in profiles if p not in HUMAN_PROFILES]
    if unknown:
        fail(f"--profile: unknown {', '.join(unknown)}; bundled: {', '.join(HUMAN_PROFILES)}")
    with maybe_store(db, store_runs) as store:
        url = None if store is None else store.url
    started = time.perf_counter()
    label = f"worker study: {len(profiles)} profiles × {seeds} seeds × {len(VARIANTS)} variants"
    with (
        study_stops(url),
        study_runner(cluster, workers, store=url) as runner,
        progress_bar(label, transient=False) as progress,
    ):
        study = worker_study(
            station,
            profiles=profiles,
            kits=kits,
            seeds=seeds,
            seed=seed,
            runner=runner,
            progress=progress,
            store=url,
        )
    seconds = time.perf_counter() - started
    run_ids = {(r.cycle, r.variant): r.run_id for r in study.runs if r.run_id is not None}
    out_dir.mkdir(parents=True, exist_ok=True)
    page = out_dir / "worker-study.html"
    page.write_text(worker_report(study, run_ids, seconds), encoding="utf-8")
    data = out_dir / "worker-study.json"
    results = study.to_json()
    data.write_text(json.dumps(results), encoding="utf-8")
    if as_json:
        print(json.dumps(results))
        return
    print_wide(_worker_table(study))
    out.print(f"{len(study.runs)} runs in {seconds:.1f} s; report: {page}; data: {data}")


def _worker_table(study: WorkerStudy) -> Table:
    """Per profile and variant the indices, against offline on nominal durations, and how
    far the learned durations were from the worker after 30 kits."""
    from rich.table import Table

    from cokitting.execution import INDICES, change_percent
    from cokitting.simulation.worker_study import CONVERGING

    table = Table(title=f"{study.kits} kits per shift, against offline-nominal")
    table.add_column("profile")
    table.add_column("variant")
    for index in INDICES:
        table.add_column(SHORT_LABELS[index], justify="right")
        table.add_column("change", justify="right")
    table.add_column("D^h error at kit 30", justify="right")
    for profile in study.profiles:
        base = study.metrics(profile, "offline-nominal")
        errors = study.convergence(profile)
        for name in study.variant_names:
            m = study.metrics(profile, name)
            cells = [profile, name]
            for index in INDICES:
                change = change_percent(m.mean(index), base.mean(index))
                cells += [f"{m.mean(index):.4f}", f"{change:+.1f} %"]
            error = ""
            if name == CONVERGING and errors:
                error = f"{100 * errors[min(30, len(errors)) - 1]:.1f} %"
            table.add_row(*cells, error)
    return table


@study_app.command("layout")
def study_layout_command(
    station_file: StationArgument = None,
    *,
    evaluations: Annotated[
        int, typer.Option(min=2, help="Layouts to evaluate, at most (the station's among them).")
    ] = EVALUATIONS,
    time_budget: Annotated[
        float | None,
        typer.Option(min=0, help="Seconds: no batch of layouts starts after them."),
    ] = None,
    seeds: Annotated[int, typer.Option(min=1, help="Seeds each layout is run on.")] = LAYOUT_SEEDS,
    kits: Annotated[
        int | None, typer.Option(min=1, help="Kits per seed (default: the station's).")
    ] = None,
    population: Annotated[
        int, typer.Option(min=2, help="Layouts evaluated at a time (a batch).")
    ] = POPULATION,
    seed: SeedOption = 0,
    cluster: ClusterOption = "local",
    workers: WorkersOption = None,
    out_dir: Annotated[
        Path, typer.Option("--out-dir", help="Folder for the report, data and station file.")
    ] = Path("out/study-layout"),
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the indices and the best layout as JSON.")
    ] = False,
) -> None:
    """Where on the rack each object should sit: a search of the station's layouts, each
    scored by simulating its kit orders online; the best written as a station file."""
    import json

    from cokitting.cli.cluster import study_runner, study_stops
    from cokitting.cli.console import out, print_wide, progress_bar
    from cokitting.report import layout_report
    from cokitting.simulation.layout_study import layout_study
    from cokitting.station import station_text

    station = station_of(station_file)
    if not station.rack.slots:
        fail(f"{station_file or 'the station'}: rack.slots: the rack lists no slots to search")
    if kits is not None and station.kits.orders is not None and kits > len(station.kits.orders):
        fail(f"--kits: the station lists {len(station.kits.orders)} kits, not {kits}")
    started = time.perf_counter()
    label = f"layout study: {evaluations} layouts × {seeds} seeds"
    with (
        study_stops(unwritten=out_dir),
        study_runner(cluster, workers) as runner,
        progress_bar(label, transient=False) as progress,
    ):
        study = layout_study(
            station,
            evaluations=evaluations,
            time_budget=time_budget,
            seeds=seeds,
            kits=kits,
            population=population,
            seed=seed,
            runner=runner,
            progress=progress,
        )
    seconds = time.perf_counter() - started
    out_dir.mkdir(parents=True, exist_ok=True)
    written = out_dir / "layout.yaml"
    heading = (
        f"Station {station.name} with the best layout `cokit study layout` found: "
        f"{study.evaluations} layouts, {seeds} seeds of {study.kits} kits, seed {seed}.\n"
        f"Objects moved: {', '.join(study.moved) or 'none'}."
    )
    written.write_text(station_text(study.best, heading), encoding="utf-8")
    page = out_dir / "layout-study.html"
    page.write_text(layout_report(study, seconds, str(written)), encoding="utf-8")
    data = out_dir / "layout-study.json"
    results = study.to_json()
    data.write_text(json.dumps(results), encoding="utf-8")
    if as_json:
        print(json.dumps(results))
        return
    print_wide(_layout_table(study))
    out.print(
        f"{study.evaluations} layouts in {seconds:.1f} s (stopped by the {study.stopped_by}); "
        f"station file: {written}; report: {page}; data: {data}"
    )


def _layout_table(study: LayoutStudy) -> Table:
    """The station's layout and the best found, on the held-out seeds."""
    from rich.table import Table

    from cokitting.execution import INDICES, change_percent

    baseline, best = study.held_out
    table = Table(title=f"held-out seeds, {len(best.metrics.kits)} kits; moved: {len(study.moved)}")
    table.add_column("layout")
    for index in INDICES:
        table.add_column(SHORT_LABELS[index], justify="right")
        table.add_column("change", justify="right")
    for name, score in (("as given", baseline), ("best found", best)):
        cells = [name]
        for index in INDICES:
            value = score.metrics.mean(index)
            change = change_percent(value, baseline.metrics.mean(index))
            cells += [f"{value:.4f}", f"{change:+.1f} %"]
        table.add_row(*cells)
    return table
