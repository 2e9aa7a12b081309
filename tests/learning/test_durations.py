"""Durations learned from recorded picks: recovery, shrinkage, carry-over, outliers, order."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from cokitting.execution import Distribution, DurationModel, ExecutedPick
from cokitting.learning import HOUR, AgentDurations, LearnedDurations, Prior, fit
from cokitting.model import Agent

NOMINALS = {"a": 3.4, "b": 4.8, "c": 5.5, "d": 6.2, "e": 4.0, "f": 5.1, "g": 6.7, "h": 3.7}


def pick(
    obj: str, duration: float, nominal: float, start: float = 0.0, agent: Agent = Agent.HUMAN
) -> ExecutedPick:
    return ExecutedPick(
        kit=0,
        object=obj,
        agent=agent,
        start=start,
        end=start + duration,
        x=0.5,
        strain=5,
        nominal_duration=nominal,
    )


def worker_picks(
    rng: np.random.Generator, ratios: dict[str, float], per_object: int, cv: float
) -> list[tuple[str, float, float]]:
    """(object, duration, nominal) of picks in a random order, each lognormal around its
    object's true mean ``ratio * nominal`` with spread ``cv``."""
    log_var = math.log1p(cv**2)
    order = [o for o in ratios for _ in range(per_object)]
    rng.shuffle(order)
    return [
        (
            o,
            NOMINALS[o] * ratios[o] * float(rng.lognormal(-log_var / 2, math.sqrt(log_var))),
            NOMINALS[o],
        )
        for o in order
    ]


def learned(picks: list[tuple[str, float, float]]) -> AgentDurations:
    model = AgentDurations()
    for obj, duration, nominal in picks:
        model.observe(obj, duration, nominal, 0.0)
    return model


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    speed=st.floats(0.7, 1.4),
    bias_cv=st.floats(0.0, 0.3),
    cv=st.floats(0.1, 0.4),
)
def test_known_per_object_means_are_recovered(
    seed: int, speed: float, bias_cv: float, cv: float
) -> None:
    rng = np.random.default_rng(seed)
    log_bias = math.log1p(bias_cv**2)
    ratios = {o: speed * math.exp(rng.normal(-log_bias / 2, math.sqrt(log_bias))) for o in NOMINALS}
    per_object = 300
    model = learned(worker_picks(rng, ratios, per_object, cv))
    within = 4.5 * cv / math.sqrt(per_object) + 0.01  # 4.5 standard errors, and shrinkage
    for o, ratio in ratios.items():
        assert model.distribution(o, NOMINALS[o]).mean == pytest.approx(
            ratio * NOMINALS[o], rel=within
        )
    assert model.estimate("a").noise_cv == pytest.approx(cv, rel=0.15)


def test_an_empty_history_is_nominal() -> None:
    model = LearnedDurations(Prior(noise_cv=0.3))
    assert model.empty
    assert model.distribution(Agent.HUMAN, "x", 4.8, 100.0) == DurationModel(
        Distribution.LOGNORMAL, 0.3
    ).around(4.8)
    assert model.planning_duration(Agent.HUMAN, "x", 4.8, 0.0) == 4.8
    assert model.planning_duration(Agent.ROBOT, "x", 10.5, 0.0) == 10.5
    assert model.human.speed == 1.0
    assert model.human.estimate("x").picks == 0


def test_an_object_with_few_picks_is_shrunk_toward_the_workers_speed() -> None:
    rng = np.random.default_rng(2)
    steady = worker_picks(rng, dict.fromkeys("bcdefgh", 1.0), 50, 0.2)
    one = learned([*steady, ("a", 2 * NOMINALS["a"], NOMINALS["a"])])
    assert 1.0 < one.estimate("a").ratio < 1.5
    many = learned([*steady, *[("a", 2 * NOMINALS["a"], NOMINALS["a"])] * 50])
    assert many.estimate("a").ratio == pytest.approx(2.0, rel=0.05)
    assert many.estimate("a").ratio_sd < one.estimate("a").ratio_sd


def test_the_workers_speed_carries_over_to_objects_not_yet_picked() -> None:
    rng = np.random.default_rng(3)
    model = learned(worker_picks(rng, dict.fromkeys("abcdefg", 1.3), 40, 0.25))
    assert model.speed == pytest.approx(1.3, rel=0.05)
    assert model.distribution("h", NOMINALS["h"]).mean == pytest.approx(
        1.3 * NOMINALS["h"], rel=0.05
    )
    assert model.estimate("h").picks == 0


