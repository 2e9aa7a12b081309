"""How the simulated worker and robot really behave: profiles of their durations.

A station's `simulation.human` and `simulation.robot` are profiles: a bundled one by name,
with any of its fields overridden, or (the older form) just ``{distribution, cv}``, the
`nominal` profile with that per-pick noise (``cv`` 0 when left out, as before).

A simulated human pick of object ``i`` at kit ``k`` lasts, on average,

    D_i^h * duration_factor * bias_i * (1 + strain_slowdown * s_i) * warmup(k) * fatigue

plus, with probability ``delays.probability``, a delay of mean ``delays.mean`` seconds;
around that mean each pick varies by the per-pick noise (lognormal, ``cv``). ``bias_i`` is a
seeded per-object factor (lognormal, mean 1, ``bias_cv``), ``s_i`` the pick's REBA score,
``warmup(k) = 1 + warmup.first_kit * k ** log2(warmup.learning_rate)`` (De Jong's learning
curve, normalised to the steady state, ``k`` from 1) and ``fatigue = 1 + fatigue.per_hour *
hours + fatigue.per_1000_strain * strain / 1000`` (hours since the shift's start, the strain
the worker has picked so far). A robot pick lasts ``D_i^r * duration_factor * bias_i`` with
its own noise.

Where the bundled numbers come from (the sources were read for the shape of each effect;
where a source gives no figure for this task, the number is said to be a guess):

* Per-pick noise: lognormal, as activity times are (Trietsch, Mazmanyan, Gevorgyan & Baker
  2012, "Modeling activity times by the Parkinson distribution with a lognormal core",
  EJOR; Dudley's work-time distributions of unpaced manual elements are positively skewed,
  with coefficients of variation that differ widely between elements). cv 0.25 is the
  bundled station's value (a guess the project has used from the start).
* Overall speed (``duration_factor``): 500 people doing one identical task took from 0.28
  to 0.63 min per piece (the work-time distribution quoted in work-measurement texts after
  Buffa), about ±3 standard deviations of 13 % around the mean. So a worker other than the
  one ``D^h`` was timed on is typically 10-15 % off (`typical`: 1.1, one such deviation;
  `novice`: 1.3, about two).
* Per-object bias (``bias_cv``): a guess. ``D^h`` of the thesis were timed once per object
  (section 5.2.1); another worker's height, reach and hand change them object by object.
* Strain slowdown per REBA point: a guess (harder postures are slower; no figure found for
  picking).
* Warm-up: learning in order picking follows Wright's and De Jong's curves (Grosse & Glock
  2013, "An experimental investigation of learning effects in order picking systems",
  J. Manuf. Technol. Manag. 24(6); Grosse & Glock 2015, IJPE 170). A learning rate of 0.8
  is Wright's classic figure; the first kit's extra time (15 % for a trained worker starting
  a shift, 50 % for a novice) is a guess.
* Fatigue: it grows with time on shift and with load (Rosa, Bonnet & Cole 1998, Human
  Factors 40(1); Jaber, Givi & Neumann 2013, the learning-forgetting-fatigue-recovery
  model); the rates per hour and per 1000 REBA points are guesses.
* Delays (a dropped part, a look at the order): probability and length are guesses.
* Robot: the thesis measured ``D^r`` by running each trajectory (section 5.2.1), so its real
  times should differ little: `typical` has a 5 % per-object bias and 2 % noise (guesses).
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from cokitting.bounds import MAX_PICK_SECONDS, Number
from cokitting.execution import Distribution, DurationModel

_FROZEN = ConfigDict(frozen=True, extra="forbid")

HumanProfileName = Literal["nominal", "typical", "novice", "tiring"]
RobotProfileName = Literal["nominal", "typical"]


class Warmup(BaseModel):
    """Slower first kits: ``first_kit`` extra at kit 1, decaying as a De Jong learning curve."""

    model_config = _FROZEN

    first_kit: Number = Field(default=0.0, ge=0, le=5)  # 0.15: the first kit takes 15 % longer
    learning_rate: Number = Field(default=0.8, gt=0, lt=1)  # the extra at kit 2k / at kit k

    def factor(self, kit_number: int) -> float:
        """The warm-up factor of the ``kit_number``-th kit (from 1)."""
        if self.first_kit == 0:
            return 1.0
        return 1.0 + self.first_kit * math.pow(kit_number, math.log2(self.learning_rate))


class Fatigue(BaseModel):
    """Slower as the shift goes on: per hour since its start, per 1000 REBA points picked."""

    model_config = _FROZEN

    per_hour: Number = Field(default=0.0, ge=0, le=5)
    per_1000_strain: Number = Field(default=0.0, ge=0, le=5)

    def factor(self, hours: float, strain: float) -> float:
        return 1.0 + self.per_hour * hours + self.per_1000_strain * strain / 1000


class Delays(BaseModel):
    """Now and then a pick takes far longer: ``probability`` per pick, lognormal length."""

    model_config = _FROZEN

    probability: Number = Field(default=0.0, ge=0, le=1)
    mean: Number = Field(default=10.0, gt=0, le=MAX_PICK_SECONDS)  # s
    cv: Number = Field(default=0.5, ge=0, le=3)

    @property
    def expected(self) -> float:
        """The delay a pick adds on average."""
        return self.probability * self.mean


def _merge(base: dict[str, Any], given: dict[str, Any]) -> dict[str, Any]:
    """``given`` over ``base``, one level of nested mappings merged field by field."""
    merged = dict(base)
    for key, value in given.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merged[key] = {**base[key], **value}
        else:
            merged[key] = value
    return merged


def _resolve(data: Any, bundled: dict[str, dict[str, Any]], legacy: dict[str, Any]) -> Any:
    """A profile's fields: the named bundled profile under the given ones; without a name,
    the older ``{distribution, cv}`` form over ``legacy``. An unknown name is left to the
    field's own check, which names it."""
    if not isinstance(data, dict):
        return data
    name = data.get("profile")
    if name is None:
        return _merge(legacy, data)
    if isinstance(name, str) and name in bundled:
        return _merge(bundled[name], data)
    return data


