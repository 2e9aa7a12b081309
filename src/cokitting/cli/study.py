"""`cokit study alpha|experiment|worker|layout`: the studies of chapter 5 on a station.

Every study runs in one frame (`study_frame`): where it stores its runs, how it stops, the
runner of its tasks, its progress bar and its time; and ends in one (`publish`): its files
written to ``--out-dir``, then its JSON or its tables and a line saying where they went.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from cokitting.bounds import MAX_KIT_OBJECTS, MAX_KITS
from cokitting.cli.app import (
    ClusterOption,
    DbOption,
    SeedOption,
    StationArgument,
    WorkersOption,
    command_group,
    fail,
    maybe_store,
    old_spellings,
    station_of,
)
from cokitting.cli.worker import DurationsOption
from cokitting.execution.indices import INDEX_SYMBOLS, INDICES
from cokitting.simulation.defaults import (
    ALPHA_KIT_SIZES,
    ALPHA_KITS_PER_SIZE,
    EXPERIMENT_CYCLES,
    EXPERIMENT_MIN_OBJECTS,
    LAYOUT_EVALUATIONS,
    LAYOUT_POPULATION,
    LAYOUT_SEEDS,
    WORKER_KITS,
    WORKER_SEEDS,
)

if TYPE_CHECKING:
    from rich.table import Table

    from cokitting.execution import RunMetrics
    from cokitting.simulation.alpha_study import AlphaStudy
    from cokitting.simulation.cluster import TaskRunner
    from cokitting.simulation.experiment import Experiment
    from cokitting.simulation.layout_study import LayoutStudy
    from cokitting.simulation.worker_study import WorkerStudy

#: Whether a study records its runs in the store (the experiment's and the worker study's).
StoreRunsOption = Annotated[
    bool, typer.Option("--store/--no-store", help="Record every run in the store.")
]

study_app = command_group(
    name="study", help="The studies of chapter 5 on a station.", no_args_is_help=True
)


def _index_columns(table: Table) -> None:
    """Each index's mean and its change against a baseline, two columns each."""
    for index in INDICES:
        table.add_column(INDEX_SYMBOLS[index], justify="right")
        table.add_column("change", justify="right")


def _index_cells(metrics: RunMetrics, base: RunMetrics) -> list[str]:
    """A row's cells under `_index_columns`."""
    from cokitting.execution import change_percent

    cells = []
    for index in INDICES:
        value = metrics.mean(index)
        cells += [f"{value:.4f}", f"{change_percent(value, base.mean(index)):+.1f} %"]
    return cells


# -- the frame every study runs in ---------------------------------------------------------


def store_url(db: str | None, store_runs: bool) -> str | None:
    """The URL of the run store the study's workers write to, checked here; None when the
    study is told not to store."""
    with maybe_store(db, store_runs) as store:
        return None if store is None else store.url


@dataclass
class StudyFrame:
    """What a study is run with: the runner of its tasks and its progress callback; once the
    frame is closed, the seconds the study took."""

    runner: TaskRunner
    progress: Callable[[int, int], None]
    seconds: float = 0.0


@contextmanager
def study_frame(
    label: str,
    cluster: str,
    workers: int | None,
    *,
    store: str | None = None,
    unwritten: Path | None = None,
) -> Iterator[StudyFrame]:
    """Run the block as a study named ``label``: on the runner ``--cluster`` names, with a
    progress bar, stopped as `study_stops` says (``store``: the URL its runs are recorded
    in; ``unwritten``: the folder a study that records no runs leaves unwritten), timed."""
    from cokitting.cli.cluster import study_runner, study_stops
    from cokitting.cli.console import progress_bar

    started = time.perf_counter()
    with (
        study_stops(store, unwritten=unwritten),
        study_runner(cluster, workers, store=store) as runner,
        progress_bar(label, transient=False) as progress,
    ):
        frame = StudyFrame(runner, progress)
        yield frame
    frame.seconds = time.perf_counter() - started


