"""The bounds at the edge: a hostile instance or schedule is refused by name, or valid."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cokitting.bounds import MAX_KIT_OBJECTS
from cokitting.examples import example_instance, example_text
from cokitting.model import (
    Instance,
    InstanceError,
    Schedule,
    ScheduleError,
    parse_instance,
    parse_schedule,
)
from cokitting.scheduling import check, human_only_plan
from hostile_input import (
    hostile_texts,
    json_text,
    json_values,
    mutated,
    refused_or_accepted,
    strict_json,
)

INSTANCE: dict[str, Any] = json.loads(example_text("kit8.json"))
REPLAN: dict[str, Any] = json.loads(example_text("kit8-replan.json"))
SCHEDULE: dict[str, Any] = json.loads(human_only_plan(example_instance("kit8.json")).to_json())
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _accepted_instance(instance: Instance) -> None:
    again = parse_instance(strict_json(instance.to_json()))
    assert again == instance


@FUZZ
@given(st.one_of(mutated(INSTANCE), mutated(REPLAN)))
def test_a_mutated_instance_is_refused_by_name_or_valid(data: Any) -> None:
    instance = refused_or_accepted(lambda: parse_instance(json_text(data)), InstanceError)
    if instance is not None:
        _accepted_instance(instance)


@FUZZ
@given(mutated(SCHEDULE))
def test_a_mutated_schedule_is_refused_by_name_or_checked_into_standard_json(data: Any) -> None:
    schedule = refused_or_accepted(lambda: parse_schedule(json_text(data)), ScheduleError)
    if schedule is not None:
        assert parse_schedule(strict_json(schedule.to_json())) == schedule
        strict_json(check(example_instance("kit8.json"), schedule).to_json())


@pytest.mark.parametrize(
    ("parse", "error"), [(parse_instance, InstanceError), (parse_schedule, ScheduleError)]
)
@FUZZ
@given(data=st.one_of(json_values, hostile_texts))
def test_any_value_or_text_is_refused_by_name_or_valid(
    parse: Callable[[Any], Instance | Schedule], error: type[Exception], data: Any
) -> None:
    text = data if isinstance(data, str | bytes) else json_text(data)
    parsed = refused_or_accepted(lambda: parse(text), error)
    if parsed is not None:
        assert parse(strict_json(parsed.to_json())) == parsed


def _with_first_object(**changes: Any) -> dict[str, Any]:
    first = {**INSTANCE["objects"][0], **changes}
    return {**INSTANCE, "objects": [first, *INSTANCE["objects"][1:]]}


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("x", "0.15"),
        ("strain", True),
        ("human_duration", "4.5"),
        ("robot_can_pick", "yes"),
        ("robot_can_pick", 1),
        ("human_duration", 1e308),
        ("strain", 1e308),
        ("strain", 16),
        ("x", float("inf")),
        ("robot_duration", float("nan")),
    ],
)
def test_an_object_field_of_a_wrong_type_or_beyond_its_bounds_is_refused_by_name(
    field: str, value: Any
) -> None:
    with pytest.raises(InstanceError, match=re.escape(f"objects[0] (id '3').{field}: ")):
        parse_instance(json_text(_with_first_object(**{field: value})))


@pytest.mark.parametrize(
    ("field", "value"),
    [("alpha", True), ("first", 1), ("first", "true"), ("box_change_time", "10"), ("alpha", 2)],
)
def test_an_instance_field_of_a_wrong_type_is_refused_by_name(field: str, value: Any) -> None:
    with pytest.raises(InstanceError, match=f"^{field}: "):
        parse_instance({**INSTANCE, field: value})


def test_a_kit_above_the_maximum_size_is_refused_by_name() -> None:
    obj = INSTANCE["objects"][0]
    objects = [{**obj, "id": str(k)} for k in range(MAX_KIT_OBJECTS + 1)]
    with pytest.raises(InstanceError, match=f"^objects: .*{MAX_KIT_OBJECTS}"):
        parse_instance({**INSTANCE, "objects": objects})
    assert len(parse_instance({**INSTANCE, "objects": objects[:MAX_KIT_OBJECTS]}).objects) == (
        MAX_KIT_OBJECTS
    )


def test_a_schedule_with_nan_times_cannot_be_read() -> None:
    picks = [{**SCHEDULE["picks"][0], "start": float("nan"), "end": float("nan")}]
    with pytest.raises(ScheduleError, match=re.escape("picks[0].start: Input should be a finite")):
        parse_schedule(json_text({**SCHEDULE, "picks": picks}))
