"""Pick durations learned from recorded picks: per worker (and robot) and object.

The model, per agent: the log of each pick's ratio to its nominal duration is

    log(d / D_i) = theta + delta_i + beta * h + noise,   noise ~ N(-sigma^2 / 2, sigma^2)

so that ``exp(theta + delta_i + beta h)`` is the object's mean ratio ``h`` hours into the
shift. ``theta`` is the agent's overall speed (prior N(0, log(1 + speed_cv^2))); ``delta_i``
how one object departs from it (prior N(0, tau^2)), so that an object with few picks is
shrunk toward the agent's speed and an object never picked gets the speed alone. ``tau^2``
is estimated from how far the objects' means spread beyond their noise (DerSimonian and
Laird's estimate, with the prior ``log(1 + bias_cv^2)`` worth `BIAS_WEIGHT` objects), so a
worker whose objects are alike is shrunk hard. ``beta`` is a drift per hour of the shift
(prior N(0, drift_sd^2); it can be turned off), ``sigma^2`` the per-pick spread, pooled
over the objects (prior: ``noise_cv`` worth ``noise_weight`` picks). With no picks the mean
ratio is 1 and the spread ``noise_cv``: nominal. The estimates are posterior means given
the pooled spread, drift and ``tau^2`` (empirical Bayes).

The drift is on by default because it earns its keep: on the simulated `tiring` worker it
halves the error of the learned durations after 100 kits (11 % to 6 %), and where there is no
drift it costs under a point (`benchmarks/worker.py` measures both).

It learns from sufficient statistics (each object's count, means and centred sums of log
ratio and hours), merged by one rule (Chan's parallel update; with one pick it is Welford's)
whether picks come one by one or as columns of thousands; an estimate costs one pass over
the objects. A pick longer than ``outlier_ratio`` (10) times the object's estimate is not a
pick (the worker left for a break, the cell was stopped): it is counted, and left out of the
fit. The estimate it is compared with is the model's as it stood at the last checkpoint
(after 1, 2, 4, 8, ... picks kept), so that which picks are left out
depends only on the picks and their order: a model fitted from a store and then fed a run's
picks one by one is the same whenever it is rebuilt that way.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

import numpy as np

from cokitting.bounds import MAX_PICK_SECONDS
from cokitting.execution.durations import Lognormal, log_variance
from cokitting.execution.records import ExecutedPick
from cokitting.model import Agent

#: Seconds in an hour: the drift is per hour of the run's clock (the shift's).
HOUR = 3600.0
#: Planning durations go to the plans on this grid (s): the grid of the station's nominal
#: durations, so that learned durations do not make the solver's time grid finer.
PLANNING_STEP = 0.01
#: The prior spread of the objects around the speed (``bias_cv``) counts as this many objects.
BIAS_WEIGHT = 4.0
#: The least spread of the objects (log variance; a 1 % cv): never all objects alike.
MIN_BIAS_VAR = 1e-4


@dataclass(frozen=True)
class Prior:
    """What an agent's model assumes before its picks; the defaults are the human's."""

    noise_cv: float = 0.25  # per-pick spread (the bundled station's simulated worker)
    bias_cv: float = 0.2  # how far one object's mean may sit from the agent's speed
    speed_cv: float = 0.3  # how far the agent's overall speed may sit from nominal
    noise_weight: float = 10.0  # the prior spread counts as this many picks
    drift: bool = True  # fit a drift per hour of the shift
    drift_sd: float = 0.1  # prior sd of the drift, in log ratio per hour
    outlier_ratio: float = 10.0

    def __post_init__(self) -> None:
        for name in ("noise_cv", "bias_cv", "speed_cv", "noise_weight", "drift_sd"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value}")
        if not (math.isfinite(self.outlier_ratio) and self.outlier_ratio > 1):
            raise ValueError(f"outlier_ratio must be a finite number > 1, got {self.outlier_ratio}")


#: The robot's prior: its times were measured by running each trajectory (thesis 5.2.1).
ROBOT_PRIOR = Prior(noise_cv=0.05, bias_cv=0.05, speed_cv=0.1)


def next_checkpoint(kept: int) -> int:
    """The count of picks kept at which the outlier reference is next refreshed: the next
    power of two (an estimate moves less the more picks it rests on)."""
    return 1 << kept.bit_length()


def _positive(value: float) -> bool:
    return math.isfinite(value) and value > 0


class _ObjectStats:
    """One object's picks kept: count, means and centred sums of log ratio r and hours h."""

    __slots__ = ("c_hh", "c_hr", "c_rr", "excluded", "mean_h", "mean_r", "n")

    def __init__(self) -> None:
        self.n = 0
        self.excluded = 0
        self.mean_r = self.mean_h = 0.0
        self.c_rr = self.c_hh = self.c_hr = 0.0

    def merge(self, batch: _Batch) -> None:
        """Add a batch of picks given by its own means and centred sums (Chan et al.)."""
        n = batch.n
        total = self.n + n
        d_r, d_h = batch.mean_r - self.mean_r, batch.mean_h - self.mean_h
        cross = self.n * n / total
        self.mean_r += d_r * n / total
        self.mean_h += d_h * n / total
        self.c_rr += batch.c_rr + d_r * d_r * cross
        self.c_hh += batch.c_hh + d_h * d_h * cross
        self.c_hr += batch.c_hr + d_r * d_h * cross
        self.n = total


