"""The `cokit` application and what every command shares: its options, input errors, input.

`cokit` starts at once: this module imports typer and click only (and `cokitting.signals`,
of the standard library). Each command module is
imported when its command runs (or shows its help); until then the list of commands
comes from `COMMANDS`. A command module imports what its command needs inside the command.
"""

from __future__ import annotations

import importlib
import math
import sys
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer
from typer.core import TyperCommand, TyperGroup

from cokitting.signals import exit_status

if TYPE_CHECKING:
    from typer._click import Command, Context, HelpFormatter  # the click that typer runs on

    from cokitting.station import Station
    from cokitting.store import RunStore

#: The exit status of a command given bad input.
BAD_INPUT = 2


@dataclass(frozen=True)
class Entry:
    """Where a top-level command lives, and its one-line summary for ``cokit --help``."""

    module: str
    summary: str
    group: str | None = None  # the module's Typer that is this group of commands, if one


#: Every top-level command, in the order ``cokit --help`` lists them. A test checks that each
#: summary is how its command's own help begins.
COMMANDS: dict[str, Entry] = {
    "schedule": Entry(
        "schedule", "Schedule one or more kits: who picks which object, in what order and when."
    ),
    "validate": Entry(
        "schedule",
        "Check a schedule against every constraint of the model; exit 1 if it breaks one.",
    ),
    "reba": Entry("ergo", "Score postures with REBA (Appendix A), every intermediate score shown."),
    "ergo": Entry(
        "ergo",
        "Ergonomics: Kinect skeleton recordings, identification, ergonomic functions.",
        group="ergo",
    ),
    "simulate": Entry(
        "simulate", "Simulate kits on a simulated clock, against the human alone; record the run."
    ),
    "runs": Entry("simulate", "List the stored runs, newest first."),
    "report": Entry("simulate", "Write the self-contained HTML report of a stored run."),
    "study": Entry("study", "The studies of chapter 5 on a station.", group="study_app"),
    "worker": Entry(
        "worker", "The worker's learned durations: show them, export them.", group="worker_app"
    ),
    "demo": Entry(
        "demo",
        "Simulate an online run of the bundled station against the human alone, and report it.",
    ),
    "cell": Entry(
        "cell",
        'Run the live cell: the worker\'s screen and "done" button, the robot, the online plan.',
    ),
    "robot-sim": Entry("cell", "Run the robot controller simulator."),
}


def command_group(**settings: Any) -> typer.Typer:
    """A Typer with the settings every part of `cokit` shares: plain (click) help and errors,
    which need no rich, and no shell completion."""
    return typer.Typer(
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
        **settings,
    )


#: Where the commands of each command module register (the modules import it).
commands = command_group()


def load_command(name: str) -> Command:
    """Import the module of command ``name`` and build its click command."""
    entry = COMMANDS[name]
    module = importlib.import_module(f"cokitting.cli.{entry.module}")
    if entry.group is not None:
        return typer.main.get_command(getattr(module, entry.group))
    group = typer.main.get_group(commands)
    return group.commands[name]


class LazyGroup(TyperGroup):
    """The top-level group: it lists `COMMANDS` and loads a command when it is called; a
    command stopped by Ctrl-C or SIGTERM exits with 130 or 143 (click would say 1)."""

    def invoke(self, ctx: Context) -> Any:
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt as interrupt:
            from cokitting.cli.console import err

            err.print("interrupted")
            raise typer.Exit(exit_status(interrupt)) from None

    def list_commands(self, ctx: Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: Context, cmd_name: str) -> Command | None:
        if cmd_name not in COMMANDS:
            return None
        if cmd_name not in self.commands:
            self.commands[cmd_name] = load_command(cmd_name)
        return self.commands[cmd_name]

    def format_commands(self, ctx: Context, formatter: HelpFormatter) -> None:
        with formatter.section("Commands"):
            formatter.write_dl([(name, entry.summary) for name, entry in COMMANDS.items()])


def _version(show: bool) -> None:
    if show:
        from cokitting import __version__

        print(f"cokit {__version__}")
        raise typer.Exit


app = command_group(
    name="cokit",
    help="CoKitting: human-robot collaborative kitting.",
    no_args_is_help=True,
    cls=LazyGroup,
)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """CoKitting: human-robot collaborative kitting."""