def publish(
    out_dir: Path,
    files: Mapping[str, str],
    *,
    tables: Callable[[], Sequence[Table]],
    summary: str,
    data: Any = None,
) -> None:
    """Write ``files`` (name: text) into ``out_dir``, in order; then print ``data`` as JSON
    if given, else the ``tables`` and the ``summary`` line."""
    from cokitting.cli.console import out, print_wide

    out_dir.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (out_dir / name).write_text(text, encoding="utf-8")
    if data is not None:
        print(json.dumps(data))
        return
    for table in tables():
        print_wide(table)
    out.print(summary)


# -- the studies ----------------------------------------------------------------------------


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
    ] = ALPHA_KITS_PER_SIZE,
    sizes: Annotated[str, typer.Option(help="Kit sizes, comma-separated.")] = ",".join(
        map(str, ALPHA_KIT_SIZES)
    ),
    seed: SeedOption = 0,
    cluster: ClusterOption = "local",
    workers: WorkersOption = None,
    out_dir: Annotated[
        Path, typer.Option("--out-dir", help="Folder for the report and data.")
    ] = Path("out/study-alpha"),
) -> None:
    """The alpha trade-off of thesis 5.2: Figs. 5.5-5.7 and Table 5.1 on a station."""
    from cokitting.report import alpha_report
    from cokitting.simulation.alpha_study import ALPHAS, alpha_study

    station = station_of(station_file)
    kit_sizes = _sizes(sizes)
    if max(kit_sizes) > len(station.objects):
        fail(
            f"--sizes: the station has {len(station.objects)} objects, fewer than {max(kit_sizes)}"
        )
    label = f"alpha study: {kits * len(kit_sizes)} kits × {len(ALPHAS)} alphas"
    # the study plans first schedules and executes none: it has no run for the store
    with study_frame(label, cluster, workers, unwritten=out_dir) as frame:
        study = alpha_study(
            station,
            kits=kits,
            sizes=kit_sizes,
            seed=seed,
            runner=frame.runner,
            progress=frame.progress,
        )
    page, data = out_dir / "alpha-study.html", out_dir / "alpha-study.json"
    publish(
        out_dir,
        {page.name: alpha_report(study, frame.seconds), data.name: study.to_json()},
        tables=lambda: _alpha_tables(study, kits),
        summary=f"{study.solves} schedules in {frame.seconds:.1f} s; report: {page}; data: {data}",
    )


def _alpha_tables(study: AlphaStudy, kits: int) -> list[Table]:
    """The mean improvement per alpha and kit size, and one kit's plans as Table 5.1."""
    from rich.table import Table

    from cokitting.report.studies import improvements

    table = Table(title=f"average improvement over the human alone ({kits} kits per size)")
    headers, rows = improvements(study)
    for header in headers:
        table.add_column(header, justify="right")
    for row in rows:
        table.add_row(*row)
    kit = study.table_kit
    kit_table = Table(title=f"one kit ({' '.join(o.id for o in kit.objects)}), as Table 5.1")
    for column in ("alpha", "makespan [s]", "total strain"):
        kit_table.add_column(column, justify="right")
    kit_table.add_row("human alone", f"{kit.baseline.makespan:.2f}", f"{kit.baseline.strain:g}")
    for alpha, schedule in kit.plans:
        kit_table.add_row(f"{alpha:g}", f"{schedule.makespan:.2f}", f"{schedule.strain:g}")
    return [table, kit_table]