class _Batch(NamedTuple):
    """Picks of one object: count, means and centred sums of log ratio r and hours h."""

    n: int
    mean_r: float
    mean_h: float
    c_rr: float = 0.0
    c_hh: float = 0.0
    c_hr: float = 0.0


@dataclass(frozen=True)
class _Pooled:
    """The agent-wide estimates (logs): speed and its variance, drift, per-pick variance,
    the objects' spread around the speed."""

    theta: float
    theta_var: float
    beta: float
    log_var: float
    bias_var: float


@dataclass(frozen=True)
class ObjectEstimate:
    """What the model knows of one object: its mean ratio to nominal at hour 0, and more."""

    object: str
    picks: int  # kept in the fit
    excluded: int  # left out as not picks
    ratio: float  # mean duration / nominal at the shift's start
    ratio_sd: float  # the relative uncertainty of that ratio
    noise_cv: float  # the per-pick spread around the mean


class AgentDurations:
    """The learned durations of one agent (a worker, or the robot) per object."""

    def __init__(self, prior: Prior = Prior()) -> None:
        self.prior = prior
        self._bias_var = log_variance(prior.bias_cv)
        self._objects: dict[str, _ObjectStats] = {}
        self._kept = 0
        self._seen: list[_ObjectStats] = []  # the objects with picks kept, as they came
        self._within = (0.0, 0.0, 0.0)  # all objects' centred sums: rr, hh, hr
        self._pooled: _Pooled | None = None  # cache, None when a pick came since
        # the outlier reference: each object's mean ratio, the speed for the others, drift
        self._reference_ratios: dict[str, float] = {}
        self._reference_speed = 1.0
        self._reference_beta = 0.0
        self._checkpoint = next_checkpoint(0)

    # ---- learning ----------------------------------------------------------------------

    def observe(self, object_id: str, duration: float, nominal: float, hours: float) -> bool:
        """Learn from one pick; returns False when it is left out as not a pick."""
        stats = self._objects.setdefault(object_id, _ObjectStats())
        if not (_positive(duration) and _positive(nominal)):
            stats.excluded += 1
            return False
        ratio = duration / nominal
        reference = self._reference_ratios.get(object_id, self._reference_speed)
        if self._reference_beta:
            reference *= math.exp(self._reference_beta * hours)
        if ratio > self.prior.outlier_ratio * reference:
            stats.excluded += 1
            return False
        self._merge(stats, _Batch(1, math.log(ratio), hours))
        self._refresh_reference_at_checkpoint()
        return True

    def observe_columns(
        self,
        objects: Sequence[str],
        durations: Sequence[float] | np.ndarray,
        nominals: Sequence[float] | np.ndarray,
        hours: Sequence[float] | np.ndarray,
    ) -> int:
        """Learn from many picks at once, as `observe` would one by one; returns how many
        were kept."""
        d = np.asarray(durations, dtype=float)
        nominal = np.asarray(nominals, dtype=float)
        h = np.asarray(hours, dtype=float)
        if not len(d) == len(nominal) == len(h) == len(objects):
            raise ValueError("objects, durations, nominals and hours differ in length")
        for object_id in dict.fromkeys(objects):
            self._objects.setdefault(object_id, _ObjectStats())
        names = list(self._objects)
        index = {o: i for i, o in enumerate(names)}
        codes = np.fromiter((index[o] for o in objects), dtype=np.intp, count=len(objects))
        with np.errstate(divide="ignore", invalid="ignore"):
            valid = np.isfinite(d) & (d > 0) & np.isfinite(nominal) & (nominal > 0)
            log_ratio = np.where(valid, np.log(np.where(valid, d / nominal, 1.0)), np.nan)
        kept_before, start = self._kept, 0
        while start < len(d):
            needed = self._checkpoint - self._kept
            stop = min(len(d), start + 2 * needed + 64)
            speed = self._reference_speed
            reference = np.array([self._reference_ratios.get(o, speed) for o in names])
            bound = np.log(self.prior.outlier_ratio * reference[codes[start:stop]])
            bound += self._reference_beta * h[start:stop]
            keep = valid[start:stop] & (log_ratio[start:stop] <= bound)
            count = np.cumsum(keep)
            if count.size and count[-1] >= needed:
                stop = start + int(np.searchsorted(count, needed)) + 1
                keep = keep[: stop - start]
            batch = slice(start, stop)
            self._merge_columns(codes[batch], log_ratio[batch], h[batch], keep, names)
            self._refresh_reference_at_checkpoint()
            start = stop
        return self._kept - kept_before

    def _merge_columns(
        self, codes: np.ndarray, r: np.ndarray, h: np.ndarray, keep: np.ndarray, names: list[str]
    ) -> None:
        """Merge one batch into the objects' statistics (their own means and centred sums)."""
        size = len(names)
        excluded = np.bincount(codes[~keep], minlength=size)
        codes, r, h = codes[keep], r[keep], h[keep]
        n = np.bincount(codes, minlength=size)
        seen = n > 0
        mean_r = np.bincount(codes, r, size)[seen] / n[seen]
        mean_h = np.bincount(codes, h, size)[seen] / n[seen]
        full_r = np.zeros(size)
        full_h = np.zeros(size)
        full_r[seen], full_h[seen] = mean_r, mean_h
        d_r, d_h = r - full_r[codes], h - full_h[codes]
        c_rr = np.bincount(codes, d_r * d_r, size)[seen]
        c_hh = np.bincount(codes, d_h * d_h, size)[seen]
        c_hr = np.bincount(codes, d_r * d_h, size)[seen]
        for i in np.flatnonzero(excluded):
            self._objects[names[i]].excluded += int(excluded[i])
        for k, i in enumerate(np.flatnonzero(seen)):
            batch = _Batch(
                int(n[i]),
                float(mean_r[k]),
                float(mean_h[k]),
                float(c_rr[k]),
                float(c_hh[k]),
                float(c_hr[k]),
            )
            self._merge(self._objects[names[i]], batch)

    def _merge(self, stats: _ObjectStats, batch: _Batch) -> None:
        first = stats.n == 0
        before = (stats.c_rr, stats.c_hh, stats.c_hr)
        stats.merge(batch)
        if first:  # in the objects' order, whatever order their first picks kept came in
            self._seen = [s for s in self._objects.values() if s.n]
        c_rr, c_hh, c_hr = self._within
        self._within = (
            c_rr + stats.c_rr - before[0],
            c_hh + stats.c_hh - before[1],
            c_hr + stats.c_hr - before[2],
        )
        self._kept += batch.n
        self._pooled = None

    def _refresh_reference_at_checkpoint(self) -> None:
        """At a checkpoint: each object's mean ratio (at hour 0) and the drift become the
        outlier reference."""
        if self._kept < self._checkpoint:
            return
        pooled = self._current()
        self._reference_speed = math.exp(pooled.theta)
        self._reference_beta = pooled.beta
        self._reference_ratios = {
            o: math.exp(self._shrunk(s, pooled)[0]) for o, s in self._objects.items() if s.n
        }
        self._checkpoint = next_checkpoint(self._kept)

    # ---- state -------------------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """Everything the model has learned, as plain data (`learning.document`)."""
        return {
            "prior": asdict(self.prior),
            "objects": {
                o: {
                    "picks": s.n,
                    "excluded": s.excluded,
                    "mean_log_ratio": s.mean_r,
                    "mean_hours": s.mean_h,
                    "log_ratio_sum_squares": s.c_rr,
                    "hours_sum_squares": s.c_hh,
                    "cross_sum": s.c_hr,
                }
                for o, s in self._objects.items()
            },
            "within_sums": list(self._within),
            "reference": {
                "speed": self._reference_speed,
                "drift": self._reference_beta,
                "ratios": dict(self._reference_ratios),
                "next_checkpoint": self._checkpoint,
            },
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Take up a state `state` gave (under the same prior)."""
        self._objects = {}
        for o, data in state["objects"].items():
            stats = self._objects[o] = _ObjectStats()
            stats.n, stats.excluded = data["picks"], data["excluded"]
            stats.mean_r, stats.mean_h = data["mean_log_ratio"], data["mean_hours"]
            stats.c_rr, stats.c_hh = data["log_ratio_sum_squares"], data["hours_sum_squares"]
            stats.c_hr = data["cross_sum"]
        self._kept = sum(s.n for s in self._objects.values())
        self._seen = [s for s in self._objects.values() if s.n]
        c_rr, c_hh, c_hr = state["within_sums"]
        self._within = (c_rr, c_hh, c_hr)
        reference = state["reference"]
        self._reference_speed, self._reference_beta = reference["speed"], reference["drift"]
        self._reference_ratios = dict(reference["ratios"])
        self._checkpoint = reference["next_checkpoint"]
        self._pooled = None

    # ---- estimating --------------------------------------------------------------------

    @property
    def picks(self) -> int:
        """The picks kept in the fit."""
        return self._kept

    @property
    def objects(self) -> tuple[str, ...]:
        """The objects with recorded picks (kept or not), in the order they first came."""
        return tuple(self._objects)

    def _current(self) -> _Pooled:
        if self._pooled is None:
            self._pooled = self._pool()
        return self._pooled

    def _pool(self) -> _Pooled:
        """Speed, drift and spread from the sufficient statistics (one pass over objects)."""
        p = self.prior
        seen = self._seen
        prior_sum = p.noise_weight * log_variance(p.noise_cv)
        dof = p.noise_weight + self._kept - len(seen)
        c_rr, c_hh, c_hr = self._within
        log_var = (prior_sum + c_rr) / dof
        beta = 0.0
        if p.drift and c_hh > 0:
            beta = c_hr / (c_hh + log_var / p.drift_sd**2)
            log_var = (prior_sum + max(c_rr - 2 * beta * c_hr + beta**2 * c_hh, 0.0)) / dof
        own = [(s.n, s.mean_r - beta * s.mean_h + log_var / 2) for s in seen]
        bias_var = self._objects_spread(own, log_var)
        theta, theta_var = self._speed(own, bias_var, log_var)
        return _Pooled(theta, theta_var, beta, log_var, bias_var)

    def _objects_spread(self, own: list[tuple[int, float]], log_var: float) -> float:
        """``tau^2``, how far the objects' log mean ratios spread beyond their own noise:
        DerSimonian and Laird's estimate (each object weighted by its picks, ``n / sigma^2``,
        so that an object picked once weighs little), with the prior worth `BIAS_WEIGHT`
        objects."""
        prior = self._bias_var
        if len(own) < 2:
            return prior
        total = sum_y = sum_yy = sum_nn = 0.0
        for n, y in own:
            total += n
            sum_y += n * y
            sum_yy += n * y * y
            sum_nn += n * n
        q = (sum_yy - sum_y * sum_y / total) / log_var  # sum of w (y - weighted mean)^2
        scale = (total - sum_nn / total) / log_var  # sum of w - sum of w^2 / sum of w
        estimate = max(q - (len(own) - 1), 0.0) / scale
        dof = len(own) - 1
        return max((BIAS_WEIGHT * prior + dof * estimate) / (BIAS_WEIGHT + dof), MIN_BIAS_VAR)

    def _speed(
        self, own: list[tuple[int, float]], bias_var: float, log_var: float
    ) -> tuple[float, float]:
        """The posterior mean and variance of the speed (log) given each object's picks
        ``(count, log mean ratio)``: a precision-weighted mean of the objects' means."""
        precision, weighted = 1 / log_variance(self.prior.speed_cv), 0.0
        for n, y in own:
            weight = 1 / (bias_var + log_var / n)
            precision += weight
            weighted += weight * y
        return weighted / precision, 1 / precision

    def _shrunk(self, stats: _ObjectStats | None, pooled: _Pooled) -> tuple[float, float]:
        """The object's log mean ratio at hour 0, shrunk toward the speed, and its variance."""
        if stats is None or stats.n == 0:
            return pooled.theta, pooled.bias_var + pooled.theta_var
        own = stats.mean_r - pooled.beta * stats.mean_h + pooled.log_var / 2
        data_precision = stats.n / pooled.log_var
        weight = data_precision / (data_precision + 1 / pooled.bias_var)
        mean = pooled.theta + weight * (own - pooled.theta)
        variance = 1 / (data_precision + 1 / pooled.bias_var) + (1 - weight) ** 2 * pooled.theta_var
        return mean, variance

    def distribution(self, object_id: str, nominal: float, hours: float = 0.0) -> Lognormal:
        """The duration of a pick of ``object_id`` starting ``hours`` into the shift."""
        pooled = self._current()
        mean = self._shrunk(self._objects.get(object_id), pooled)[0] + pooled.beta * hours
        return Lognormal(nominal * math.exp(mean), pooled.log_var)

    def estimate(self, object_id: str) -> ObjectEstimate:
        pooled = self._current()
        stats = self._objects.get(object_id)
        mean, variance = self._shrunk(stats, pooled)
        return ObjectEstimate(
            object=object_id,
            picks=0 if stats is None else stats.n,
            excluded=0 if stats is None else stats.excluded,
            ratio=math.exp(mean),
            ratio_sd=math.sqrt(math.expm1(variance)),
            noise_cv=math.sqrt(math.expm1(pooled.log_var)),
        )

    @property
    def speed(self) -> float:
        """The agent's overall mean ratio to nominal (1.1: 10 % slower), at hour 0."""
        return math.exp(self._current().theta)

    @property
    def drift_per_hour(self) -> float:
        """The relative change of every duration per hour of the shift (0 without drift)."""
        return math.expm1(self._current().beta)


