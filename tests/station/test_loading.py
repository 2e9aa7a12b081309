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
from hostile_input import hostile_texts, json_values, mutated, refused_or_accepted, written

#: The default station with a few objects (every field kind is there), kits of 2 to 3.
STATION: dict[str, Any] = yaml.safe_load(default_station_text())
STATION["objects"] = STATION["objects"][:6]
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