class HumanProfile(BaseModel):
    """How the simulated worker's picks last (the module's docstring gives the formula)."""

    model_config = _FROZEN

    profile: HumanProfileName = "nominal"
    distribution: Distribution = Distribution.LOGNORMAL
    cv: Number = Field(default=0.25, ge=0, le=3)  # per-pick noise
    bias_cv: Number = Field(default=0.0, ge=0, le=3)  # per-object systematic factor
    duration_factor: Number = Field(default=1.0, gt=0, le=10)  # 1.1: 10 % slower than D^h
    strain_slowdown: Number = Field(default=0.0, ge=0, le=1)  # per REBA point of the pick
    warmup: Warmup = Warmup()
    fatigue: Fatigue = Fatigue()
    delays: Delays = Delays()

    @model_validator(mode="before")
    @classmethod
    def _from_bundled(cls, data: Any) -> Any:
        return _resolve(data, HUMAN_PROFILES, {"profile": "nominal", "cv": 0.0})

    def noise(self) -> DurationModel:
        """The per-pick noise around a pick's mean."""
        return DurationModel(self.distribution, self.cv)

    @property
    def pick_cv(self) -> float:
        """How much one pick varies around its mean (0 for fixed durations)."""
        return self.cv if self.noise().varies else 0.0


class RobotProfile(BaseModel):
    """How the simulated robot's picks last: ``D^r * duration_factor * bias_i``, with noise."""

    model_config = _FROZEN

    profile: RobotProfileName = "nominal"
    distribution: Distribution = Distribution.FIXED
    cv: Number = Field(default=0.0, ge=0, le=3)
    bias_cv: Number = Field(default=0.0, ge=0, le=3)
    duration_factor: Number = Field(default=1.0, gt=0, le=10)

    @model_validator(mode="before")
    @classmethod
    def _from_bundled(cls, data: Any) -> Any:
        return _resolve(
            data, ROBOT_PROFILES, {"profile": "nominal", "distribution": "lognormal", "cv": 0.0}
        )

    def noise(self) -> DurationModel:
        return DurationModel(self.distribution, self.cv)


#: The bundled worker profiles, as overrides of the field defaults (sources: module docstring).
HUMAN_PROFILES: dict[str, dict[str, Any]] = {
    # the bundled station's worker as it has always been: unbiased around D^h, cv 0.25
    "nominal": {},
    "typical": {
        "duration_factor": 1.1,  # one between-worker deviation slower (Buffa's 500 workers)
        "bias_cv": 0.2,  # guess
        "strain_slowdown": 0.01,  # guess: +1 % per REBA point
        "warmup": {"first_kit": 0.15, "learning_rate": 0.8},  # Wright's 80 %; 15 %: guess
        "fatigue": {"per_hour": 0.02},  # guess: +2 % per hour
        "delays": {"probability": 0.02, "mean": 8.0, "cv": 0.5},  # guess
    },
    "novice": {
        "cv": 0.35,  # guess: a novice is less regular
        "duration_factor": 1.3,  # about two between-worker deviations slower
        "bias_cv": 0.3,  # guess
        "strain_slowdown": 0.02,  # guess
        "warmup": {"first_kit": 0.5, "learning_rate": 0.85},  # a learning curve; guesses
        "fatigue": {"per_hour": 0.03},  # guess
        "delays": {"probability": 0.05, "mean": 10.0, "cv": 0.6},  # guess
    },
    "tiring": {
        "bias_cv": 0.15,  # guess
        "strain_slowdown": 0.02,  # guess
        "fatigue": {"per_hour": 0.05, "per_1000_strain": 0.03},  # guesses
        "delays": {"probability": 0.03, "mean": 10.0, "cv": 0.5},  # guess
    },
}

#: The bundled robot profiles.
ROBOT_PROFILES: dict[str, dict[str, Any]] = {
    "nominal": {},  # exactly D^r
    "typical": {"distribution": "lognormal", "cv": 0.02, "bias_cv": 0.05},  # guesses
}
