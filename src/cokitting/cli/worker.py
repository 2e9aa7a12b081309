"""`cokit worker show|export`, and what the commands that plan share about the worker: the
``--durations`` and ``--worker-model`` options and the model learned durations start from."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from cokitting.cli.app import (
    DbOption,
    StationArgument,
    command_group,
    fail,
    opened_store,
    station_of,
)
from cokitting.execution import PlanDurations

if TYPE_CHECKING:
    from cokitting.learning import LearnedDurations, WorkerDocument
    from cokitting.station import Station
    from cokitting.store import RunStore

DurationsOption = Annotated[
    PlanDurations | None,
    typer.Option(
        help="What the plans assume of each pick: the station's durations, or durations "
        "learned from the worker's recorded picks (default: the station's worker.durations)."
    ),
]
WorkerModelOption = Annotated[
    Path | None,
    typer.Option(
        "--worker-model",
        metavar="FILE",
        help="With learned durations: start from this exported model (cokit worker export) "
        "instead of the worker's picks in the store.",
    ),
]
WorkerOption = Annotated[
    str | None, typer.Option("--worker", help="The worker's id (default: the station's).")
]


def read_worker_model(path: Path) -> tuple[WorkerDocument, LearnedDurations]:
    """An exported model, or the command fails naming what is wrong with the file."""
    from cokitting.documents import DecodeError, decode_json, read_text_file
    from cokitting.learning import DocumentError, read_document

    try:
        data = decode_json(read_text_file(path))
    except DecodeError as exc:
        fail(f"--worker-model: {path}: {exc}")
    try:
        return read_document(data, str(path))
    except DocumentError as exc:
        fail(f"--worker-model: {exc}")


def chosen_durations(
    station: Station, durations: PlanDurations | None, worker_model: Path | None
) -> PlanDurations:
    chosen = station.plan_durations(durations)
    if worker_model is not None and chosen != PlanDurations.LEARNED:
        fail("--worker-model: the plans use nominal durations; add --durations learned")
    return chosen


def fitted(station: Station, store: RunStore | None, worker: str | None = None) -> LearnedDurations:
    """The station's worker's model, fitted from their picks at the station in ``store``."""
    from cokitting.simulation.run import learned_durations_for

    model = learned_durations_for(station)
    if store is not None:
        picks = store.worker_picks(worker or station.worker.id, station.name)
        model.observe_recorded(*picks.columns)
    return model


def say_if_nominal(model: LearnedDurations, worker: str, station: str) -> None:
    """The one line that says learned durations start from nominal ones."""
    from cokitting.cli.console import err

    if model.empty:
        err.print(
            f"note: no recorded picks of worker {worker} at station {station}: the plans use "
            "nominal durations until the run's own picks come in"
        )


def model_to_start_from(
    station: Station, store: RunStore | None, worker_model: Path | None
) -> tuple[LearnedDurations, WorkerDocument | None]:
    """The model a run's learned durations start from: the exported one, or the worker's
    picks in the store (said once when there are none)."""
    if worker_model is not None:
        document, model = read_worker_model(worker_model)
        return model, document
    model = fitted(station, store)
    say_if_nominal(model, station.worker.id, station.name)
    return model, None


worker_app = command_group(
    name="worker",
    help="The worker's learned durations: show them, export them.",
    no_args_is_help=True,
)


def _agent_rows(model: LearnedDurations, station: Station) -> list[dict[str, Any]]:
    from cokitting.model import Agent

    rows = []
    for obj in station.objects:
        row: dict[str, Any] = {"object": obj.id}
        for agent, nominal in (
            (Agent.HUMAN, obj.human_duration),
            (Agent.ROBOT, obj.robot_duration),
        ):
            if nominal is None or (agent == Agent.ROBOT and not obj.robot_can_pick):
                row[agent.value] = None
                continue
            estimate = model.of(agent).estimate(obj.id)
            row[agent.value] = {
                "picks": estimate.picks,
                "excluded": estimate.excluded,
                "nominal": nominal,
                "learned": model.of(agent).distribution(obj.id, nominal).mean,
                "cv": estimate.noise_cv,
                "uncertainty": estimate.ratio_sd,
            }
        rows.append(row)
    return rows


def worker_summary(model: LearnedDurations, station: Station, worker: str) -> dict[str, Any]:
    """What ``cokit worker show --json`` prints."""
    from cokitting.model import Agent

    return {
        "worker": worker,
        "station": station.name,
        "picks": {agent.value: model.of(agent).picks for agent in Agent},
        "speed": {agent.value: model.of(agent).speed for agent in Agent},
        "drift_per_hour": {agent.value: model.of(agent).drift_per_hour for agent in Agent},
        "objects": _agent_rows(model, station),
    }


@worker_app.command("show")
def show_command(
    station_file: StationArgument = None,
    *,
    worker: WorkerOption = None,
    db: DbOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print it as one JSON object.")] = False,
) -> None:
    """Per object the worker's recorded picks, nominal and learned durations and their spread;
    the worker's speed against nominal and their drift over the shift."""
    from rich.table import Table

    from cokitting.cli.console import err, out, print_wide

    station = station_of(station_file)
    who = worker or station.worker.id
    with opened_store(db) as store:
        model = fitted(station, store, who)
    summary = worker_summary(model, station, who)
    if as_json:
        print(json.dumps(summary))
        return
    if model.empty:
        err.print(
            f"no recorded picks of worker {who} at station {station.name} in {store.shown_url}"
        )
    table = Table(title=f"worker {who} at station {station.name}: durations [s]")
    for column in ("object", "picks", "left out", "D^h", "learned", "cv", "±"):
        table.add_column(column, justify="left" if column == "object" else "right")
    for column in ("robot picks", "D^r", "learned"):
        table.add_column(column, justify="right")
    for row in summary["objects"]:
        human, robot = row["human"], row["robot"]
        cells = [
            row["object"],
            str(human["picks"]),
            str(human["excluded"]),
            f"{human['nominal']:.2f}",
            f"{human['learned']:.2f}",
            f"{human['cv']:.2f}",
            f"{100 * human['uncertainty']:.0f} %",
        ]
        if robot is None:
            cells += ["—", "—", "—"]
        else:
            cells += [str(robot["picks"]), f"{robot['nominal']:.2f}", f"{robot['learned']:.2f}"]
        table.add_row(*cells)
    print_wide(table)
    for agent, name in (("human", f"worker {who}"), ("robot", "robot")):
        speed, drift = summary["speed"][agent], summary["drift_per_hour"][agent]
        out.print(
            f"{name}: {summary['picks'][agent]} picks learned; durations × {speed:.3f} of nominal"
            f" ({100 * (speed - 1):+.1f} %), drift {100 * drift:+.1f} % per hour of the shift"
        )


@worker_app.command("export")
def export_command(
    station_file: StationArgument = None,
    *,
    worker: WorkerOption = None,
    db: DbOption = None,
    output: Annotated[
        Path | None,
        typer.Option("--out", help="The model file (default out/worker-WORKER.json)."),
    ] = None,
) -> None:
    """Write the worker's learned model to a versioned file another station can start from
    (``--durations learned --worker-model FILE``)."""
    from cokitting.cli.console import err, out
    from cokitting.learning import document

    station = station_of(station_file)
    who = worker or station.worker.id
    with opened_store(db) as store:
        model = fitted(station, store, who)
    if model.empty:
        err.print(
            f"note: no recorded picks of worker {who} at station {station.name}: the "
            "model is the nominal one"
        )
    path = output or Path("out") / f"worker-{who}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(document(model, who, station.name), indent=1), encoding="utf-8")
    out.print(
        f"model of worker {who} ({model.human.picks} picks, robot {model.robot.picks}): {path}"
    )
