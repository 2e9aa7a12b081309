"""The simulated worker and robot: profiles, seeded per-object biases, common random numbers."""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cokitting.execution import Distribution, DurationModel, Mode
from cokitting.model import Agent
from cokitting.simulation.agents import SimulatedHuman, SimulatedRobot, WorkState
from cokitting.simulation.run import StationRun
from cokitting.station import default_station
from cokitting.station.profiles import HumanProfile, RobotProfile

NOISE = DurationModel(Distribution.LOGNORMAL, 0.25)
OBJECTS = [str(i) for i in range(1, 33)]


def human(profile: str | HumanProfile, seed: int = 3, **strains: float) -> SimulatedHuman:
    picks = profile if isinstance(profile, HumanProfile) else HumanProfile(profile=profile)
    return SimulatedHuman(picks, NOISE, seed, strains or dict.fromkeys(OBJECTS, 6.0))


@given(seed=st.integers(0, 2**40), kit=st.integers(0, 200), nominal=st.floats(0.5, 20))
@settings(max_examples=60, deadline=None)
def test_the_nominal_profile_draws_what_the_noise_model_alone_drew(
    seed: int, kit: int, nominal: float
) -> None:
    worker = SimulatedHuman(NOISE, NOISE, seed)
    state = WorkState(kit + 1, hours=1.5, strain=400.0)
    for object_id in ("3", "abc"):
        key = zlib.crc32(object_id.encode())
        alone = NOISE.sample(np.random.default_rng([seed, 0, kit, key]), nominal)
        assert worker.pick_duration(kit, object_id, nominal, state) == alone
    assert worker.profile == HumanProfile(profile="nominal")


def test_the_same_seed_is_the_same_worker_and_another_seed_another() -> None:
    a, b, c = human("typical", 3), human("typical", 3), human("typical", 4)
    assert [a.bias(o) for o in OBJECTS] == [b.bias(o) for o in OBJECTS]
    assert [a.bias(o) for o in OBJECTS] != [c.bias(o) for o in OBJECTS]
    state = WorkState(5, 0.2, 100.0)
    assert a.pick_duration(4, "7", 4.7, state) == b.pick_duration(4, "7", 4.7, state)
    # the bias of an object does not depend on the order objects are asked for
    assert human("typical", 3).bias("9") == a.bias("9")


def test_per_object_biases_have_mean_one_and_the_asked_spread() -> None:
    biases = np.array([human("novice", s).bias(o) for s in range(40) for o in OBJECTS])
    assert biases.mean() == pytest.approx(1.0, abs=0.03)
    assert biases.std() / biases.mean() == pytest.approx(0.3, rel=0.1)
    assert (biases > 0).all()


def test_a_picks_mean_is_what_its_draws_average_to() -> None:
    worker = human("typical")
    state = WorkState(3, 0.5, 300.0)
    draws = [worker.pick_duration(k, "12", 4.8, state) for k in range(20_000)]
    assert np.mean(draws) == pytest.approx(worker.mean_pick_duration("12", 4.8, state), rel=0.01)


def test_the_worker_slows_with_strain_fatigue_and_not_after_the_warmup() -> None:
    tiring = human("tiring", **{"1": 2.0, "2": 10.0})
    fresh, tired = WorkState(1, 0.0, 0.0), WorkState(1, 2.0, 3000.0)
    assert tiring.mean_pick_duration("1", 5.0, tired) > tiring.mean_pick_duration("1", 5.0, fresh)
    mild = tiring.mean_pick_duration("1", 5.0, fresh) / tiring.bias("1")
    hard = tiring.mean_pick_duration("2", 5.0, fresh) / tiring.bias("2")
    assert hard > mild  # 10 REBA points against 2
    typical = human("typical")
    first, later = WorkState(1), WorkState(60)
    assert typical.mean_pick_duration("3", 5.0, first) > typical.mean_pick_duration("3", 5.0, later)


def test_a_shift_adds_up_the_strain_the_worker_has_picked() -> None:
    shift = human("tiring", **{"1": 4.0, "2": 9.0}).start_shift(100.0)
    shift.pick_duration(0, "1", 5.0, 100.0)
    shift.pick_duration(0, "2", 5.0, 110.0)
    state = shift.state(1, 100.0 + 1800.0)
    assert (state.kit_number, state.hours, state.strain) == (2, 0.5, 13.0)


def test_a_profile_that_needs_strains_refuses_an_object_without_one() -> None:
    with pytest.raises(ValueError, match="no strain for object '5'"):
        human("tiring", **{"1": 4.0}).pick_duration(0, "5", 5.0, WorkState())


def test_delays_come_now_and_then_and_lengthen_the_mean() -> None:
    delays = HumanProfile(cv=0.0, delays={"probability": 0.1, "mean": 20.0, "cv": 0.5})
    worker = human(delays)
    draws = np.array([worker.pick_duration(k, "4", 5.0, WorkState()) for k in range(5000)])
    assert (draws == 5.0).mean() == pytest.approx(0.9, abs=0.02)
    assert draws.mean() == pytest.approx(5.0 + 2.0, rel=0.05)


def test_the_robot_is_off_its_configured_times_by_a_factor_per_object() -> None:
    robot = SimulatedRobot(RobotProfile(profile="typical", cv=0.0), 3)
    factors = {o: robot.pick_duration(0, o, 8.0) / 8.0 for o in OBJECTS}
    assert factors == {o: robot.pick_duration(7, o, 8.0) / 8.0 for o in OBJECTS}
    assert len(set(factors.values())) == len(OBJECTS)
    assert all(math.isclose(f, 1, abs_tol=0.25) for f in factors.values())
    assert SimulatedRobot(DurationModel(Distribution.FIXED), 3).pick_duration(0, "3", 8.0) == 8.0


def test_every_mode_of_a_seed_meets_the_same_worker() -> None:
    """Without state (no fatigue), a pick of one object in one kit lasts the same in every
    mode; the per-object biases are the same whatever the mode."""
    station = default_station()
    profile = HumanProfile(profile="typical", fatigue={"per_hour": 0.0}, warmup={"first_kit": 0})
    station = station.model_copy(
        update={"simulation": station.simulation.model_copy(update={"human": profile})}
    )
    orders = station.orders(3, seed=5)
    durations = {}
    for mode in (Mode.HUMAN, Mode.OFFLINE):
        result = StationRun.of(station, mode, orders=orders, seed=11).run()
        durations[mode] = {
            (p.kit, p.object): p.end - p.start for p in result.picks if p.agent == Agent.HUMAN
        }
    shared = durations[Mode.HUMAN].keys() & durations[Mode.OFFLINE].keys()
    assert shared
    for key in shared:
        assert durations[Mode.HUMAN][key] == pytest.approx(durations[Mode.OFFLINE][key])