def test_a_pick_ten_times_the_estimate_is_left_out_and_counted() -> None:
    rng = np.random.default_rng(4)
    picks = worker_picks(rng, dict.fromkeys(NOMINALS, 1.0), 30, 0.25)
    model = learned(picks)
    before = model.estimate("c")
    assert not model.observe("c", 11 * NOMINALS["c"], NOMINALS["c"], 0.0)  # a break
    after = model.estimate("c")
    assert (after.excluded, after.picks, after.ratio) == (1, before.picks, before.ratio)
    assert model.observe("c", 9 * NOMINALS["c"], NOMINALS["c"], 0.0)  # slow, but a pick
    assert model.estimate("c").ratio > before.ratio
    assert not model.observe("c", 0.0, NOMINALS["c"], 0.0)  # no duration: not a pick
    assert model.estimate("c").excluded == 2


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), drift=st.booleans())
@example(seed=5461, drift=True)  # 30 times a fast pick was not ten times the estimate
def test_columns_learn_what_picks_one_by_one_learn(seed: int, drift: bool) -> None:
    rng = np.random.default_rng(seed)
    picks = worker_picks(rng, dict.fromkeys(NOMINALS, 1.1), 60, 0.3)
    outliers = rng.choice(len(picks), size=6, replace=False)
    # far beyond the cut (ten times the estimate) whatever the draw of the pick itself
    picks = [(o, d * (100 if k in outliers else 1), n) for k, (o, d, n) in enumerate(picks)]
    hours = np.linspace(0, 2, len(picks))
    prior = Prior(drift=drift)
    one_by_one = AgentDurations(prior)
    for (obj, duration, nominal), h in zip(picks, hours, strict=True):
        one_by_one.observe(obj, duration, nominal, float(h))
    columns = AgentDurations(prior)
    kept = columns.observe_columns(
        [p[0] for p in picks], [p[1] for p in picks], [p[2] for p in picks], hours
    )
    assert kept == one_by_one.picks == len(picks) - 6
    assert columns.objects == one_by_one.objects
    for o in NOMINALS:
        a, b = one_by_one.estimate(o), columns.estimate(o)
        assert (a.picks, a.excluded) == (b.picks, b.excluded)
        assert a.ratio == pytest.approx(b.ratio, rel=1e-9)
        assert a.noise_cv == pytest.approx(b.noise_cv, rel=1e-9)


def test_the_same_picks_give_the_same_model() -> None:
    rng = np.random.default_rng(5)
    picks = [
        pick(o, d, n, start=10.0 * k)
        for k, (o, d, n) in enumerate(worker_picks(rng, dict.fromkeys(NOMINALS, 0.9), 20, 0.3))
    ]
    a, b = fit(picks), fit(picks)
    for o in NOMINALS:
        assert a.human.estimate(o) == b.human.estimate(o)
    resumed = fit(picks[:100])  # a run resumed: the store, then the run's picks one by one
    for p in picks[100:]:
        resumed.observe(p)
    for o in NOMINALS:
        assert resumed.human.estimate(o).ratio == pytest.approx(a.human.estimate(o).ratio)


def test_the_robot_is_learned_apart_from_the_worker() -> None:
    model = fit([pick("a", 12.0, 10.0, agent=Agent.ROBOT) for _ in range(30)])
    assert model.robot.estimate("a").ratio == pytest.approx(1.2, rel=0.02)
    assert model.human.picks == 0
    assert model.distribution(Agent.HUMAN, "a", 3.4, 0.0).mean == 3.4
    assert model.planning_duration(Agent.ROBOT, "a", 10.0, 0.0) == pytest.approx(12.0)


def test_a_drift_over_the_shift_is_learned_unless_turned_off() -> None:
    rng = np.random.default_rng(6)
    picks = []
    for k in range(2000):
        obj = str(rng.choice(list(NOMINALS)))
        start = k * 6.0  # 2000 picks over 3.3 hours
        ratio = math.exp(0.1 * start / HOUR) * float(rng.lognormal(-0.03, 0.25))
        picks.append(pick(obj, NOMINALS[obj] * ratio, NOMINALS[obj], start))
    drifting = fit(picks)
    assert drifting.human.drift_per_hour == pytest.approx(math.expm1(0.1), rel=0.15)
    late = drifting.distribution(Agent.HUMAN, "b", NOMINALS["b"], 3 * HOUR).mean
    assert late == pytest.approx(NOMINALS["b"] * math.exp(0.3), rel=0.05)
    assert fit(picks, human_prior=Prior(drift=False)).human.drift_per_hour == 0


@pytest.mark.parametrize(
    ("field", "value"),
    [("noise_cv", 0.0), ("bias_cv", -1.0), ("speed_cv", math.nan), ("outlier_ratio", 1.0)],
)
def test_a_prior_that_cannot_be_used_is_refused_by_name(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        Prior(**{field: value})
