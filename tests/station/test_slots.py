"""Slots and pick times: durations as a function of where an object sits, moved objects."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from cokitting.station import RackObject, default_station, parse_station, station_text
from cokitting.station.slots import PickTimes, SlotTimes


def test_a_pick_takes_longer_far_from_the_agent_low_high_and_heavy() -> None:
    times = PickTimes(base=3, per_metre=2, low=60, high=100, per_cm_low=0.1, per_cm_high=0.05)
    assert times.duration(0, 80, 1) == 3
    assert times.duration(1, 80, 1) == 5
    assert times.duration(0, 40, 1) == pytest.approx(5)
    assert times.duration(0, 120, 1) == pytest.approx(4)
    heavy = times.model_copy(update={"per_kg": 0.5})
    assert heavy.duration(0, 80, 6) == pytest.approx(5)
    with pytest.raises(ValidationError, match="low"):
        PickTimes(base=3, per_metre=2, low=120, high=100, per_cm_low=0, per_cm_high=0)


def test_the_bundled_station_puts_each_object_in_its_slot() -> None:
    station = default_station()
    assert len(station.rack.slots) == len(station.objects) == 32
    for obj in station.objects:
        assert obj.slot is not None
        slot = station.rack.slot(obj.slot)
        assert (obj.x, obj.height) == (slot.x, slot.height)
        assert slot.fits(obj.size)
        assert obj.robot_picks == (obj.robot_can_pick and slot.robot_reach)


def test_a_moved_object_takes_its_slot_and_the_difference_of_the_durations() -> None:
    station = default_station()
    times = station.rack.pick_times
    moved = station.with_layout({"3": "B4-135", "32": "A1-90"})
    three, old = next(o for o in moved.objects if o.id == "3"), station.objects[2]
    target, source = station.rack.slot("B4-135"), station.rack.slot("A1-90")
    assert (three.slot, three.x, three.height) == ("B4-135", target.x, target.height)
    expected = old.human_duration + times.human_duration(target, old.weight)
    expected -= times.human_duration(source, old.weight)
    assert three.human_duration == pytest.approx(expected, abs=1e-3)
    assert moved.layout["32"] == "A1-90"
    # moving back gives the durations the file had (to the millisecond's rounding)
    back = moved.with_layout(station.layout)
    for returned, original in zip(back.objects, station.objects, strict=True):
        assert returned.human_duration == pytest.approx(original.human_duration, abs=2e-3)
        assert returned.robot_duration == pytest.approx(original.robot_duration, abs=2e-3)


def test_an_object_moved_out_of_the_robots_reach_is_the_workers_alone() -> None:
    station = default_station().with_layout({"3": "A1-30", "1": "A1-90"})
    three = next(o for o in station.objects if o.id == "3")
    one = next(o for o in station.objects if o.id == "1")
    assert not three.robot_picks and three.robot_duration is None
    assert one.robot_picks  # the gripper holds it; now the robot reaches it
    assert one.robot_duration == pytest.approx(
        station.rack.pick_times.robot_duration(station.rack.slot("A1-90"), 1.2, 1.6), abs=1e-3
    )
    assert station.kit_objects()["3"].robot_can_pick is False


@settings(max_examples=20, deadline=None)
@given(st.permutations(range(32)))
def test_any_layout_that_fits_is_a_station_written_and_read_back(order: list[int]) -> None:
    station = default_station()
    slots = list(station.rack.slots)
    free = {s.id for s in slots}
    layout = {}
    for k in order:  # each object into the first free slot that fits it, in a random order
        obj = station.objects[k]
        slot = next((s for s in slots if s.id in free and s.fits(obj.size)), None)
        if slot is None:
            return
        layout[obj.id] = slot.id
        free.discard(slot.id)
    moved = station.with_layout(layout)
    assert moved.layout == layout
    assert parse_station(station_text(moved, "a layout")) == moved


def test_without_slots_a_pickable_object_needs_its_robot_duration() -> None:
    base = {"id": "1", "x": 0.1, "height": 60, "weight": 1, "size": "9x9x14", "human_duration": 4}
    with pytest.raises(ValidationError, match="robot_duration is required"):
        RackObject.model_validate(base)
    assert not RackObject.model_validate({**base, "slot": "A1-60"}).robot_picks


def test_slot_times_have_illustrative_defaults_near_the_bundled_durations() -> None:
    station = default_station()
    times = SlotTimes()
    for obj in station.objects:
        assert obj.slot is not None
        slot = station.rack.slot(obj.slot)
        assert abs(times.human_duration(slot, obj.weight) - obj.human_duration) < 2.0
