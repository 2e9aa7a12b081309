"""The simulated worker's and robot's profiles in the station file, and the worker's id."""

from __future__ import annotations

import typing

import pytest

from cokitting.execution import Distribution
from cokitting.station import StationError, default_station_text, parse_station
from cokitting.station.profiles import (
    HUMAN_PROFILES,
    ROBOT_PROFILES,
    HumanProfile,
    HumanProfileName,
    RobotProfile,
    RobotProfileName,
    Warmup,
)

HUMAN_LINE = "  human: {profile: nominal, distribution: lognormal, cv: 0.25}"
ROBOT_LINE = "  robot: {profile: nominal, distribution: fixed}"


def station_with(old: str, new: str) -> str:
    text = default_station_text()
    assert old in text
    return text.replace(old, new, 1)


def test_the_bundled_names_are_the_ones_the_file_accepts() -> None:
    assert set(typing.get_args(HumanProfileName)) == set(HUMAN_PROFILES)
    assert set(typing.get_args(RobotProfileName)) == set(ROBOT_PROFILES)
    for name in HUMAN_PROFILES:
        assert HumanProfile(profile=name).profile == name
    for name in ROBOT_PROFILES:
        assert RobotProfile(profile=name).profile == name


def test_the_bundled_station_keeps_todays_worker_and_robot() -> None:
    station = parse_station(default_station_text())
    assert station.simulation.human == HumanProfile(profile="nominal")
    assert station.simulation.human.cv == 0.25
    assert station.simulation.human.bias_cv == 0
    assert station.simulation.robot.noise().varies is False
    assert station.worker.id == "worker"


def test_the_older_form_is_the_nominal_profile_with_that_noise() -> None:
    profile = HumanProfile.model_validate({"distribution": "lognormal", "cv": 0.4})
    assert profile == HumanProfile(profile="nominal", cv=0.4)
    assert HumanProfile.model_validate({"distribution": "lognormal"}).cv == 0  # as before
    assert HumanProfile.model_validate({"distribution": "fixed"}).noise().varies is False
    robot = RobotProfile.model_validate({"distribution": "fixed"})
    assert (robot.profile, robot.bias_cv, robot.duration_factor) == ("nominal", 0, 1)


def test_a_named_profile_takes_overrides_field_by_field() -> None:
    profile = HumanProfile.model_validate(
        {"profile": "typical", "bias_cv": 0.5, "warmup": {"first_kit": 0.3}}
    )
    typical = HumanProfile(profile="typical")
    assert profile.bias_cv == 0.5
    assert profile.warmup == Warmup(first_kit=0.3, learning_rate=typical.warmup.learning_rate)
    assert profile.duration_factor == typical.duration_factor
    assert profile.delays == typical.delays


def test_a_profile_survives_the_round_trip_through_a_stored_config() -> None:
    for name in HUMAN_PROFILES:
        profile = HumanProfile(profile=name)
        assert HumanProfile.model_validate(profile.model_dump(mode="json")) == profile
    station = parse_station(station_with(HUMAN_LINE, "  human: {profile: tiring, cv: 0.3}"))
    dumped = station.model_dump(mode="json")
    assert dumped["simulation"]["human"]["fatigue"]["per_hour"] > 0
    assert dumped["worker"]["id"] == "worker"


def test_a_worker_id_is_taken_and_a_blank_one_refused() -> None:
    station = parse_station(station_with("  id: worker ", "  id: anna-2 "))
    assert station.worker.id == "anna-2"
    with pytest.raises(StationError, match=r"worker\.id"):
        parse_station(station_with("  id: worker ", "  id: ' ' "))


@pytest.mark.parametrize(
    ("fields", "where"),
    [
        ("profile: expert", "simulation.human.profile"),
        ("profile: typical, distribution: gamma", "simulation.human.distribution"),
        ("profile: typical, cv: -0.1", "simulation.human.cv"),
        ("profile: typical, bias_cv: -1", "simulation.human.bias_cv"),
        ("profile: typical, bias_cv: high", "simulation.human.bias_cv"),
        ("profile: typical, duration_factor: 0", "simulation.human.duration_factor"),
        ("profile: typical, strain_slowdown: -0.01", "simulation.human.strain_slowdown"),
        ("profile: typical, warmup: {first_kit: -1}", "simulation.human.warmup.first_kit"),
        ("profile: typical, warmup: {learning_rate: 1}", "simulation.human.warmup.learning_rate"),
        ("profile: typical, warmup: {kits: 3}", "simulation.human.warmup.kits: unknown field"),
        ("profile: typical, fatigue: {per_hour: -1}", "simulation.human.fatigue.per_hour"),
        (
            "profile: typical, fatigue: {per_1000_strain: x}",
            "simulation.human.fatigue.per_1000_strain",
        ),
        ("profile: typical, delays: {probability: 1.5}", "simulation.human.delays.probability"),
        ("profile: typical, delays: {mean: 0}", "simulation.human.delays.mean"),
        ("profile: typical, delays: {cv: -2}", "simulation.human.delays.cv"),
        ("profile: typical, speed: 2", "simulation.human.speed: unknown field"),
    ],
)
def test_every_human_profile_field_is_refused_by_name(fields: str, where: str) -> None:
    with pytest.raises(StationError) as error:
        parse_station(station_with(HUMAN_LINE, f"  human: {{{fields}}}"), "s.yaml")
    assert where in str(error.value)


@pytest.mark.parametrize(
    ("fields", "where"),
    [
        ("profile: fast", "simulation.robot.profile"),
        ("profile: typical, cv: -1", "simulation.robot.cv"),
        ("profile: typical, bias_cv: -0.5", "simulation.robot.bias_cv"),
        ("profile: typical, duration_factor: -1", "simulation.robot.duration_factor"),
        ("profile: typical, fatigue: {per_hour: 1}", "simulation.robot.fatigue: unknown field"),
    ],
)
def test_every_robot_profile_field_is_refused_by_name(fields: str, where: str) -> None:
    with pytest.raises(StationError) as error:
        parse_station(station_with(ROBOT_LINE, f"  robot: {{{fields}}}"), "s.yaml")
    assert where in str(error.value)


def test_the_warmup_follows_a_learning_curve_to_the_steady_state() -> None:
    warmup = Warmup(first_kit=0.2, learning_rate=0.8)
    factors = [warmup.factor(k) for k in (1, 2, 4, 8, 100)]
    assert factors[0] == pytest.approx(1.2)
    assert factors[1] == pytest.approx(1 + 0.2 * 0.8)  # each doubling: 80 % of the extra
    assert factors[2] == pytest.approx(1 + 0.2 * 0.64)
    assert factors == sorted(factors, reverse=True)
    assert Warmup().factor(1) == 1.0
    assert HumanProfile(profile="typical").noise().distribution == Distribution.LOGNORMAL
