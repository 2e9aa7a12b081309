"""The ergonomic functions one can ask for by name, or by the path of a function file."""

from __future__ import annotations

from functools import cache
from importlib import resources
from pathlib import Path
from typing import Final

from cokitting.documents import DecodeError, read_text_file
from cokitting.ergonomics.default import BUNDLED_NAME
from cokitting.ergonomics.function import ErgonomicFunction, TabulatedFunction, parse_function_file
from cokitting.ergonomics.thesis import thesis_function_file

MODELS: Final = ("default", "thesis")


@cache
def default_function() -> TabulatedFunction:
    """The kinematic human model's function, as bundled (see `default`)."""
    text = (resources.files("cokitting.ergonomics") / "data" / BUNDLED_NAME).read_text("utf-8")
    return TabulatedFunction(parse_function_file(text, BUNDLED_NAME))


def kinematic_prior(worker_height_cm: float, object_height_cm: float) -> tuple[float, float]:
    """The (A', B) the kinematic model takes at that height (at its reach, above it)."""
    model = default_function()
    height = min(object_height_cm, model.reach_cm(worker_height_cm))
    a, b = model.scores(worker_height_cm, height)
    return float(a), float(b)


@cache
def thesis_function() -> TabulatedFunction:
    """Fig. 3.6, each mark's (A', B) the pair nearest to the kinematic model's."""
    return TabulatedFunction(thesis_function_file(kinematic_prior))


def ergonomic_function(model: str = "default") -> ErgonomicFunction:
    """'default' (the kinematic human model, any worker height 140–210 cm), 'thesis'
    (Fig. 3.6, 167/180/187 cm interpolated), or a path to a function file written by
    ``cokit ergo identify``. Raises ValueError for anything else."""
    return tabulated_function(model)


def tabulated_function(model: str) -> TabulatedFunction:
    """`ergonomic_function` with the tabulated function's whole interface."""
    if model == "default":
        return default_function()
    if model == "thesis":
        return thesis_function()
    path = Path(model)
    if not path.is_file():
        raise ValueError(
            f"model: {model!r} is neither one of {', '.join(MODELS)} nor a function file"
        )
    try:
        text = read_text_file(path)
    except DecodeError as exc:
        raise ValueError(f"model: {model}: {exc}") from None
    return TabulatedFunction(parse_function_file(text, str(path)))