@study_app.command("experiment", cls=old_spellings({"--out": "--out-dir"}))
def study_experiment_command(
    station_file: StationArgument = None,
    *,
    cycles: Annotated[
        int, typer.Option(min=1, max=MAX_KITS, help="Kitting cycles.")
    ] = EXPERIMENT_CYCLES,
    objects: Annotated[
        int, typer.Option(min=1, max=MAX_KIT_OBJECTS, help="Objects to pick per cycle, at least.")
    ] = EXPERIMENT_MIN_OBJECTS,
    seed: SeedOption = 0,
    cluster: ClusterOption = "local",
    workers: WorkersOption = None,
    db: DbOption = None,
    store_runs: StoreRunsOption = True,
    out_dir: Annotated[Path, typer.Option("--out-dir", help="Folder for the report.")] = Path(
        "out/study-experiment"
    ),
    durations: DurationsOption = None,
) -> None:
    """The experiment of thesis 5.3: online vs offline vs human-only, Figs. 5.9 and 5.10.
    With learned durations, each cycle's plans learn from its own picks, from nominal."""
    from cokitting.report import experiment_report
    from cokitting.simulation.experiment import VARIANTS
    from cokitting.simulation.experiment import experiment as run_experiment

    station = station_of(station_file)
    url = store_url(db, store_runs)  # checked here; each worker writes to it
    label = f"experiment: {cycles} cycles × {len(VARIANTS)} variants"
    with study_frame(label, cluster, workers, store=url) as frame:
        result = run_experiment(
            station,
            cycles=cycles,
            min_objects=objects,
            seed=seed,
            runner=frame.runner,
            progress=frame.progress,
            store=url,
            durations=durations,
        )
    run_ids = {(r.cycle, r.variant): r.run_id for r in result.runs if r.run_id is not None}
    page = out_dir / "experiment.html"
    publish(
        out_dir,
        {page.name: experiment_report(result, run_ids, frame.seconds)},
        tables=lambda: [_variants_table(result)],
        summary=f"{len(result.runs)} runs in {frame.seconds:.1f} s; report: {page}",
    )


def _variants_table(result: Experiment) -> Table:
    """Each variant's indices over every kit of every cycle, and their change from human-only."""
    from rich.table import Table

    from cokitting.simulation.experiment import BASELINE

    base = result.metrics(BASELINE)
    kits = len(base.kits)
    table = Table(title=f"{result.cycles} cycles, {kits} kits, against the human alone")
    table.add_column("variant")
    _index_columns(table)
    table.add_column("Δ median", justify="right")
    table.add_column("T̄ vs first plan", justify="right")
    for name in result.variant_names:
        m = result.metrics(name)
        extra = [f"{m.spread('cost').median:.4f}", f"{result.overrun(name):+.1f} %"]
        table.add_row(name, *_index_cells(m, base), *extra)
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
    kits: Annotated[int, typer.Option(min=1, max=MAX_KITS, help="Kits per shift.")] = WORKER_KITS,
    seeds: Annotated[
        int, typer.Option(min=1, max=MAX_KITS, help="Shifts per profile, one per seed.")
    ] = WORKER_SEEDS,
    seed: SeedOption = 0,
    cluster: ClusterOption = "local",
    workers: WorkersOption = None,
    db: DbOption = None,
    store_runs: StoreRunsOption = True,
    out_dir: Annotated[
        Path, typer.Option("--out-dir", help="Folder for the report and data.")
    ] = Path("out/study-worker"),
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the indices and the convergence as JSON.")
    ] = False,
) -> None:
    """What plans that learn the worker buy: every variant of nominal and learned durations,
    online and offline, for each simulated worker profile."""
    from cokitting.report import worker_report
    from cokitting.simulation.worker_study import PROFILES, VARIANTS, worker_study
    from cokitting.station.profiles import HUMAN_PROFILES

    station = station_of(station_file)
    profiles = tuple(dict.fromkeys(profile or PROFILES))
    unknown = [p for p in profiles if p not in HUMAN_PROFILES]
    if unknown:
        fail(f"--profile: unknown {', '.join(unknown)}; bundled: {', '.join(HUMAN_PROFILES)}")
    url = store_url(db, store_runs)
    label = f"worker study: {len(profiles)} profiles × {seeds} seeds × {len(VARIANTS)} variants"
    with study_frame(label, cluster, workers, store=url) as frame:
        study = worker_study(
            station,
            profiles=profiles,
            kits=kits,
            seeds=seeds,
            seed=seed,
            runner=frame.runner,
            progress=frame.progress,
            store=url,
        )
    run_ids = {(r.cycle, r.variant): r.run_id for r in study.runs if r.run_id is not None}
    page, data = out_dir / "worker-study.html", out_dir / "worker-study.json"
    results = study.to_json()
    publish(
        out_dir,
        {page.name: worker_report(study, run_ids, frame.seconds), data.name: json.dumps(results)},
        tables=lambda: [_worker_table(study)],
        summary=f"{len(study.runs)} runs in {frame.seconds:.1f} s; report: {page}; data: {data}",
        data=results if as_json else None,
    )