# -- what the commands share --------------------------------------------------------------

StationArgument = Annotated[
    Path | None,
    typer.Argument(
        metavar="STATION",
        help="Station file (YAML); without one, the bundled default station.",
        show_default=False,
    ),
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
    int | None,
    typer.Option(min=1, help="Worker processes of --cluster local (default: every core)."),
]
ClusterOption = Annotated[
    str,
    typer.Option(
        "--cluster",
        help="Where the tasks run: none (in this process), local (a Dask cluster of this "
        "machine's cores, for the command's length) or a Dask scheduler (tcp://host:8786).",
    ),
]


def number_in(low: float, high: float, *, above: bool = False) -> Callable[[str | float], float]:
    """An option's parser: a finite number from ``low`` to ``high``, or only more than ``low``
    when ``above`` (typer's ``min=`` and ``max=`` let NaN through; these refuse it, and inf)."""

    def parse(value: str | float) -> float:
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"must be a finite number, got {value}")
        if (number <= low if above else number < low) or number > high:
            lowest = f"more than {low:g}" if above else f"at least {low:g}"
            raise ValueError(f"must be {lowest} and at most {high:g}, got {value}")
        return number

    return parse


def fail(message: str, status: int = BAD_INPUT) -> NoReturn:
    """Report bad input on stderr and stop, with no traceback and nothing on stdout."""
    from rich.markup import escape

    from cokitting.cli.console import err

    err.print(f"[bold red]error:[/] {escape(message)}", soft_wrap=True)  # one line
    raise typer.Exit(status)


def old_spellings(renames: Mapping[str, str]) -> type[TyperCommand]:
    """A command class that still takes the old spellings of renamed options (``{old: new}``),
    hidden from its help, with a note on stderr each time that they are going away."""

    class Respelling(TyperCommand):
        def parse_args(self, ctx: Context, args: list[str]) -> list[str]:
            return super().parse_args(ctx, _respell(args, renames))

    return Respelling


def _respell(args: list[str], renames: Mapping[str, str]) -> list[str]:
    respelt: list[str] = []
    for k, arg in enumerate(args):
        if arg == "--":  # what follows is not an option
            return respelt + args[k:]
        name, equals, value = arg.partition("=")
        if name in renames:
            new = renames[name]
            typer.echo(f"note: {name} is deprecated and will go away; use {new}", err=True)
            respelt.append(new + equals + value)
        else:
            respelt.append(arg)
    return respelt


def read_text(path: str) -> str:
    """Read a UTF-8 file, or standard input for ``-``; anything else fails the command."""
    from cokitting.documents import DecodeError, decode_text, read_text_file

    try:
        if path != "-":
            return read_text_file(path)
        stdin = getattr(sys.stdin, "buffer", None)
        return sys.stdin.read() if stdin is None else decode_text(stdin.read())
    except DecodeError as exc:
        fail(f"{'<stdin>' if path == '-' else path}: {exc}")


def station_of(path: Path | None) -> Station:
    """The station of a file, or the bundled default one; a bad file fails the command."""
    from cokitting.station import StationError, load_station

    try:
        return load_station(path)
    except StationError as exc:
        fail(str(exc))


@contextmanager
def opened_store(url: str | None, *, write: bool = False) -> Iterator[RunStore]:
    """The run store at ``url`` (default $COKIT_DB, else SQLite), to read (it must exist) or
    to write (it is created if missing); one it cannot open fails the command."""
    from sqlalchemy.exc import SQLAlchemyError

    from cokitting.store import OpenMode, RunStore, StoreError, said

    try:
        store = RunStore(url, mode=OpenMode.WRITE if write else OpenMode.READ)
    except StoreError as exc:
        fail(str(exc))
    try:
        yield store
    except StoreError as exc:  # a run that does not read
        fail(str(exc))
    except SQLAlchemyError as exc:
        fail(
            f"{store.shown_url}: the run store cannot be used (read-only, or not shaped as a run "
            f"store): {said(exc)}"
        )
    finally:
        store.close()


@contextmanager
def maybe_store(url: str | None, enabled: bool) -> Iterator[RunStore | None]:
    """`opened_store` to write, or None when the command was told not to store."""
    if not enabled:
        yield None
        return
    with opened_store(url, write=True) as store:
        yield store
