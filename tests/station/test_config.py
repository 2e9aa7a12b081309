"""The station file: the bundled default, and malformed files refused naming the field."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from cokitting.ergonomics import ergonomic_function
from cokitting.execution import HumanRemaining, Mode
from cokitting.station import (
    Station,
    StationError,
    default_station,
    default_station_text,
    load_station,
    parse_station,
)


def flat_strain(worker_height: float, object_height: float, load: float) -> float:
    return 4 + (1 if load > 5 else 0) + (2 if object_height < 50 else 0)


def test_the_default_station_is_modelled_on_the_thesis_set_up() -> None:
    station = default_station()
    assert len(station.objects) == 32
    assert {o.size for o in station.objects} == {"9x9x14", "14x14x5", "8x8x11"}
    heavy = [o for o in station.objects if 5 <= o.weight <= 6]
    assert len(heavy) >= 4
    assert all(o.weight < 5 for o in station.objects if o not in heavy)
    not_for_robot = [o for o in station.objects if not o.robot_picks]
    assert 3 <= len(not_for_robot) <= 8
    # why: its gripper (the object's note) or its reach (the slot's)
    assert all(o.note or (o.slot and station.rack.slot(o.slot).note) for o in not_for_robot)
    assert all(0 < o.x <= station.rack.length for o in station.objects)
    assert station.alpha == 0.8
    assert station.kits.random is not None
    assert (station.kits.random.min_objects, station.kits.random.max_objects) == (6, 9)


def test_objects_get_their_strain_from_the_function_unless_measured() -> None:
    text = default_station_text().replace(
        'id: "3", x: 0.10, height: 90,', 'id: "3", x: 0.10, height: 90, strain: 13,'
    )
    station = parse_station(text)
    objects = station.kit_objects(flat_strain)
    assert objects["3"].strain == 13
    assert objects["7"].strain == flat_strain(180, 90, 5.5) == 5
    assert objects["1"].robot_can_pick is False
    assert objects["1"].robot_duration is None


def test_random_kits_are_seeded_and_in_rack_order() -> None:
    station = default_station()
    orders = station.orders(30, seed=3)
    assert orders == station.orders(30, seed=3)
    assert orders != station.orders(30, seed=4)
    x = {o.id: (o.x, o.height) for o in station.objects}
    for order in orders:
        assert 6 <= len(order) <= 9
        assert len(set(order)) == len(order)
        assert [x[i] for i in order] == sorted(x[i] for i in order)
    assert len(station.orders(seed=0)) == 20  # the configured count


def test_listed_orders_are_used_as_given() -> None:
    text = default_station_text().replace(
        "  random: {count: 20, min_objects: 6, max_objects: 9}   # as in section 5.3",
        '  orders: [["3", "12", 7], ["30", "1"]]',
    )
    station = parse_station(text)
    assert station.orders() == [("3", "12", "7"), ("30", "1")]
    assert station.orders(1) == [("3", "12", "7")]
    with pytest.raises(ValueError, match="lists 2 kits"):
        station.orders(3)


def test_settings_follow_the_station() -> None:
    station = default_station()
    settings = station.settings(Mode.ONLINE)
    assert settings.robot_home_x == station.rack.length
    assert settings.box_change_time == 10.0
    assert settings.human_remaining == HumanRemaining.ZERO
    assert settings.human_durations.cv == 0.25
    assert station.settings(Mode.ONLINE, HumanRemaining.EXPECTED).human_remaining == "expected"


ROW = 'id: "3", x: 0.10, height: 90, weight: 1.1, size: "8x8x11", human_duration: 3.4,'


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (ROW, ROW.replace("3.4", "-3.4"), "line 80: objects[2] (id '3').human_duration"),
        (ROW, ROW.replace("weight: 1.1", "weight: heavy"), "objects[2] (id '3').weight"),
        ("alpha: 0.8", "alpha: 1.8", "line 62: alpha: Input should be less than or equal to 1"),
        ("  hand: right", "  hand: both", "worker.hand"),
        ("  hand: right", "  hand: right\n  colour: red", "worker.colour: unknown field"),
        ('id: "3", x: 0.10', 'id: "3", x: 1.90', "objects[2] (id '3').x: 1.9 is beyond"),
        ("A1-90, rack: A, x: 0.10", "A1-90, rack: A, x: 1.90", "rack.slots[2] (id 'A1-90').x: 1.9"),
        ("10.5, slot: A1-90}", "10.5, slot: Z9}", "objects[2] (id '3').slot: no slot 'Z9'"),
        ("10.5, slot: A1-90}", "10.5, slot: A1-60}", "objects[2] (id '3').slot: 'A1-60' already"),
        ("10.5, slot: A1-90}", "10.5}", "objects[2] (id '3').slot: the rack has slots"),
        (
            '"8x8x11", human_duration: 3.4, robot_duration: 10.5',
            '"7x7x7", human_duration: 3.4, robot_duration: 10.5',
            "objects[2] (id '3').size: '7x7x7' fits no slot of the rack",
        ),
        (
            '"8x8x11", human_duration: 3.4, robot_duration: 10.5',
            '"14x14x5", human_duration: 3.4, robot_duration: 10.5',
            "objects[2] (id '3').slot: 'A1-90' holds 9x9x14, 8x8x11, not '14x14x5'",
        ),
        (
            "sizes: [9x9x14, 8x8x11], robot_reach: false",
            "sizes: [2x2x2], robot_reach: false",
            "rack.slots[0] (id 'A1-30'): no object fits it (it holds 2x2x2)",
        ),
        (
            "human_duration: 4.8, slot: A1-30",
            "human_duration: 4.8, robot_duration: 9.0, slot: A1-30",
            "objects[0] (id '1').robot_duration: the robot cannot pick it at slot 'A1-30'",
        ),
        ("id: A1-60, rack: A", "id: A1-30, rack: A", "rack.slots[1] (id 'A1-30'): duplicate id"),
        ('id: "3", x: 0.10, height: 90', 'id: "3", x: 0.10, height: 60', "height: 60 is not its"),
        ('id: "4"', 'id: "3"', "duplicate id '3'"),
        ("human: {profile: nominal", "human: {profile: nominl", "simulation.human.profile"),
        ("distribution: lognormal, cv: 0.25}", "distribution: gamma}", "simulation.human"),
        ("max_objects: 9}", "max_objects: 40}", "kits.random.max_objects: 40 is more than"),
        ("min_objects: 6", "min_objects: 12", "min_objects must not exceed max_objects"),
        (
            "  random: {count: 20, min_objects: 6, max_objects: 9}",
            '  orders: [["3", "99"]]',
            "kits.orders[0]: unknown object id(s) ['99']",
        ),
        (
            "  random: {count: 20, min_objects: 6, max_objects: 9}",
            '  orders: [["3"]]\n  random: {count: 2}',
            "give either orders or random",
        ),
        ("rack:\n  length: 1.6", "rack:\n  length: [1.6", "not valid YAML"),
    ],
)
def test_a_malformed_station_is_refused_naming_the_field(old: str, new: str, message: str) -> None:
    text = default_station_text()
    assert old in text
    with pytest.raises(StationError) as error:
        parse_station(text.replace(old, new, 1), "station.yaml")
    assert str(error.value).startswith("station.yaml: ")
    assert message in str(error.value)


def test_files_that_are_not_stations_are_refused(tmp_path: Path) -> None:
    with pytest.raises(StationError, match="No such file"):
        load_station(tmp_path / "missing.yaml")
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(StationError, match="must be a mapping"):
        load_station(path)
    assert isinstance(load_station(None), Station)


def test_strains_come_from_the_workers_ergonomic_function() -> None:
    station = default_station()
    function = ergonomic_function(station.worker.ergonomic_model)
    strains = station.strains()
    for o in station.objects:
        assert strains[o.id] == function.strain(station.worker.height, o.height, o.weight)
    assert len(set(strains.values())) >= 4  # the rack spans comfortable and straining shelves


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("ergonomic_model: thesis", "ergonomic_model: nosuch", "worker.ergonomic_model: 'nosuch'"),
        ("  height: 180 ", "  height: 120 ", "worker.height: 120 cm is outside the range"),
        ("x: 0.10, height: 90", "x: 0.10, height: 240", "objects[2] (id '3').height: 240 cm"),
    ],
)
def test_a_worker_or_object_the_ergonomic_function_cannot_score_is_refused(
    old: str, new: str, message: str
) -> None:
    # every occurrence: an object's height is its slot's
    with pytest.raises(StationError, match=re.escape(message)):
        parse_station(default_station_text().replace(old, new), "station.yaml")


def with_order(text: str, row: str, before: str) -> str:
    """The station text with ``before`` added to the object row that starts with ``row``."""
    assert row in text
    return text.replace(row, f"{row} before: {before},", 1)


def test_the_packing_order_applies_to_every_kit_that_holds_both() -> None:
    text = default_station_text()
    text = with_order(text, '{id: "7", x: 0.30,', '["12"]')  # heavy 7 at the bottom...
    text = with_order(text, '{id: "12", x: 0.50,', '["17"]')  # ...then 12, then 17
    station = parse_station(text)
    assert station.objects[6].before == ("12",)
    [both, skipping, alone] = station.kits_for([("7", "12", "17"), ("7", "17", "3"), ("7", "3")])
    by_id = {o.id: o for o in both.objects}
    assert (by_id["7"].before, by_id["12"].before, by_id["17"].before) == (("12",), ("17",), ())
    # 12 is not in the kit: 7 still comes before 17, through it
    assert {o.id: o.before for o in skipping.objects} == {"7": ("17",), "17": (), "3": ()}
    assert all(not o.before for o in alone.objects)


@pytest.mark.parametrize(
    ("before", "message"),
    [
        ('["99"]', "objects[6] (id '7').before: unknown object id(s) ['99']"),
        ('["7"]', "the packing order has a cycle: '7' before '7'"),
    ],
)
def test_a_bad_packing_order_is_refused_by_name(before: str, message: str) -> None:
    text = with_order(default_station_text(), '{id: "7", x: 0.30,', before)
    with pytest.raises(StationError) as error:
        parse_station(text, "station.yaml")
    assert message in str(error.value)


def test_a_cycle_through_several_objects_is_refused() -> None:
    text = default_station_text()
    text = with_order(text, '{id: "7", x: 0.30,', '["12"]')
    text = with_order(text, '{id: "12", x: 0.50,', '["7"]')
    with pytest.raises(StationError, match="cycle: '7' before '12' before '7'"):
        parse_station(text)