def _worker_table(study: WorkerStudy) -> Table:
    """Per profile and variant the indices, against offline on nominal durations, and how
    far the learned durations were from the worker after 30 kits."""
    from rich.table import Table

    from cokitting.simulation.worker_study import CONVERGING

    table = Table(title=f"{study.kits} kits per shift, against offline-nominal")
    table.add_column("profile")
    table.add_column("variant")
    _index_columns(table)
    table.add_column("D^h error at kit 30", justify="right")
    for profile in study.profiles:
        base = study.metrics(profile, "offline-nominal")
        errors = study.convergence(profile)
        for name in study.variant_names:
            error = ""
            if name == CONVERGING and errors:
                error = f"{100 * errors[min(30, len(errors)) - 1]:.1f} %"
            cells = _index_cells(study.metrics(profile, name), base)
            table.add_row(profile, name, *cells, error)
    return table


@study_app.command("layout")
def study_layout_command(
    station_file: StationArgument = None,
    *,
    evaluations: Annotated[
        int, typer.Option(min=2, help="Layouts to evaluate, at most (the station's among them).")
    ] = LAYOUT_EVALUATIONS,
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
    ] = LAYOUT_POPULATION,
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
    from cokitting.report import layout_report
    from cokitting.simulation.layout_study import layout_study
    from cokitting.station import station_text

    station = station_of(station_file)
    if not station.rack.slots:
        fail(f"{station_file or 'the station'}: rack.slots: the rack lists no slots to search")
    if kits is not None and station.kits.orders is not None and kits > len(station.kits.orders):
        fail(f"--kits: the station lists {len(station.kits.orders)} kits, not {kits}")
    label = f"layout study: {evaluations} layouts × {seeds} seeds"
    with study_frame(label, cluster, workers, unwritten=out_dir) as frame:
        study = layout_study(
            station,
            evaluations=evaluations,
            time_budget=time_budget,
            seeds=seeds,
            kits=kits,
            population=population,
            seed=seed,
            runner=frame.runner,
            progress=frame.progress,
        )
    written = out_dir / "layout.yaml"
    page, data = out_dir / "layout-study.html", out_dir / "layout-study.json"
    heading = (
        f"Station {station.name} with the best layout `cokit study layout` found: "
        f"{study.evaluations} layouts, {seeds} seeds of {study.kits} kits, seed {seed}.\n"
        f"Objects moved: {', '.join(study.moved) or 'none'}."
    )
    results = study.to_json()
    publish(
        out_dir,
        {
            written.name: station_text(study.best, heading),
            page.name: layout_report(study, frame.seconds, str(written)),
            data.name: json.dumps(results),
        },
        tables=lambda: [_layout_table(study)],
        summary=f"{study.evaluations} layouts in {frame.seconds:.1f} s (stopped by the "
        f"{study.stopped_by}); station file: {written}; report: {page}; data: {data}",
        data=results if as_json else None,
    )


def _layout_table(study: LayoutStudy) -> Table:
    """The station's layout and the best found, on the held-out seeds."""
    from rich.table import Table

    baseline, best = study.held_out
    table = Table(title=f"held-out seeds, {len(best.metrics.kits)} kits; moved: {len(study.moved)}")
    table.add_column("layout")
    _index_columns(table)
    for name, score in (("as given", baseline), ("best found", best)):
        table.add_row(name, *_index_cells(score.metrics, baseline.metrics))
    return table
