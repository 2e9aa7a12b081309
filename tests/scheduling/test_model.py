"""The domain model refuses bad instances with a message naming the field and the object."""

from __future__ import annotations

import json
from typing import Any

import pytest

from cokitting.model import (
    InstanceError,
    order_cycle,
    parse_instance,
    parse_schedule,
    restricted_order,
)


def base() -> dict[str, Any]:
    return {
        "objects": [
            {"id": 12, "x": 0.45, "human_duration": 4.2, "robot_duration": 7.5, "strain": 6},
            {"id": "b", "x": 1.2, "human_duration": 3.0, "strain": 2, "robot_can_pick": False},
        ],
        "alpha": 0.8,
        "box_change_time": 10.0,
    }


def problems_of(data: Any) -> str:
    with pytest.raises(InstanceError) as caught:
        parse_instance(data)
    return str(caught.value)


def test_a_valid_instance_parses_with_defaults() -> None:
    instance = parse_instance(base())
    assert [o.id for o in instance.objects] == ["12", "b"]
    assert instance.first is True
    assert instance.t_rem_h == 0.0 and instance.t_rem_r == 0.0
    assert instance.objects[0].robot_can_pick is True


def test_json_text_round_trips() -> None:
    instance = parse_instance(json.dumps(base()))
    assert parse_instance(instance.to_json()) == instance


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (
            lambda d: d["objects"][0].update(human_duration=-1),
            "objects[0] (id '12').human_duration",
        ),
        (lambda d: d["objects"][0].pop("human_duration"), "objects[0] (id '12').human_duration"),
        (lambda d: d["objects"][0].pop("robot_duration"), "robot_duration is required"),
        (lambda d: d["objects"][1].update(strain=-2), "objects[1] (id 'b').strain"),
        (
            lambda d: d["objects"][1].update(colour="red"),
            "objects[1] (id 'b').colour: unknown field",
        ),
        (lambda d: d["objects"][1].update(id="12"), "duplicate id '12'"),
        (lambda d: d.update(alpha=1.5), "alpha"),
        (lambda d: d.update(box_change_time=-3), "box_change_time"),
        (lambda d: d.update(speed=3), "speed: unknown field"),
        (lambda d: d.update(objects=[]), "objects"),
        (lambda d: d.update(first=False), "human_remaining, robot_remaining, human_x, robot_x"),
        (lambda d: d["objects"][0].update(x=float("nan")), "objects[0] (id '12').x"),
        (
            lambda d: d["objects"][0].update(before=["c"]),
            "objects[0] (id '12').before: unknown object id 'c'",
        ),
        (
            lambda d: (d["objects"][0].update(before=["b"]), d["objects"][1].update(before=[12])),
            "the packing order has a cycle: '12' before 'b' before '12'",
        ),
        (lambda d: d["objects"][1].update(before=["b"]), "cycle: 'b' before 'b'"),
        (
            lambda d: d["objects"][1].update(agent="robot"),
            "objects[1] (id 'b'): agent: pinned to the robot, which cannot pick it",
        ),
        (lambda d: d["objects"][1].update(agent="both"), "objects[1] (id 'b').agent"),
        (lambda d: d.update(robot_task_before=["b"]), "robot_task_before: only a re-schedule"),
        (
            lambda d: d.update(
                first=False,
                human_remaining=0,
                robot_remaining=2,
                human_x=0,
                robot_x=1,
                human_task_before=["z"],
            ),
            "human_task_before: unknown object id 'z'",
        ),
    ],
)
def test_bad_instances_name_the_field_and_object(change: Any, expected: str) -> None:
    data = base()
    change(data)
    assert expected in problems_of(data)


def test_not_json_and_not_an_object() -> None:
    assert "not valid JSON" in problems_of("{oops")
    assert "must be a JSON object" in problems_of("[1, 2]")


def test_a_robot_duration_is_optional_only_when_the_robot_cannot_pick() -> None:
    data = base()
    data["objects"][1]["robot_duration"] = None
    assert parse_instance(data).objects[1].robot_duration is None


def test_schedule_json_keeps_the_interface_names() -> None:
    text = json.dumps(
        {
            "status": "optimal",
            "objective": 0.7,
            "makespan": 47.11,
            "strain": 31,
            "t_max": 80.0,
            "s_max": 45.0,
            "solver": "cpsat",
            "solve_seconds": 0.012,
            "picks": [{"object": "12", "agent": "robot", "start": 0.0, "end": 7.5}],
        }
    )
    schedule = parse_schedule(text)
    dumped = json.loads(schedule.to_json())
    assert dumped["strain"] == 31 and isinstance(dumped["strain"], int)
    assert set(dumped) >= {
        "status",
        "objective",
        "makespan",
        "strain",
        "t_max",
        "s_max",
        "solver",
        "solve_seconds",
        "picks",
    }
    assert dumped["picks"][0] == {"object": "12", "agent": "robot", "start": 0.0, "end": 7.5}


def test_the_packing_order_and_pins_round_trip_and_are_left_out_when_unset() -> None:
    data = base()
    data["objects"][0].update(before=["b"], agent="human")
    instance = parse_instance(data)
    assert instance.objects[0].before == ("b",)
    assert instance.objects[0].agent == "human"
    assert parse_instance(instance.to_json()) == instance
    dumped = json.loads(instance.to_json())
    assert "before" not in dumped["objects"][1] and "agent" not in dumped["objects"][1]
    assert "robot_task_before" not in dumped


def test_an_order_restricted_to_some_objects_keeps_the_chains_through_the_others() -> None:
    order = {"a": ("b",), "b": ("c", "d"), "c": (), "d": ("a2",), "a2": ()}
    assert restricted_order(order, ["a", "c", "a2"]) == {"a": ("c", "a2"), "c": (), "a2": ()}
    assert order_cycle(order) == []
    assert order_cycle({**order, "a2": ("b",)}) == ["b", "d", "a2", "b"]
