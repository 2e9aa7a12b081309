"""Benchmark results written into docs/benchmarks.md, between named markers.

A block of the page is ``<!-- benchmark:NAME -->`` ... ``<!-- /benchmark -->``, each marker
on a line of its own. A script
prints its tables as it measures; what it prints inside ``with published(NAME):`` also
replaces block NAME, stamped with the date, the machine's load and the command, so that the
page holds the figures a run computed rather than figures copied by hand.
"""

from __future__ import annotations

import contextlib
import datetime
import io
import os
import re
import shlex
import sys
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TextIO

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "benchmarks.md"
END = "<!-- /benchmark -->"


def markdown_table(header: Sequence[object], rows: Iterable[Sequence[object]]) -> str:
    """A Markdown table; cells as given (format numbers before)."""
    lines = [header, ["---"] * len(header), *rows]
    return "\n".join("| " + " | ".join(str(cell) for cell in line) + " |" for line in lines)


def _block(name: str) -> re.Pattern[str]:
    return re.compile(
        rf"^(<!-- benchmark:{re.escape(name)} -->\n).*?^(?={re.escape(END)}$)", re.S | re.M
    )


def block_names(page: Path = PAGE) -> list[str]:
    """The names of the page's blocks, in order."""
    return re.findall(r"^<!-- benchmark:([\w.-]+) -->$", page.read_text(encoding="utf-8"), re.M)


def _check(name: str, page: Path) -> None:
    if not _block(name).search(page.read_text(encoding="utf-8")):
        raise LookupError(
            f"{page}: no block 'benchmark:{name}' (add '<!-- benchmark:{name} -->' and '{END}')"
        )


def command() -> str:
    """The command line that runs this script, as typed from the repository's root."""
    script = Path(sys.argv[0]).resolve()
    shown = script.relative_to(ROOT) if script.is_relative_to(ROOT) else script
    return shlex.join(["python", str(shown), *sys.argv[1:]])


def stamp() -> str:
    """When, on how loaded a machine, and by which command."""
    now = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    load = ", ".join(f"{value:.2f}" for value in os.getloadavg())
    return (
        f"_Written by `{command()}` on {now}; load average {load} (1, 5, 15 min) "
        f"on {os.cpu_count()} cores._"
    )


def publish(name: str, markdown: str, page: Path = PAGE) -> None:
    """Replace block ``name`` of ``page`` with ``markdown`` under a stamp."""
    _check(name, page)
    text = page.read_text(encoding="utf-8")
    body = f"{stamp()}\n\n{markdown.strip()}\n"
    updated = _block(name).sub(lambda match: match.group(1) + body, text, count=1)
    partial = page.with_name(page.name + ".partial")
    partial.write_text(updated, encoding="utf-8")
    partial.replace(page)


class _Tee(io.TextIOBase):
    def __init__(self, *streams: TextIO) -> None:
        self.streams = streams

    def write(self, text: str) -> int:
        for stream in self.streams:
            stream.write(text)
        return len(text)

    def flush(self) -> None:
        for stream in self.streams:
            stream.flush()


@contextlib.contextmanager
def published(name: str, enabled: bool = True, page: Path = PAGE) -> Iterator[None]:
    """Print as usual; when the block ends without an error, publish what was printed."""
    if not enabled:
        yield
        return
    _check(name, page)
    printed = io.StringIO()
    with contextlib.redirect_stdout(_Tee(sys.stdout, printed)):
        yield
    publish(name, printed.getvalue(), page)
