"""The packages' names: each one its stub imports, loaded from its module when first used."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PACKAGES = ("cokitting", "cokitting.execution", "cokitting.simulation")


def _stub_names(package: str) -> dict[str, str]:
    """Each name the package's stub imports, and the module it comes from."""
    path = Path(importlib.import_module(package).__file__ or "").with_suffix(".pyi")
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {
        alias.name: f"{package}.{node.module}"
        for node in tree.body
        if isinstance(node, ast.ImportFrom) and node.module
        for alias in node.names
    }


@pytest.mark.parametrize("package", PACKAGES)
def test_every_name_is_the_one_its_module_defines(package: str) -> None:
    names = _stub_names(package)
    module = importlib.import_module(package)
    assert sorted(module.__all__) == sorted(names)
    for name, home in names.items():
        assert getattr(module, name) is getattr(importlib.import_module(home), name)


@pytest.mark.parametrize("package", PACKAGES)
def test_an_unknown_name_is_an_attribute_error(package: str) -> None:
    with pytest.raises(AttributeError, match="nosuch"):
        getattr(importlib.import_module(package), "nosuch")  # noqa: B009
