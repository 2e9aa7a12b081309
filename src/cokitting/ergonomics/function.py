"""The ergonomic function Ĉ(h_w, h_o, w) of thesis 3.3 and the versioned file that holds it.

Identification gives, for subjects of known height, the posture scores at marked object
heights: A' (REBA Table A, the neck, trunk and legs) and B (Table B plus coupling, the
picking arm). The strain of picking an object of weight w is then

    Ĉ(h_w, h_o, w) = TableC(A'(h_w, h_o) + A''(w), B(h_w, h_o))        (equations 3.2, 3.3)

with A''(w) the REBA load score. Between the marks of one subject and between subjects,
A' and B are interpolated linearly and rounded half up. Between subjects the interpolation
is at the same *relative* object height h_o / h_w: a posture is a matter of where the object
is with respect to the body, so the three zones of Fig. 3.5 move with the worker's stature.
Below the lowest mark a subject recorded, the scores of that lowest mark are used (thesis
3.3: "for the missing data on the bottom, Ĉ assigns a weight based on the last A' and B data
available"). Above the highest mark recorded the object is out of reach, and asking for it
is an error.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal, Protocol

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from cokitting.bounds import Number, Whole
from cokitting.documents import DecodeError, decode_json
from cokitting.ergonomics.reba import load_score, table_c
from cokitting.model import validation_problems

FORMAT: Final = "cokitting-ergonomic-function"
VERSION: Final = 1

#: How far (cm) beyond its shortest and tallest subject a function still answers, by
#: scaling the nearest subject's postures to the worker's stature. Further is refused.
WORKER_MARGIN_CM: Final = 10.0


class ErgonomicFunction(Protocol):
    """What the scheduler needs: the strain s_i of one pick for one worker."""

    name: str

    def strain(self, worker_height_cm: float, object_height_cm: float, load_kg: float) -> int:
        """The REBA score Ĉ(h_w, h_o, w) of picking that object for that worker."""
        ...


class FunctionFileError(ValueError):
    """A function file that cannot be read; the message names the field."""


_FROZEN = ConfigDict(frozen=True, extra="forbid")


class MarkScores(BaseModel):
    """The posture scores identified at one object height for one subject."""

    model_config = _FROZEN

    object_height_cm: Number = Field(ge=0, le=300)
    a: Whole = Field(ge=1, le=9, description="A': REBA Table A (neck, trunk, legs)")
    b: Whole = Field(ge=1, le=12, description="B: REBA Table B plus coupling (picking arm)")
    frames: Whole = Field(default=0, ge=0, description="frames the scores rest on")


class SubjectScores(BaseModel):
    """One subject (or one modelled stature): scores per marked object height."""

    model_config = _FROZEN

    worker_height_cm: Number = Field(ge=100, le=250)
    arm: Literal["right", "left"] | None = None
    marks: tuple[MarkScores, ...] = Field(min_length=1)

    @field_validator("marks")
    @classmethod
    def _sorted_unique(cls, marks: tuple[MarkScores, ...]) -> tuple[MarkScores, ...]:
        heights = [m.object_height_cm for m in marks]
        if len(set(heights)) != len(heights):
            raise ValueError("an object height appears twice")
        return tuple(sorted(marks, key=lambda m: m.object_height_cm))

    @property
    def reach_cm(self) -> float:
        """The highest object height recorded: above it the object was out of reach."""
        return self.marks[-1].object_height_cm


class FunctionFile(BaseModel):
    """The versioned data file of an ergonomic function (written by ``cokit ergo identify``)."""

    model_config = _FROZEN

    format: Literal["cokitting-ergonomic-function"] = FORMAT
    version: Literal[1] = VERSION
    name: str = Field(min_length=1)
    description: str = ""
    worker_range_cm: tuple[Number, Number] | None = Field(
        default=None,
        description="the worker heights it answers for; by default its subjects' heights "
        f"widened by {WORKER_MARGIN_CM:g} cm",
    )
    subjects: tuple[SubjectScores, ...] = Field(min_length=1)

    @field_validator("worker_range_cm")
    @classmethod
    def _range(cls, value: tuple[float, float] | None) -> tuple[float, float] | None:
        if value is not None and not 100 <= value[0] < value[1] <= 250:
            raise ValueError("needs 100 <= shortest < tallest <= 250 cm")
        return value

    @field_validator("subjects")
    @classmethod
    def _sorted_unique(cls, subjects: tuple[SubjectScores, ...]) -> tuple[SubjectScores, ...]:
        heights = [s.worker_height_cm for s in subjects]
        if len(set(heights)) != len(heights):
            raise ValueError("a worker height appears twice")
        return tuple(sorted(subjects, key=lambda s: s.worker_height_cm))

    def to_json(self) -> str:
        return json.dumps(self.model_dump(mode="json"), indent=1) + "\n"


def parse_function_file(data: Any, source: str | None = None) -> FunctionFile:
    """Validate JSON text or a mapping into a `FunctionFile`, or raise `FunctionFileError`."""
    where = f"{source}: " if source else ""
    if isinstance(data, str | bytes):
        try:
            data = decode_json(data)
        except DecodeError as exc:
            raise FunctionFileError(f"{where}{exc}") from None
    if not isinstance(data, dict):
        raise FunctionFileError(f"{where}a function file must be a JSON object")
    if data.get("format") != FORMAT:
        raise FunctionFileError(f"{where}format: not a {FORMAT} file")
    try:
        return FunctionFile.model_validate(data)
    except ValidationError as exc:
        raise FunctionFileError(where + "; ".join(validation_problems(exc, data))) from None


def _round_half_up(value: float) -> int:
    return math.floor(value + 0.5)


def check_request(worker_height_cm: float, object_height_cm: float, load_kg: float) -> None:
    """Refuse what no function can answer, naming the argument."""
    for name, value in (
        ("worker_height_cm", worker_height_cm),
        ("object_height_cm", object_height_cm),
        ("load_kg", load_kg),
    ):
        if not math.isfinite(value):
            raise ValueError(f"{name}: {value} is not a finite number")
    if object_height_cm < 0:
        raise ValueError(f"object_height_cm: {object_height_cm:g} cm is below the floor")
    if load_kg < 0:
        raise ValueError(f"load_kg: {load_kg:g} kg is negative")


@dataclass(frozen=True)
class _Subject:
    height: Number
    relative_marks: npt.NDArray[np.float64]
    a: npt.NDArray[np.float64]
    b: npt.NDArray[np.float64]

    @classmethod
    def of(cls, subject: SubjectScores) -> _Subject:
        h = subject.worker_height_cm
        return cls(
            h,
            np.array([m.object_height_cm / h for m in subject.marks]),
            np.array([m.a for m in subject.marks], dtype=np.float64),
            np.array([m.b for m in subject.marks], dtype=np.float64),
        )

    @property
    def relative_reach(self) -> float:
        return float(self.relative_marks[-1])

    def at(self, relative_height: float) -> tuple[float, float]:
        """A' and B at a relative object height, held at the end values outside the marks."""
        return (
            float(np.interp(relative_height, self.relative_marks, self.a)),
            float(np.interp(relative_height, self.relative_marks, self.b)),
        )


