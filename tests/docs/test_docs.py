"""The examples of the README and of docs/*.md work as printed.

Every ``python`` block runs, each in a fresh folder; every ``cokit`` command line of a
``sh`` block names a command and options the CLI has, and every ``make`` line a target of
the Makefile.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path
from typing import Any

import pytest
import typer

from cokitting.cli import app

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL_OPERATORS = {"|", ">", ">>", "<", "&&", "||", ";"}


def blocks(language: str) -> list[tuple[Path, str]]:
    pattern = re.compile(rf"^```{language}\n(.*?)^```", flags=re.S | re.M)
    return [(page, code) for page in PAGES for code in pattern.findall(page.read_text("utf-8"))]


def shell_commands(program: str) -> list[tuple[Path, list[str]]]:
    """Each command line of the sh blocks that runs ``program``: its arguments, as typed."""
    found = []
    for page, code in blocks("sh"):
        for line in code.splitlines():
            words = shlex.split(line.replace("[", " ").replace("]", " "), comments=True)
            while program in words:
                words = words[words.index(program) + 1 :]
                end = next((k for k, w in enumerate(words) if w in SHELL_OPERATORS), len(words))
                found.append((page, words[:end]))
                words = words[end:]
    return found


def label(page: Path) -> str:
    return page.relative_to(ROOT).as_posix()


PYTHON = blocks("python")


@pytest.mark.parametrize(
    "code", [code for _, code in PYTHON], ids=[f"{label(p)}-{k}" for k, (p, _) in enumerate(PYTHON)]
)
def test_python_examples_run(code: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "example", "exec"), {"__name__": "example"})


def test_every_page_is_covered() -> None:
    assert {p.name for p in PAGES} >= {"README.md", "scheduling.md", "benchmarks.md"}
    assert any(page.name != "README.md" for page, _ in PYTHON)


def test_cokit_command_lines_exist() -> None:
    root = typer.main.get_command(app)
    problems = []
    for page, words in shell_commands("cokit"):
        command: Any = root  # typer's own click: a group lists and loads its commands
        options = [w.split("=")[0] for w in words if w.startswith("-") and w != "-"]
        for word in (w for w in words if not w.startswith("-")):
            if not hasattr(command, "list_commands"):
                break
            sub = command.get_command(typer.Context(command), word)
            if sub is None:
                break
            command = sub
        if hasattr(command, "list_commands"):
            problems.append(f"{label(page)}: cokit {' '.join(words)}: no such command")
            continue
        known = {"--help"} | {o for p in command.params for o in (*p.opts, *p.secondary_opts)}
        problems += [
            f"{label(page)}: cokit {' '.join(words)}: {command.name} has no option {option}"
            for option in options
            if option not in known
        ]
    assert not problems, "\n".join(problems)


def test_make_targets_exist() -> None:
    makefile = (ROOT / "Makefile").read_text("utf-8")
    targets = set(re.findall(r"^([a-z][\w-]*):", makefile, flags=re.M))
    used = {words[0] for _, words in shell_commands("make") if words}
    assert used and used <= targets, used - targets


def anchors(page: Path) -> set[str]:
    """The anchors GitHub gives the page's headings."""
    text = re.sub(r"^```.*?^```", "", page.read_text("utf-8"), flags=re.S | re.M)
    seen: dict[str, int] = {}
    found = set()
    for heading in re.findall(r"^#+ (.+)$", text, flags=re.M):
        slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
        found.add(slug if slug not in seen else f"{slug}-{seen[slug]}")
        seen[slug] = seen.get(slug, 0) + 1
    return found


def test_links_between_pages_resolve() -> None:
    broken = []
    for page in PAGES:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text("utf-8")):
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            linked = (page.parent / path).resolve() if path else page
            if not linked.exists() or (anchor and anchor not in anchors(linked)):
                broken.append(f"{label(page)}: {target}")
    assert not broken, broken