@dataclass
class LearnedDurations:
    """One worker's learned durations, and the robot's, fed with executed picks."""

    human_prior: Prior = field(default_factory=Prior)
    robot_prior: Prior = ROBOT_PRIOR
    human: AgentDurations = field(init=False)
    robot: AgentDurations = field(init=False)

    def __post_init__(self) -> None:
        self.human = AgentDurations(self.human_prior)
        self.robot = AgentDurations(self.robot_prior)

    def of(self, agent: Agent) -> AgentDurations:
        return self.human if agent == Agent.HUMAN else self.robot

    @property
    def empty(self) -> bool:
        return self.human.picks == 0 and self.robot.picks == 0

    def observe(self, pick: ExecutedPick) -> bool:
        """Learn from one executed pick (its clock's hours are the shift's)."""
        return self.of(pick.agent).observe(
            pick.object, pick.end - pick.start, pick.nominal_duration, pick.start / HOUR
        )

    def record(self, entry: object, /) -> None:
        """As a `Recorder` beside the run's others: learn from each pick as it ends."""
        if isinstance(entry, ExecutedPick):
            self.observe(entry)

    def observe_all(self, picks: Iterable[ExecutedPick]) -> None:
        """Learn from recorded picks, in their order, as `observe` would one by one."""
        picks = list(picks)
        self.observe_recorded(
            [p.agent for p in picks],
            [p.object for p in picks],
            [p.start for p in picks],
            [p.end for p in picks],
            [p.nominal_duration for p in picks],
        )

    def observe_recorded(
        self,
        agents: Sequence[Agent],
        objects: Sequence[str],
        starts: Sequence[float],
        ends: Sequence[float],
        nominals: Sequence[float],
    ) -> int:
        """Learn from recorded picks given as columns (a store's query), in their order;
        returns how many were kept."""
        start, end, nominal = (np.asarray(c, dtype=float) for c in (starts, ends, nominals))
        kept = 0
        for agent in Agent:
            mine = np.fromiter((a == agent for a in agents), dtype=bool, count=len(agents))
            kept += self.of(agent).observe_columns(
                [o for o, m in zip(objects, mine, strict=True) if m],
                end[mine] - start[mine],
                nominal[mine],
                start[mine] / HOUR,
            )
        return kept

    def distribution(self, agent: Agent, object_id: str, nominal: float, time: float) -> Lognormal:
        """The duration of a pick by ``agent`` starting at ``time`` s of the run's clock."""
        return self.of(agent).distribution(object_id, nominal, time / HOUR)

    def planning_duration(self, agent: Agent, object_id: str, nominal: float, time: float) -> float:
        """The learned mean, on the plans' grid (never below one step, nor above the longest
        pick a plan takes)."""
        mean = min(self.distribution(agent, object_id, nominal, time).mean, MAX_PICK_SECONDS)
        return round(max(round(mean / PLANNING_STEP), 1) * PLANNING_STEP, 6)


#: The least per-pick spread a model assumes before its picks (a station's fixed worker).
MIN_NOISE_CV = 0.05


def starting_model(human_noise_cv: float) -> LearnedDurations:
    """An empty model: nominal until it has picks. Its prior spread of the worker's picks is
    the one the station assumes of them (at least `MIN_NOISE_CV`)."""
    return LearnedDurations(Prior(noise_cv=max(human_noise_cv, MIN_NOISE_CV)), ROBOT_PRIOR)


def fit(
    picks: Iterable[ExecutedPick],
    human_prior: Prior = Prior(),
    robot_prior: Prior = ROBOT_PRIOR,
) -> LearnedDurations:
    """A worker's model from their recorded picks, in the order they were recorded."""
    model = LearnedDurations(human_prior, robot_prior)
    model.observe_all(picks)
    return model
