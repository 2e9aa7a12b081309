"""The package's names: each one loaded from its module when first used, none left out."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from cokitting import execution


def test_every_exported_name_is_the_one_its_module_defines() -> None:
    for name in execution.__all__:
        value = getattr(execution, name)
        [module] = [m for m, names in execution._MODULES.items() if name in names]
        assert value is getattr(importlib.import_module(f"cokitting.execution.{module}"), name)


def test_the_typed_imports_and_the_lazy_ones_agree() -> None:
    tree = ast.parse(Path(execution.__file__).read_text(encoding="utf-8"))
    typed = {
        alias.name: node.module.removeprefix("cokitting.execution.")
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and node.module and "execution." in node.module
        for alias in node.names
    }
    lazy = {name: module for module, names in execution._MODULES.items() for name in names}
    assert typed == lazy
    assert sorted(execution.__all__) == sorted(lazy)


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="nosuch"):
        execution.nosuch  # type: ignore[attr-defined]  # noqa: B018


def test_the_choices_are_had_without_the_executor() -> None:
    script = (
        "import sys\n"
        "from cokitting.execution import HumanRemaining, Mode, PlanDurations\n"
        "print(' '.join(m for m in ('numpy', 'pydantic', 'cokitting.execution.executor') "
        "if m in sys.modules))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, timeout=120
    )
    assert done.stdout.strip() == ""
