"""Hostile station files: every one is refused by name or accepted and usable."""

from __future__ import annotations

from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cokitting.model import KitObject
from cokitting.station import Station, StationError, load_station, parse_station
from cokitting.station.loading import default_station_text
from cokitting.station.slots import SlotTimes
from hostile_input import hostile_texts, json_values, mutated, refused_or_accepted, written

#: The default station with a few objects (every field kind is there: its slots and their
#: pick times too), kits of 2 to 3.
STATION: dict[str, Any] = yaml.safe_load(default_station_text())
STATION["objects"] = STATION["objects"][:6]
STATION["rack"]["pick_times"] = SlotTimes().model_dump()
STATION["kits"] = {"random": {"count": 2, "min_objects": 2, "max_objects": 3}}
FUZZ = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _usable(station: Station) -> None:
    objects = station.kit_objects()
    assert all(isinstance(o, KitObject) for o in objects.values())
    station.kits_for(station.orders(count=1))


@FUZZ
@given(mutated(STATION))
def test_a_mutated_station_is_refused_by_name_or_usable(data: Any) -> None:
    text = yaml.safe_dump(data, allow_unicode=True)
    station = refused_or_accepted(lambda: parse_station(text, "fuzz.yaml"), StationError)
    if station is not None:
        _usable(station)


@FUZZ
@given(st.one_of(json_values.map(yaml.safe_dump), hostile_texts))
def test_any_file_as_a_station_is_refused_by_name_or_usable(data: str | bytes) -> None:
    with written(data, "station.yaml") as path:
        station = refused_or_accepted(lambda: load_station(path), StationError)
    if station is not None:
        _usable(station)


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"alpha": "yes"}, "alpha: Input should be a valid number"),
        ({"alpha": True}, "alpha: Input should be a valid number"),
        ({"box_change_time": 1e308}, "box_change_time: Input should be less than or equal to"),
        ({"rack": {"length": float("inf")}}, "rack.length: Input should be a finite number"),
        ({"worker": {**STATION["worker"], "height": "180"}}, "worker.height: Input should be"),
    ],
)
def test_wrong_types_and_numbers_beyond_physics_are_refused_by_name(
    change: dict[str, Any], named: str
) -> None:
    with pytest.raises(StationError, match=named):
        parse_station(yaml.safe_dump({**STATION, **change}))


def test_a_yaml_boolean_is_not_a_number() -> None:
    text = yaml.safe_dump(STATION).replace("alpha: 0.8", "alpha: yes")
    with pytest.raises(StationError, match="alpha: Input should be a valid number"):
        parse_station(text)


def _slot(**change: Any) -> dict[str, Any]:
    slots = [{**STATION["rack"]["slots"][0], **change}, *STATION["rack"]["slots"][1:]]
    return {"rack": {**STATION["rack"], "slots": slots}}


def _times(agent: str, **change: Any) -> dict[str, Any]:
    times = STATION["rack"]["pick_times"]
    return {"rack": {**STATION["rack"], "pick_times": {**times, agent: {**times[agent], **change}}}}


SLOT = r"rack\.slots\[0\] \(id 'A1-30'\)"


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (_slot(x="0.15"), rf"{SLOT}\.x: Input should be a valid number"),
        (_slot(x=True), rf"{SLOT}\.x: Input should be a valid number"),
        (_slot(x=1e308), rf"{SLOT}\.x: Input should be less than or equal to 100"),
        (_slot(height=float("nan")), rf"{SLOT}\.height: Input should be a finite number"),
        (_slot(height=float("inf")), rf"{SLOT}\.height: Input should be a finite number"),
        (_slot(robot_reach="yes"), rf"{SLOT}\.robot_reach: Input should be a valid boolean"),
        (_slot(robot_reach=1), rf"{SLOT}\.robot_reach: Input should be a valid boolean"),
        (_slot(sizes="9x9x14"), rf"{SLOT}\.sizes: Input should be a valid tuple"),
        (_slot(sizes=[]), rf"{SLOT}\.sizes: Tuple should have at least 1 item"),
        (_slot(shelf=2), rf"{SLOT}\.shelf: unknown field"),
        (_slot(id=5), r"rack\.slots\[0\] \(id '5'\)\.id: Input should be a valid string"),
        (_times("human", base=True), r"rack\.pick_times\.human\.base: Input should be a valid"),
        (_times("human", base=1e308), r"rack\.pick_times\.human\.base: Input should be less"),
        (_times("robot", per_metre="1"), r"rack\.pick_times\.robot\.per_metre: Input should"),
        (_times("robot", per_metre=1e6), r"rack\.pick_times\.robot\.per_metre: Input should"),
        (_times("human", low=float("inf")), r"rack\.pick_times\.human\.low: Input should be"),
        (_times("human", per_kg=float("nan")), r"rack\.pick_times\.human\.per_kg: Input"),
        (_times("robot", light_kg=-1), r"rack\.pick_times\.robot\.light_kg: Input should be"),
        (_times("human", slope=1), r"rack\.pick_times\.human\.slope: unknown field"),
    ],
)
def test_a_slot_or_pick_time_of_a_wrong_type_or_beyond_physics_is_refused_by_name(
    change: dict[str, Any], named: str
) -> None:
    with pytest.raises(StationError, match=named) as refused:
        parse_station(yaml.safe_dump({**STATION, **change}))
    assert "\n" not in str(refused.value)


def test_pick_times_that_make_a_pick_longer_than_an_hour_are_refused_at_the_object() -> None:
    """Each term is bounded on its own; their sum is the object's duration, and bounded so."""
    rack = _times("human", base=3500.0, per_cm_low=12.0)["rack"]
    objects = [
        {k: v for k, v in o.items() if k not in ("human_duration", "robot_duration")}
        for o in STATION["objects"]
    ]
    low = next(k for k, o in enumerate(objects) if STATION["rack"]["slots"][0]["id"] == o["slot"])
    with pytest.raises(StationError, match=rf"objects\[{low}\] .*\.human_duration: Input should"):
        parse_station(yaml.safe_dump({**STATION, "rack": rack, "objects": objects}))
