"""The indices of thesis section 5.3, computed from executed kits.

For kit ``i``: productivity ``λ_i = |K_i| / T̄_i``, average strain ``e_i = Γ̄_i / (human
picks)`` and cost ``f̄_i = α T̄_i / T_max^I + (1 - α) Γ̄_i / S_max^I`` with the bounds of the
kit's first schedule. For the run: their means weighted by the kit durations ``T̄_i``,
``Λ``, ``E`` and ``Δ``, and the weighted median and quartiles the thesis's box plots show.
``T̄_i`` runs from the start of the kit's box change to the end of its last pick.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cokitting.execution.indices import INDICES
from cokitting.execution.records import KitRecord
from cokitting.model import Agent

#: The indices, by the names the JSON output and the store use.


@dataclass(frozen=True)
class KitMetrics:
    """The indices of one kit."""

    kit: int
    objects: int  # |K_i|
    duration: float  # T̄_i
    human_picks: int
    total_strain: float  # Γ̄_i
    productivity: float  # λ_i, objects per second
    strain: float  # e_i; 0 when the human picks nothing
    cost: float  # f̄_i

    @classmethod
    def of(cls, kit: KitRecord) -> KitMetrics:
        human = [p for p in kit.picks if p.agent == Agent.HUMAN]
        total_strain = float(sum(p.strain for p in human))
        duration = kit.duration
        time_term = duration / kit.t_max if kit.t_max > 0 else 0.0
        strain_term = total_strain / kit.s_max if kit.s_max > 0 else 0.0
        return cls(
            kit=kit.kit,
            objects=len(kit.objects),
            duration=duration,
            human_picks=len(human),
            total_strain=total_strain,
            productivity=len(kit.objects) / duration if duration > 0 else 0.0,
            strain=total_strain / len(human) if human else 0.0,
            cost=kit.alpha * time_term + (1 - kit.alpha) * strain_term,
        )


@dataclass(frozen=True)
class Spread:
    """A weighted box: median, quartiles, whiskers (the furthest values within 1.5 IQR)."""

    median: float
    q1: float
    q3: float
    low: float
    high: float
    outliers: tuple[float, ...]


def weighted_quantile(values: Sequence[float], weights: Sequence[float], q: float) -> float:
    """The ``q``-quantile of ``values`` weighted by ``weights``: the inverse of the weighted CDF."""
    return float(
        np.quantile(np.asarray(values), q, weights=np.asarray(weights), method="inverted_cdf")
    )


def weighted_spread(values: Sequence[float], weights: Sequence[float]) -> Spread:
    """The weighted box plot statistics of ``values``."""
    q1, median, q3 = (weighted_quantile(values, weights, q) for q in (0.25, 0.5, 0.75))
    reach = 1.5 * (q3 - q1)
    inside = [v for v in values if q1 - reach <= v <= q3 + reach]
    outliers = tuple(v for v in values if not q1 - reach <= v <= q3 + reach)
    return Spread(median, q1, q3, min(inside), max(inside), outliers)


def weighted_mean(values: Sequence[float], weights: Sequence[float]) -> float:
    total = float(sum(weights))
    return float(sum(v * w for v, w in zip(values, weights, strict=True))) / total if total else 0.0


@dataclass(frozen=True)
class RunMetrics:
    """The indices of a run of kits ``P``: per kit, and their duration-weighted means."""

    kits: tuple[KitMetrics, ...]

    @classmethod
    def of(cls, kits: Sequence[KitRecord]) -> RunMetrics:
        return cls(tuple(KitMetrics.of(k) for k in kits))

    def values(self, index: str) -> list[float]:
        if index not in INDICES:
            raise KeyError(index)
        return [float(getattr(k, index)) for k in self.kits]

    @property
    def weights(self) -> list[float]:
        return [k.duration for k in self.kits]

    def mean(self, index: str) -> float:
        """``Λ``, ``E`` or ``Δ``: the kit index weighted by the kit durations."""
        return weighted_mean(self.values(index), self.weights)

    def spread(self, index: str) -> Spread:
        return weighted_spread(self.values(index), self.weights)

    @property
    def productivity(self) -> float:
        """``Λ``, objects per second."""
        return self.mean("productivity")

    @property
    def strain(self) -> float:
        """``E``, REBA points per human pick."""
        return self.mean("strain")

    @property
    def cost(self) -> float:
        """``Δ``."""
        return self.mean("cost")

    @property
    def summary(self) -> dict[str, float]:
        return {index: self.mean(index) for index in INDICES}


def change_percent(value: float, baseline: float) -> float:
    """How much ``value`` differs from ``baseline``, in percent of the baseline."""
    return 100.0 * (value - baseline) / baseline if baseline else 0.0
