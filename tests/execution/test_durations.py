"""The duration model: lognormal around the nominal, and its expected remaining time."""

from __future__ import annotations

import numpy as np
import pytest

from cokitting.execution import Distribution, DurationModel, Lognormal, ceil_ms
from cokitting.execution.durations import NominalDurations
from cokitting.model import Agent


def test_fixed_durations_are_the_nominal_and_count_down() -> None:
    model = DurationModel(Distribution.FIXED, cv=0.5)
    assert model.sample(np.random.default_rng(0), 4.2) == 4.2
    assert model.expected_remaining(4.2, 1.2) == pytest.approx(3.0)
    assert model.expected_remaining(4.2, 9.0) == 0.0


def test_lognormal_has_the_nominal_mean_and_the_asked_spread() -> None:
    model = DurationModel(Distribution.LOGNORMAL, cv=0.3)
    rng = np.random.default_rng(7)
    draws = np.array([model.sample(rng, 5.0) for _ in range(40_000)])
    assert draws.mean() == pytest.approx(5.0, rel=0.01)
    assert draws.std() / draws.mean() == pytest.approx(0.3, rel=0.03)
    assert draws.min() > 0


@pytest.mark.parametrize("elapsed", [0.5, 4.0, 6.5, 10.0])
def test_expected_remaining_matches_a_monte_carlo_estimate(elapsed: float) -> None:
    model = DurationModel(Distribution.LOGNORMAL, cv=0.4)
    rng = np.random.default_rng(11)
    mu, sigma = np.log(5.0) - np.log1p(0.16) / 2, np.sqrt(np.log1p(0.16))
    draws = rng.lognormal(mu, sigma, 400_000)
    tail = draws[draws > elapsed]
    assert model.expected_remaining(5.0, elapsed) == pytest.approx(
        float((tail - elapsed).mean()), rel=0.03
    )


def test_expected_remaining_starts_at_the_mean_and_stays_positive_far_in_the_tail() -> None:
    model = DurationModel(Distribution.LOGNORMAL, cv=0.2)
    assert model.expected_remaining(5.0, 0.0) == 5.0
    far = [model.expected_remaining(5.0, e) for e in (20.0, 40.0, 80.0)]
    assert all(r > 0 for r in far)
    assert far == sorted(far)  # the lognormal's mean excess grows with the elapsed time


def test_negative_spread_is_refused() -> None:
    with pytest.raises(ValueError, match="cv"):
        DurationModel(cv=-0.1)


def test_ceil_ms_rounds_up_without_float_noise() -> None:
    assert ceil_ms(4.5) == 4.5
    assert ceil_ms(4.5000001) == 4.501
    assert ceil_ms(0.1 + 0.2) == 0.3
    assert ceil_ms(0.0) == 0.0


def test_the_nominal_model_is_a_lognormal_around_the_nominal() -> None:
    model = DurationModel(Distribution.LOGNORMAL, cv=0.3)
    around = model.around(5.0)
    assert around == Lognormal.with_cv(5.0, 0.3)
    assert around.cv == pytest.approx(0.3)
    assert model.expected_remaining(5.0, 4.0) == around.expected_remaining(4.0)
    assert DurationModel(Distribution.FIXED, 0.3).around(5.0) == Lognormal(5.0)


def test_a_fixed_lognormal_draws_nothing_and_a_bad_one_is_refused() -> None:
    rng = np.random.default_rng(1)
    state = rng.bit_generator.state
    assert Lognormal(4.0).sample(rng) == 4.0
    assert rng.bit_generator.state == state
    with pytest.raises(ValueError, match="log variance"):
        Lognormal(4.0, -0.1)
    with pytest.raises(ValueError, match="finite"):
        Lognormal(float("nan"), 0.1)


def test_nominal_estimates_plan_with_the_station_and_vary_by_its_model() -> None:
    estimates = NominalDurations(DurationModel(Distribution.LOGNORMAL, 0.3))
    assert estimates.planning_duration(Agent.HUMAN, "3", 4.8, 100.0) == 4.8
    assert estimates.distribution(Agent.HUMAN, "3", 4.8, 0.0) == Lognormal.with_cv(4.8, 0.3)
    assert estimates.distribution(Agent.ROBOT, "3", 10.5, 0.0) == Lognormal(10.5)
