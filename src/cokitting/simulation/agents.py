"""The simulated human and robot: how long each of their tasks actually takes.

Each draw comes from a generator seeded by (seed, agent, kit, task), not from one stream
consumed in execution order, and each object's systematic bias from one seeded by (seed,
agent, object). So the same pick of the same kit draws the same numbers in every mode and
variant of a run with the same seed: the modes are compared on the same worker (common
random numbers), and a change in one plan does not reshuffle later draws. What does differ
between modes is the worker's state, as it would: a worker the robot spares tires less.

The worker's profile (`station.profiles.HumanProfile`) gives the mean of each pick; its
per-pick noise varies around that mean; a delay may come on top.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from cokitting.execution import DurationModel, Lognormal
from cokitting.station.profiles import HumanProfile, RobotProfile

_HUMAN, _ROBOT = 0, 1
#: The task key of the box change (object keys are CRC-32s of the ids, below 2**32).
_BOX_CHANGE = 2**32
#: The kit slot of the per-object bias streams (kit numbers are far below it).
_BIAS = 2**32 + 1
#: Seconds in an hour, for the fatigue per hour of the shift.
_HOUR = 3600.0


def _task_key(object_id: str) -> int:
    return zlib.crc32(object_id.encode("utf-8"))


@lru_cache(maxsize=4096)
def _object_bias(seed: int, agent: int, object_id: str, bias_cv: float) -> float:
    """A seeded per-object factor: lognormal with mean 1 and coefficient of variation
    ``bias_cv`` (the same standard normal draw for every ``bias_cv``)."""
    if bias_cv == 0:
        return 1.0
    z = np.random.default_rng([seed, agent, _BIAS, _task_key(object_id)]).standard_normal()
    log_var = math.log1p(bias_cv**2)
    return math.exp(math.sqrt(log_var) * float(z) - log_var / 2)


def _human_profile(picks: HumanProfile | DurationModel) -> HumanProfile:
    """A bare noise model is the nominal profile with that noise, as in the station file."""
    if isinstance(picks, HumanProfile):
        return picks
    return HumanProfile(profile="nominal", distribution=picks.distribution, cv=picks.cv)


def _robot_profile(picks: RobotProfile | DurationModel) -> RobotProfile:
    if isinstance(picks, RobotProfile):
        return picks
    return RobotProfile(profile="nominal", distribution=picks.distribution, cv=picks.cv)


@dataclass(frozen=True)
class WorkState:
    """Where the worker is in the shift: kit number (from 1), hours, strain picked so far."""

    kit_number: int = 1
    hours: float = 0.0
    strain: float = 0.0


@dataclass(frozen=True)
class SimulatedHuman:
    """A worker whose picks follow a profile, seeded; ``strains`` are the objects' REBA
    scores (needed when the profile slows down with strain)."""

    picks: HumanProfile | DurationModel
    box_change: DurationModel
    seed: int
    strains: Mapping[str, float] = field(default_factory=dict)

    @cached_property
    def profile(self) -> HumanProfile:
        return _human_profile(self.picks)

    def bias(self, object_id: str) -> float:
        """The worker's systematic factor on this object."""
        return _object_bias(self.seed, _HUMAN, object_id, self.profile.bias_cv)

    def strain_of(self, object_id: str) -> float:
        """The REBA score of a pick of this object, as far as the profile needs it."""
        profile = self.profile
        if profile.strain_slowdown == 0 and profile.fatigue.per_1000_strain == 0:
            return 0.0
        try:
            return self.strains[object_id]
        except KeyError:
            message = f"the simulated worker has no strain for object {object_id!r}"
            raise ValueError(message) from None

    def _base_mean(self, object_id: str, nominal: float, state: WorkState) -> float:
        """The mean of a pick without its delays."""
        p = self.profile
        return (
            nominal
            * p.duration_factor
            * self.bias(object_id)
            * (1 + p.strain_slowdown * self.strain_of(object_id))
            * p.warmup.factor(state.kit_number)
            * p.fatigue.factor(state.hours, state.strain)
        )

    def mean_pick_duration(self, object_id: str, nominal: float, state: WorkState) -> float:
        """The true mean of a pick of this object in this state, delays included."""
        return self._base_mean(object_id, nominal, state) + self.profile.delays.expected

    def pick_duration(self, kit: int, object_id: str, nominal: float, state: WorkState) -> float:
        """One pick, drawn from the stream of (seed, human, kit, object)."""
        p = self.profile
        mean = self._base_mean(object_id, nominal, state)
        noise = p.noise()
        if not noise.varies and p.delays.probability == 0:
            return mean
        rng = np.random.default_rng([self.seed, _HUMAN, kit, _task_key(object_id)])
        duration = noise.sample(rng, mean)
        if p.delays.probability > 0 and rng.random() < p.delays.probability:
            duration += Lognormal.with_cv(p.delays.mean, p.delays.cv).sample(rng)
        return duration

    def box_change_duration(self, kit: int, nominal: float) -> float:
        if not self.box_change.varies:
            return nominal
        rng = np.random.default_rng([self.seed, _HUMAN, kit, _BOX_CHANGE])
        return self.box_change.sample(rng, nominal)

    def start_shift(self, start: float = 0.0) -> HumanShift:
        """The worker at the start of a shift (of a run) that begins at ``start`` seconds."""
        return HumanShift(self, start)


class HumanShift:
    """The simulated worker through one shift: keeps the strain picked so far."""

    def __init__(self, human: SimulatedHuman, start: float) -> None:
        self.human = human
        self.start = start
        self.strain = 0.0

    def state(self, kit: int, time: float) -> WorkState:
        """The state at ``time`` seconds of the run, in kit ``kit`` (from 0)."""
        return WorkState(kit + 1, max(time - self.start, 0.0) / _HOUR, self.strain)

    def pick_duration(self, kit: int, object_id: str, nominal: float, time: float) -> float:
        """A pick starting at ``time``; its strain then counts for the picks after it."""
        duration = self.human.pick_duration(kit, object_id, nominal, self.state(kit, time))
        self.strain += self.human.strain_of(object_id)
        return duration

    def box_change_duration(self, kit: int, nominal: float) -> float:
        return self.human.box_change_duration(kit, nominal)


@dataclass(frozen=True)
class SimulatedRobot:
    """A robot whose picks follow a profile: ``D^r`` times a per-object factor, with noise."""

    picks: RobotProfile | DurationModel
    seed: int

    @cached_property
    def profile(self) -> RobotProfile:
        return _robot_profile(self.picks)

    def mean_pick_duration(self, object_id: str, nominal: float) -> float:
        p = self.profile
        return nominal * p.duration_factor * _object_bias(self.seed, _ROBOT, object_id, p.bias_cv)

    def pick_duration(self, kit: int, object_id: str, nominal: float) -> float:
        mean = self.mean_pick_duration(object_id, nominal)
        noise = self.profile.noise()
        if not noise.varies:
            return mean
        rng = np.random.default_rng([self.seed, _ROBOT, kit, _task_key(object_id)])
        return noise.sample(rng, mean)
