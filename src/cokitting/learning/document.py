"""A learned model as a versioned document: what `cokit worker export` writes, and what
another station starts from.

The document holds the model's sufficient statistics and priors (not the picks), so a
station that starts from it goes on learning exactly as the exporting one would have.
Reading one validates every field and names the wrong ones.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from cokitting.bounds import Flag, Number, Whole
from cokitting.learning.durations import LearnedDurations, Prior
from cokitting.model import validation_problems

FORMAT = "cokitting-worker-durations"
VERSION = 1

_FROZEN = ConfigDict(frozen=True, extra="forbid")


class DocumentError(ValueError):
    """A document that is not a model this version can read; the message names the fields."""


def _finite(value: float) -> float:
    if not math.isfinite(value):
        raise ValueError("must be a finite number")
    return value


class ObjectDocument(BaseModel):
    """One object's picks kept: count, means and centred sums of log ratio and hours."""

    model_config = _FROZEN

    picks: Whole = Field(ge=0)
    excluded: Whole = Field(default=0, ge=0)
    mean_log_ratio: Number = 0.0
    mean_hours: float = 0.0
    log_ratio_sum_squares: Number = Field(default=0.0, ge=0)
    hours_sum_squares: Number = Field(default=0.0, ge=0)
    cross_sum: Number = 0.0

    _checked = field_validator(
        "mean_log_ratio",
        "mean_hours",
        "log_ratio_sum_squares",
        "hours_sum_squares",
        "cross_sum",
    )(_finite)


class PriorDocument(BaseModel):
    model_config = _FROZEN

    noise_cv: Number = Field(gt=0)
    bias_cv: Number = Field(gt=0)
    speed_cv: Number = Field(gt=0)
    noise_weight: Number = Field(gt=0)
    drift: Flag
    drift_sd: Number = Field(gt=0)
    outlier_ratio: Number = Field(gt=1)

    _checked = field_validator(
        "noise_cv", "bias_cv", "speed_cv", "noise_weight", "drift_sd", "outlier_ratio"
    )(_finite)


class ReferenceDocument(BaseModel):
    """The outlier reference as of the last checkpoint, and the next checkpoint."""

    model_config = _FROZEN

    speed: Number = Field(gt=0)
    drift: Number
    ratios: dict[str, float]
    next_checkpoint: Whole = Field(ge=1)

    _checked = field_validator("speed", "drift")(_finite)


class AgentDocument(BaseModel):
    model_config = _FROZEN

    prior: PriorDocument
    objects: dict[str, ObjectDocument]
    within_sums: tuple[float, float, float]  # the objects' centred sums: rr, hh, hr
    reference: ReferenceDocument

    @field_validator("within_sums")
    @classmethod
    def _finite_sums(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        for number in value:
            _finite(number)
        return value


class WorkerDocument(BaseModel):
    """A worker's learned durations, and the robot's, at the station they come from."""

    model_config = _FROZEN

    format: Literal["cokitting-worker-durations"]
    version: Literal[1]
    worker: str = Field(min_length=1)
    station: str = ""
    human: AgentDocument
    robot: AgentDocument


def document(model: LearnedDurations, worker: str, station: str = "") -> dict[str, Any]:
    """The model as a JSON-ready document."""
    return WorkerDocument(
        format=FORMAT,
        version=VERSION,
        worker=worker,
        station=station,
        human=AgentDocument.model_validate(model.human.state()),
        robot=AgentDocument.model_validate(model.robot.state()),
    ).model_dump(mode="json")


def read_document(data: Any, source: str | None = None) -> tuple[WorkerDocument, LearnedDurations]:
    """The document and the model it holds, or `DocumentError` naming what is wrong."""
    where = f"{source}: " if source else ""
    if not isinstance(data, dict):
        raise DocumentError(f"{where}a worker model is a JSON object")
    if data.get("format") != FORMAT:
        raise DocumentError(f"{where}format: not a worker model (expected {FORMAT!r})")
    if data.get("version") != VERSION:
        raise DocumentError(
            f"{where}version: {data.get('version')!r} is not one this CoKitting reads ({VERSION})"
        )
    try:
        parsed = WorkerDocument.model_validate(data)
    except ValidationError as exc:
        raise DocumentError(where + "; ".join(validation_problems(exc, data))) from None
    model = LearnedDurations(
        Prior(**parsed.human.prior.model_dump()), Prior(**parsed.robot.prior.model_dump())
    )
    model.human.restore(parsed.human.model_dump())
    model.robot.restore(parsed.robot.model_dump())
    return parsed, model
