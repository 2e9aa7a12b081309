"""The benchmarks' helper writes a script's tables into the named block of a page, and
docs/benchmarks.md has exactly the blocks the scripts write."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import ModuleType

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def load_helper() -> ModuleType:
    spec = importlib.util.spec_from_file_location("_tables", BENCHMARKS / "_tables.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


tables = load_helper()

PAGE = """# Page

Prose stays.

<!-- benchmark:first -->
old first
<!-- /benchmark -->

Between.

<!-- benchmark:second -->
old second
<!-- /benchmark -->
"""


@pytest.fixture
def page(tmp_path: Path) -> Path:
    path = tmp_path / "benchmarks.md"
    path.write_text(PAGE, encoding="utf-8")
    return path


def test_publish_replaces_only_its_block_under_a_stamp(page: Path) -> None:
    tables.publish("first", tables.markdown_table(["n", "ms"], [[3, 2.5]]), page)
    text = page.read_text(encoding="utf-8")
    assert "old first" not in text
    assert "old second" in text and "Prose stays." in text and "Between." in text
    block = text.split("<!-- benchmark:first -->\n")[1].split("<!-- /benchmark -->")[0]
    stamp, table = block.split("\n\n")
    assert re.fullmatch(
        r"_Written by `python .+` on \d{4}-\d\d-\d\d \d\d:\d\d UTC; load average "
        r"[\d.]+, [\d.]+, [\d.]+ \(1, 5, 15 min\) on \d+ cores\._",
        stamp,
    )
    assert table == "| n | ms |\n| --- | --- |\n| 3 | 2.5 |\n"
    tables.publish("first", "again", page)
    assert page.read_text(encoding="utf-8").count("again") == 1


def test_published_writes_what_was_printed(page: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with tables.published("second", page=page):
        print("| a |")
    assert capsys.readouterr().out == "| a |\n"
    assert "| a |\n<!-- /benchmark -->" in page.read_text(encoding="utf-8")


def test_a_failed_or_disabled_run_leaves_the_page(page: Path) -> None:
    with pytest.raises(RuntimeError), tables.published("first", page=page):
        print("half a table")
        raise RuntimeError("solver crashed")
    with tables.published("first", enabled=False, page=page):
        print("a smoke run")
    assert page.read_text(encoding="utf-8") == PAGE


def test_a_missing_block_is_named_before_measuring(page: Path) -> None:
    ran = False
    with pytest.raises(LookupError, match="benchmark:third"), tables.published("third", page=page):
        ran = True
    assert not ran


def test_every_block_of_the_page_has_a_script() -> None:
    written = {
        name
        for script in BENCHMARKS.glob("*.py")
        for name in re.findall(r"publish(?:ed)?\(\s*\"([\w.-]+)\"", script.read_text("utf-8"))
    }
    blocks = tables.block_names()
    assert len(blocks) == len(set(blocks))
    assert set(blocks) == written
