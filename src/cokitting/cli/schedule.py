"""`cokit schedule` and `cokit validate`: the scheduler on instance files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from cokitting.bounds import MAX_TIME_LIMIT_SECONDS
from cokitting.cli.app import commands, fail, number_in, read_text
from cokitting.cli.console import out
from cokitting.documents import DecodeError, decode_json
from cokitting.model import (
    Agent,
    Instance,
    InstanceError,
    Schedule,
    ScheduleError,
    parse_instance,
    parse_schedule,
)
from cokitting.scheduling import DEFAULT_TIME_LIMIT, SolverName, check, solve


def read_instances(paths: list[str]) -> list[tuple[str, Instance]]:
    """Every instance of every file; standard input may hold one instance or JSON Lines."""
    instances: list[tuple[str, Instance]] = []
    problems: list[str] = []
    for path in paths:
        text = read_text(path)
        name = "<stdin>" if path == "-" else path
        documents = _documents(text)
        for k, document in enumerate(documents):
            label = name if len(documents) == 1 else f"{name} line {k + 1}"
            try:
                instances.append((label, parse_instance(document, label)))
            except InstanceError as exc:
                problems.append(str(exc))
    if problems:
        fail("\n".join(problems))
    return instances


def _documents(text: str) -> list[str]:
    """One JSON document, or JSON Lines: one per non-empty line, when the first line is a
    document of its own (a pretty-printed file with an error is one document, whose error
    is reported once)."""
    if _is_json(text):
        return [text]
    lines = [line for line in text.splitlines() if line.strip()]
    return lines if len(lines) > 1 and _is_json(lines[0]) else [text]


def _is_json(text: str) -> bool:
    try:
        decode_json(text)
    except DecodeError:
        return False
    return True


def gantt_paths(out_path: Path, count: int) -> list[Path]:
    """``OUT`` for one instance; ``OUT-1``, ``OUT-2``… (same ending) for several."""
    if count == 1:
        return [out_path]
    return [out_path.with_name(f"{out_path.stem}-{k + 1}{out_path.suffix}") for k in range(count)]


def schedule_table(label: str, instance: Instance, schedule: Schedule) -> Table:
    x_of = {o.id: o.x for o in instance.objects}
    strain_of = {o.id: o.strain for o in instance.objects}
    if schedule.solved:
        caption = (
            f"{schedule.status} · objective {schedule.objective:.4f} · makespan "
            f"{schedule.makespan:.2f} s · strain {schedule.strain:g} (of {schedule.s_max:g}) · "
            f"T_max {schedule.t_max:.2f} s · {schedule.solver} "
            f"{schedule.solve_seconds * 1000:.1f} ms"
        )
    else:
        caption = f"{schedule.status} · {schedule.solver} {schedule.solve_seconds * 1000:.1f} ms"
    kind = "first schedule" if instance.first else "re-schedule"
    table = Table(title=f"{label} — {kind}, alpha {instance.alpha:g}", caption=caption)
    for column in ("agent", "object", "x", "start [s]", "end [s]", "strain"):
        table.add_column(column, justify="left" if column in ("agent", "object") else "right")
    for pick in schedule.picks:
        strain = f"{strain_of[pick.object]:g}" if pick.agent == Agent.HUMAN else "—"
        table.add_row(
            pick.agent.value,
            pick.object,
            f"{x_of[pick.object]:g}",
            f"{pick.start:.2f}",
            f"{pick.end:.2f}",
            strain,
        )
    return table


@commands.command("schedule")
def schedule_command(
    files: Annotated[
        list[str], typer.Argument(help="Instance files (JSON); - reads standard input.")
    ],
    solver: Annotated[SolverName, typer.Option(help="The backend.")] = SolverName.CPSAT,
    time_limit: Annotated[
        float,
        typer.Option(
            parser=number_in(0, MAX_TIME_LIMIT_SECONDS, above=True),
            metavar="SECONDS",
            help="Seconds per solve.",
        ),
    ] = DEFAULT_TIME_LIMIT,
    as_json: Annotated[
        bool, typer.Option("--json", help="One schedule per line (JSON Lines).")
    ] = False,
    gantt_out: Annotated[
        Path | None, typer.Option("--gantt", help="Write the Gantt chart (.png, .svg or .html).")
    ] = None,
) -> None:
    """Schedule one or more kits: who picks which object, in what order and when."""
    if gantt_out is not None and gantt_out.suffix.lower() not in (".png", ".svg", ".html"):
        fail(f"--gantt: {gantt_out}: use a .png, .svg or .html file")
    instances = read_instances(files)
    paths = gantt_paths(gantt_out, len(instances)) if gantt_out else []
    for k, (label, instance) in enumerate(instances):
        result = solve(instance, solver=solver, time_limit=time_limit)
        if as_json:
            print(result.to_json(), flush=True)
        else:
            out.print(schedule_table(label, instance, result))
        if paths:
            from cokitting.plots import gantt, save  # matplotlib: only when a chart is asked for

            save(gantt(instance, result, title=label), paths[k], title=label)


@commands.command("validate")
def validate_command(
    instance_file: Annotated[str, typer.Argument(help="The instance (JSON).")],
    schedule_file: Annotated[
        str, typer.Argument(help="The schedule (JSON); - reads standard input.")
    ],
    as_json: Annotated[bool, typer.Option("--json", help="Print the verdict as JSON.")] = False,
) -> None:
    """Check a schedule against every constraint of the model; exit 1 if it breaks one."""
    instances = read_instances([instance_file])
    if len(instances) != 1:
        fail(f"{instance_file}: holds {len(instances)} instances; validate takes one")
    [(_, instance)] = instances
    try:
        schedule = parse_schedule(read_text(schedule_file), schedule_file)
    except ScheduleError as exc:
        fail(str(exc))
    verdict = check(instance, schedule)
    if as_json:
        print(verdict.to_json())
    elif verdict.ok:
        out.print(
            f"valid: makespan {verdict.makespan:.2f} s, strain {verdict.strain:g}, "
            f"objective {verdict.objective:.4f}"
        )
    else:
        out.print(f"invalid: {len(verdict.violations)} violation(s)")
        for violation in verdict.violations:
            out.print(f"  - {violation}", markup=False)
    if not verdict.ok:
        raise typer.Exit(1)