class TabulatedFunction:
    """An ergonomic function given by identified A' and B per subject and object height."""

    def __init__(self, data: FunctionFile) -> None:
        self.data = data
        self.name = data.name
        self._subjects = tuple(_Subject.of(s) for s in data.subjects)
        self._heights = np.array([s.height for s in self._subjects])

    @property
    def worker_range_cm(self) -> tuple[float, float]:
        """The worker heights this function answers for."""
        if self.data.worker_range_cm is not None:
            return self.data.worker_range_cm
        return (
            float(self._heights[0]) - WORKER_MARGIN_CM,
            float(self._heights[-1]) + WORKER_MARGIN_CM,
        )

    def _check_worker(self, worker_height_cm: float) -> None:
        low, high = self.worker_range_cm
        if not low <= worker_height_cm <= high:
            raise ValueError(
                f"worker_height_cm: {worker_height_cm:g} cm is outside the range "
                f"{low:g}–{high:g} cm of the ergonomic function {self.name!r}"
            )

    def reach_cm(self, worker_height_cm: float) -> float:
        """The highest object this worker reaches (scaled and interpolated between subjects)."""
        self._check_worker(worker_height_cm)
        relative = [s.relative_reach for s in self._subjects]
        reach = worker_height_cm * float(np.interp(worker_height_cm, self._heights, relative))
        return round(reach, 6)

    def scores(self, worker_height_cm: float, object_height_cm: float) -> tuple[int, int]:
        """(A', B) for that worker and object height, interpolated and rounded half up."""
        check_request(worker_height_cm, object_height_cm, 0.0)
        return self._scores(worker_height_cm, object_height_cm)

    def _scores(self, worker_height_cm: float, object_height_cm: float) -> tuple[int, int]:
        reach = self.reach_cm(worker_height_cm)
        if object_height_cm > reach + 1e-9:
            raise ValueError(
                f"object_height_cm: {object_height_cm:g} cm is above the reach of a "
                f"{worker_height_cm:g} cm worker ({reach:.0f} cm) in {self.name!r}"
            )
        relative = object_height_cm / worker_height_cm
        per_subject = np.array([s.at(relative) for s in self._subjects])
        a = np.interp(worker_height_cm, self._heights, per_subject[:, 0])
        b = np.interp(worker_height_cm, self._heights, per_subject[:, 1])
        return _round_half_up(float(a)), _round_half_up(float(b))

    def strain(self, worker_height_cm: float, object_height_cm: float, load_kg: float) -> int:
        check_request(worker_height_cm, object_height_cm, load_kg)
        a, b = self._scores(worker_height_cm, object_height_cm)
        return int(table_c(a + load_score(load_kg), b))

    def table(
        self, worker_height_cm: float, object_heights_cm: Sequence[float], load_kg: float = 0.0
    ) -> list[tuple[float, int, int, int] | tuple[float, None, None, None]]:
        """(h_o, A', B, Ĉ) per object height; None where the object is out of reach."""
        check_request(worker_height_cm, 0.0, load_kg)
        rows: list[tuple[float, int, int, int] | tuple[float, None, None, None]] = []
        reach = self.reach_cm(worker_height_cm)
        for h in object_heights_cm:
            if h > reach + 1e-9:
                rows.append((h, None, None, None))
                continue
            a, b = self.scores(worker_height_cm, h)
            rows.append((h, a, b, int(table_c(a + load_score(load_kg), b))))
        return rows
