"""How long a pick really takes: the distribution around its expected duration.

The simulator draws durations from it, and the executor asks it for the expected remaining
time of a pick under way (chapter 6's human completion-time estimate), so the live cell and
the simulator share one model of the worker's variability. A lognormal keeps durations
positive and right-skewed, as measured activity times are; it is given by its mean and its
spread (a coefficient of variation, or the variance of the log). `Lognormal` is the one
distribution of a duration, whether around the station's nominal time (`DurationModel`) or
learned from recorded picks (`cokitting.learning`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol

import numpy as np

from cokitting.model import Agent


class Distribution(StrEnum):
    LOGNORMAL = "lognormal"
    FIXED = "fixed"


#: Below this survival probability the exact conditional mean loses its digits.
_TINY_SURVIVAL = 1e-12


def log_variance(cv: float) -> float:
    """The variance of ``log D`` of a lognormal whose coefficient of variation is ``cv``."""
    return math.log1p(cv**2)


@dataclass(frozen=True)
class Lognormal:
    """A duration: lognormal with this ``mean`` and ``log_var`` (the variance of ``log D``).

    ``log_var = 0`` is a fixed duration (as is a mean of 0 or less).
    """

    mean: float
    log_var: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean) and math.isfinite(self.log_var) and self.log_var >= 0):
            raise ValueError(f"a duration needs a finite mean and log variance >= 0, got {self}")

    @classmethod
    def with_cv(cls, mean: float, cv: float) -> Lognormal:
        return cls(mean, log_variance(cv))

    @property
    def varies(self) -> bool:
        return self.log_var > 0 and self.mean > 0

    @property
    def cv(self) -> float:
        return math.sqrt(math.expm1(self.log_var))

    def _log_parameters(self) -> tuple[float, float]:
        """``(mu, sigma)`` of ``log D``."""
        return math.log(self.mean) - self.log_var / 2, math.sqrt(self.log_var)

    def sample(self, rng: np.random.Generator) -> float:
        """One duration; a fixed one draws nothing from ``rng``."""
        if not self.varies:
            return self.mean
        mu, sigma = self._log_parameters()
        return float(rng.lognormal(mu, sigma))

    def expected_remaining(self, elapsed: float) -> float:
        """``E[D - e | D > e]``: the time a task that has run ``e`` seconds still needs."""
        elapsed = max(elapsed, 0.0)
        if not self.varies:
            return max(self.mean - elapsed, 0.0)
        if elapsed == 0:
            return self.mean
        mu, sigma = self._log_parameters()
        z = (math.log(elapsed) - mu) / sigma
        survival = 0.5 * math.erfc(z / math.sqrt(2))
        if survival > _TINY_SURVIVAL:
            # E[D 1{D > e}] = exp(mu + sigma^2 / 2) * P(Z > z - sigma) for Z standard normal.
            tail_mean = self.mean * 0.5 * math.erfc((z - sigma) / math.sqrt(2))
            return max(tail_mean / survival - elapsed, 0.0)
        # Far in the tail the mean excess of a lognormal tends to sigma^2 e / (log e - mu).
        return sigma * elapsed / z


@dataclass(frozen=True)
class DurationModel:
    """Actual durations around a nominal one: fixed, or lognormal with mean = nominal."""

    distribution: Distribution = Distribution.LOGNORMAL
    cv: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.cv) and self.cv >= 0):
            raise ValueError(f"cv must be a finite number >= 0, got {self.cv}")

    @property
    def varies(self) -> bool:
        return self.distribution == Distribution.LOGNORMAL and self.cv > 0

    def around(self, mean: float) -> Lognormal:
        """The distribution of a task whose expected duration is ``mean``."""
        return Lognormal.with_cv(mean, self.cv) if self.varies else Lognormal(mean)

    def sample(self, rng: np.random.Generator, nominal: float) -> float:
        """One actual duration of a task whose nominal duration is ``nominal``."""
        return self.around(nominal).sample(rng)

    def expected_remaining(self, nominal: float, elapsed: float) -> float:
        """``E[D - e | D > e]``: the time a task that has run ``e`` seconds still needs."""
        return self.around(nominal).expected_remaining(elapsed)


class DurationEstimates(Protocol):
    """What the executor assumes of a pick's duration: the duration its plans use, and the
    distribution of the expected remaining time of a pick under way. ``nominal`` is the
    station's duration of the pick, ``time`` when it starts on the run's clock."""

    def planning_duration(
        self, agent: Agent, object_id: str, nominal: float, time: float
    ) -> float: ...

    def distribution(
        self, agent: Agent, object_id: str, nominal: float, time: float
    ) -> Lognormal: ...


@dataclass(frozen=True)
class NominalDurations:
    """The station's durations: plans use them as they are; the human's vary around them
    by ``human`` (and the robot's by ``robot``)."""

    human: DurationModel = field(default_factory=DurationModel)
    robot: DurationModel = field(default_factory=lambda: DurationModel(Distribution.FIXED))

    def planning_duration(self, agent: Agent, object_id: str, nominal: float, time: float) -> float:
        return nominal

    def distribution(self, agent: Agent, object_id: str, nominal: float, time: float) -> Lognormal:
        model = self.human if agent == Agent.HUMAN else self.robot
        return model.around(nominal)


def ceil_ms(seconds: float) -> float:
    """Round up to the millisecond, so that the scheduler's exact time grid stays coarse."""
    return math.ceil(round(seconds * 1000, 6)) / 1000
