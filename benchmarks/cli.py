"""How fast `cokit` starts: `cokit --help` against a bare ``python -c "import typer"``
(target: at most 1.5 times as long), and `cokit schedule` of the bundled example, `cokit
cell --help`, `cokit study experiment --help` and `cokit --version` beside them.

Every command is a fresh interpreter, timed from spawn to exit. The commands take turns
(one round runs each once, in a shuffled order), so that a change of the machine's load
falls on all of them alike; the figures are medians over the rounds, the ratio is of the
medians. The load average is printed before and after.

    python benchmarks/cli.py [--rounds 30] [--against OTHER/src]

``--against`` also times `cokit --help` and `cokit schedule` of another version of the
package (its ``src`` folder, put first on ``PYTHONPATH``), in the same rounds. Without it,
the table goes into docs/benchmarks.md (block ``cli``).
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _tables import markdown_table, published
from cokitting.examples import example_text

TARGET = 1.5


Command = tuple[list[str], dict[str, str] | None]  # the command line, its environment


def commands(kit: Path, against: Path | None) -> dict[str, Command]:
    python = sys.executable
    cokit = [python, "-m", "cokitting.cli"]
    timed: dict[str, Command] = {
        'python -c "import typer"': ([python, "-c", "import typer"], None),
        "cokit --help": ([*cokit, "--help"], None),
        "cokit --version": ([*cokit, "--version"], None),
        "cokit schedule kit8.json": ([*cokit, "schedule", str(kit)], None),
        "cokit cell --help": ([*cokit, "cell", "--help"], None),
        "cokit study experiment --help": ([*cokit, "study", "experiment", "--help"], None),
    }
    if against is not None:
        other = os.environ | {"PYTHONPATH": str(against)}
        timed[f"cokit --help ({against})"] = ([*cokit, "--help"], other)
        timed[f"cokit schedule kit8.json ({against})"] = ([*cokit, "schedule", str(kit)], other)
        study = [*cokit, "study", "experiment", "--help"]
        timed[f"cokit study experiment --help ({against})"] = (study, other)
    return timed


def seconds(command: Command) -> float:
    line, environment = command
    started = time.perf_counter()
    subprocess.run(
        line, check=True, env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    return time.perf_counter() - started


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg()) + f" ({os.cpu_count()} cores)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=30)
    parser.add_argument("--against", type=Path, help="the src folder of another version")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        kit = Path(folder) / "kit8.json"
        kit.write_text(example_text("kit8.json"))
        timed = commands(kit, args.against)
        for command in timed.values():  # warm the file cache and the bytecode
            seconds(command)
        print(f"load average before: {load()}")
        samples: dict[str, list[float]] = {name: [] for name in timed}
        rng = random.Random(0)
        for _ in range(args.rounds):
            names = list(timed)
            rng.shuffle(names)
            for name in names:
                samples[name].append(seconds(timed[name]))
        print(f"load average after:  {load()}")
    base = statistics.median(samples['python -c "import typer"'])
    rows = [
        (
            name,
            f"{1000 * statistics.median(values):.0f}",
            f"{1000 * min(values):.0f}",
            f"{1000 * max(values):.0f}",
            f"{statistics.median(values) / base:.2f}×",
        )
        for name, values in samples.items()
    ]
    ratio = statistics.median(samples["cokit --help"]) / base
    verdict = "meets" if ratio <= TARGET else "MISSES"
    with published("cli", args.against is None):
        print(f"{args.rounds} rounds, each command once per round in a shuffled order.\n")
        header = ["command", "median [ms]", "min [ms]", "max [ms]", "against import typer"]
        print(markdown_table(header, rows))
        print(f"\ncokit --help takes {ratio:.2f}× import typer: {verdict} the target of {TARGET}×.")


if __name__ == "__main__":
    main()
