"""REBA: every table cell, every boundary, worked postures, vectorised = scalar."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cokitting.ergonomics.reba import (
    ANGLE_RANGES,
    POSTURE_FIELDS,
    Posture,
    PostureArrays,
    PostureError,
    parse_posture,
    score,
    score_many,
    table_c,
)
from hostile_input import json_values, mutated, refused_or_accepted

# The published tables, as the thesis prints them (Appendix A), Table B with erratum E6.
# Table A: one row per trunk score; columns neck 1 legs 1-4, neck 2 legs 1-4, neck 3 legs 1-4.
PRINTED_TABLE_A = """
1 2 3 4 1 2 3 4 3 3 5 6
2 3 4 5 3 4 5 6 4 5 6 7
2 4 5 6 4 5 6 7 5 6 7 8
3 5 6 7 5 6 7 8 6 7 8 9
4 6 7 8 6 7 8 9 7 8 9 9
"""
# Table B: one row per upper arm score; columns lower arm 1 wrist 1-3, lower arm 2 wrist 1-3.
PRINTED_TABLE_B = """
1 2 2 1 2 3
1 2 3 2 3 4
3 4 5 4 5 5
4 5 5 5 6 7
6 7 8 7 8 8
7 8 8 8 9 9
"""
# Table C: one row per score A (1-12), one column per score B (1-12).
PRINTED_TABLE_C = """
1 1 1 2 3 3 4 5 6 7 7 7
1 2 2 3 4 4 5 6 6 7 7 8
2 3 3 3 4 5 6 7 7 8 8 8
3 4 4 4 5 6 7 8 8 9 9 9
4 4 4 5 6 7 8 8 9 9 9 9
6 6 6 7 8 8 9 9 10 10 10 10
7 7 7 8 9 9 9 10 10 11 11 11
8 8 8 9 10 10 10 10 10 11 11 11
9 9 9 10 10 10 11 11 11 12 12 12
10 10 10 11 11 11 11 12 12 12 12 12
11 11 11 11 12 12 12 12 12 12 12 12
12 12 12 12 12 12 12 12 12 12 12 12
"""


def printed(text: str) -> list[list[int]]:
    return [[int(v) for v in line.split()] for line in text.strip().splitlines()]


# Postures that give each segment score.
NECK = {1: {"neck_flexion": 10}, 2: {"neck_flexion": 30}, 3: {"neck_flexion": -5, "neck_twist": 20}}
TRUNK = {
    1: {"trunk_flexion": 0},
    2: {"trunk_flexion": -10},
    3: {"trunk_flexion": 40},
    4: {"trunk_flexion": 70},
    5: {"trunk_flexion": 70, "trunk_side_bend": 15},
}
LEGS = {
    1: {"legs_bilateral": True},
    2: {"legs_bilateral": False, "knee_flexion": 10},
    3: {"legs_bilateral": True, "knee_flexion": 80},
    4: {"legs_bilateral": False, "knee_flexion": 70},
}
UPPER_ARM = {
    1: {"upper_arm_flexion": 10},
    2: {"upper_arm_flexion": -30},
    3: {"upper_arm_flexion": 60},
    4: {"upper_arm_flexion": 120},
    5: {"upper_arm_flexion": 120, "arm_abducted": True},
    6: {"upper_arm_flexion": 120, "arm_rotated": True, "shoulder_raised": True},
}
LOWER_ARM = {1: {"lower_arm_flexion": 80}, 2: {"lower_arm_flexion": 20}}
WRIST = {
    1: {"wrist_flexion": 0},
    2: {"wrist_flexion": -30},
    3: {"wrist_flexion": 30, "wrist_deviated_or_twisted": True},
}


def posture(*parts: dict[str, Any], **extra: Any) -> Posture:
    fields: dict[str, Any] = {}
    for part in parts:
        fields.update(part)
    fields.update(extra)
    return Posture(**fields)


def test_every_cell_of_table_a() -> None:
    rows = printed(PRINTED_TABLE_A)
    for trunk, neck, legs in itertools.product(range(1, 6), range(1, 4), range(1, 5)):
        result = score(posture(TRUNK[trunk], NECK[neck], LEGS[legs]))
        assert (result.trunk, result.neck, result.legs) == (trunk, neck, legs)
        assert result.table_a == rows[trunk - 1][(neck - 1) * 4 + legs - 1]


def test_every_cell_of_table_b_with_erratum_e6() -> None:
    rows = printed(PRINTED_TABLE_B)
    for upper, lower, wrist in itertools.product(range(1, 7), range(1, 3), range(1, 4)):
        result = score(posture(UPPER_ARM[upper], LOWER_ARM[lower], WRIST[wrist]))
        assert (result.upper_arm, result.lower_arm, result.wrist) == (upper, lower, wrist)
        assert result.table_b == rows[upper - 1][(lower - 1) * 3 + wrist - 1]
    assert score(posture(UPPER_ARM[1], LOWER_ARM[1], WRIST[3])).table_b == 2  # E6


def _group_a_for(score_a: int) -> dict[str, Any]:
    """A posture whose score A (table A + load) is ``score_a``."""
    if score_a <= 9:
        table_a_cells = printed(PRINTED_TABLE_A)
        for trunk, neck, legs in itertools.product(range(1, 6), range(1, 4), range(1, 5)):
            if table_a_cells[trunk - 1][(neck - 1) * 4 + legs - 1] == score_a:
                return {**TRUNK[trunk], **NECK[neck], **LEGS[legs]}
    load = {10: {"load_kg": 7}, 11: {"load_kg": 12}, 12: {"load_kg": 12, "shock": True}}
    return {**TRUNK[5], **NECK[3], **LEGS[4], **load[score_a]}


def _group_b_for(score_b: int) -> dict[str, Any]:
    """A posture whose score B (table B + coupling) is ``score_b``."""
    cells = printed(PRINTED_TABLE_B)
    coupling = max(0, score_b - 9)
    for upper, lower, wrist in itertools.product(range(1, 7), range(1, 3), range(1, 4)):
        if cells[upper - 1][(lower - 1) * 3 + wrist - 1] == score_b - coupling:
            return {**UPPER_ARM[upper], **LOWER_ARM[lower], **WRIST[wrist], "coupling": coupling}
    raise AssertionError(score_b)


def test_every_cell_of_table_c() -> None:
    rows = printed(PRINTED_TABLE_C)
    for a, b in itertools.product(range(1, 13), range(1, 13)):
        result = score(posture(_group_a_for(a), _group_b_for(b)))
        assert (result.score_a, result.score_b) == (a, b)
        assert result.table_c == rows[a - 1][b - 1] == table_c(a, b)
        assert result.reba == result.table_c  # no activity


@pytest.mark.parametrize(
    ("fields", "name", "expected"),
    [
        # Neck: 0-20 flexion 1; beyond, or any extension, 2.
        ({"neck_flexion": 0}, "neck", 1),
        ({"neck_flexion": 20}, "neck", 1),
        ({"neck_flexion": 20.01}, "neck", 2),
        ({"neck_flexion": -0.01}, "neck", 2),
        ({"neck_flexion": -45}, "neck", 2),
        ({"neck_twist": 10}, "neck", 1),
        ({"neck_twist": -10.01}, "neck", 2),
        ({"neck_side_bend": 10.01}, "neck", 2),
        ({"neck_twist": 30, "neck_side_bend": 30}, "neck", 2),  # one +1 for both
        # Trunk, default tolerance 0.
        ({"trunk_flexion": 0}, "trunk", 1),
        ({"trunk_flexion": 0.01}, "trunk", 2),
        ({"trunk_flexion": 20}, "trunk", 2),
        ({"trunk_flexion": 20.01}, "trunk", 3),
        ({"trunk_flexion": 60}, "trunk", 3),
        ({"trunk_flexion": 60.01}, "trunk", 4),
        ({"trunk_flexion": -20}, "trunk", 2),
        ({"trunk_flexion": -20.01}, "trunk", 3),
        ({"trunk_flexion": 5, "trunk_upright_tolerance": 5}, "trunk", 1),
        ({"trunk_flexion": -5, "trunk_upright_tolerance": 5}, "trunk", 1),
        ({"trunk_flexion": 5.01, "trunk_upright_tolerance": 5}, "trunk", 2),
        ({"trunk_twist": 3.8}, "trunk", 1),
        ({"trunk_twist": 3.81}, "trunk", 2),
        ({"trunk_side_bend": 10}, "trunk", 1),
        ({"trunk_side_bend": -10.01}, "trunk", 2),
        ({"trunk_flexion": 70, "trunk_twist": 20, "trunk_side_bend": 20}, "trunk", 5),
        # Legs: knees 30 and 60 take +1, beyond 60 +2; not when sitting.
        ({"knee_flexion": 29.99}, "legs", 1),
        ({"knee_flexion": 30}, "legs", 2),
        ({"knee_flexion": 60}, "legs", 2),
        ({"knee_flexion": 60.01}, "legs", 3),
        ({"legs_bilateral": False}, "legs", 2),
        ({"legs_bilateral": False, "knee_flexion": 90}, "legs", 4),
        ({"legs_bilateral": False, "sitting": True, "knee_flexion": 90}, "legs", 1),
        # Load: up to 5 kg 0, up to 10 kg 1, beyond 2; +1 for a shock.
        ({"load_kg": 5}, "load", 0),
        ({"load_kg": 5.01}, "load", 1),
        ({"load_kg": 10}, "load", 1),
        ({"load_kg": 10.01}, "load", 2),
        ({"load_kg": 0, "shock": True}, "load", 1),
        ({"load_kg": 25, "shock": True}, "load", 3),
        # Upper arm: ±20 1, 45 2, 90 3; adjustments kept in 1..6.
        ({"upper_arm_flexion": 20}, "upper_arm", 1),
        ({"upper_arm_flexion": -20}, "upper_arm", 1),
        ({"upper_arm_flexion": 20.01}, "upper_arm", 2),
        ({"upper_arm_flexion": -20.01}, "upper_arm", 2),
        ({"upper_arm_flexion": 45}, "upper_arm", 2),
        ({"upper_arm_flexion": 45.01}, "upper_arm", 3),
        ({"upper_arm_flexion": 90}, "upper_arm", 3),
        ({"upper_arm_flexion": 90.01}, "upper_arm", 4),
        ({"upper_arm_flexion": 0, "arm_supported": True}, "upper_arm", 1),
        ({"upper_arm_flexion": 60, "arm_supported": True}, "upper_arm", 2),
        ({"upper_arm_flexion": 60, "arm_abducted": True, "arm_rotated": True}, "upper_arm", 4),
        (
            {
                "upper_arm_flexion": 150,
                "arm_abducted": True,
                "arm_rotated": True,
                "shoulder_raised": True,
            },
            "upper_arm",
            6,
        ),
        # Lower arm: 60 and 100 score 1.
        ({"lower_arm_flexion": 59.99}, "lower_arm", 2),
        ({"lower_arm_flexion": 60}, "lower_arm", 1),
        ({"lower_arm_flexion": 100}, "lower_arm", 1),
        ({"lower_arm_flexion": 100.01}, "lower_arm", 2),
        # Wrist: ±15 scores 1.
        ({"wrist_flexion": 15}, "wrist", 1),
        ({"wrist_flexion": -15}, "wrist", 1),
        ({"wrist_flexion": 15.01}, "wrist", 2),
        ({"wrist_flexion": -15.01}, "wrist", 2),
        ({"wrist_deviated_or_twisted": True}, "wrist", 2),
        # Coupling and activity.
        ({"coupling": 3}, "coupling", 3),
        ({"activity_static": True, "activity_repeated": True}, "activity", 2),
        (
            {"activity_static": True, "activity_repeated": True, "activity_rapid_unstable": True},
            "activity",
            3,
        ),
    ],
)
def test_boundaries_of_design_section_5(fields: dict[str, Any], name: str, expected: int) -> None:
    base = {"lower_arm_flexion": 80}  # a neutral elbow, so that only ``fields`` count
    assert getattr(score(Posture(**{**base, **fields})), name) == expected


@pytest.mark.parametrize(
    ("reba", "level", "risk"),
    [
        (1, 0, "negligible"),
        (2, 1, "low"),
        (3, 1, "low"),
        (4, 2, "medium"),
        (7, 2, "medium"),
        (8, 3, "high"),
        (10, 3, "high"),
        (11, 4, "very high"),
        (15, 4, "very high"),
    ],
)
def test_action_levels(reba: int, level: int, risk: str) -> None:
    activity = {"activity_static": True, "activity_repeated": True, "activity_rapid_unstable": True}
    for a, b in itertools.product(range(1, 13), range(1, 13)):
        for extra in range(4):
            if table_c(a, b) + extra == reba:
                flags = dict(list(activity.items())[:extra])
                result = score(posture(_group_a_for(a), _group_b_for(b), flags))
                assert (result.reba, result.action_level, result.risk) == (reba, level, risk)
                return
    raise AssertionError(reba)


def test_worked_postures() -> None:
    # Lifting a 7 kg box from the floor, twisted, squatting, elbows nearly straight:
    # neck 2; trunk 4+1; legs 1+2 -> A 8, +1 load = 9; upper arm 3, lower arm 2, wrist 2
    # -> B 5, +1 coupling (fair) = 6; C(9, 6) = 10; +1 repeated = 11, very high.
    lift = score(
        Posture(
            neck_flexion=-10,
            trunk_flexion=70,
            trunk_twist=15,
            knee_flexion=90,
            upper_arm_flexion=50,
            lower_arm_flexion=30,
            wrist_flexion=20,
            load_kg=7,
            coupling=1,
            activity_repeated=True,
        )
    )
    assert (lift.neck, lift.trunk, lift.legs, lift.table_a, lift.score_a) == (2, 5, 3, 8, 9)
    assert (lift.upper_arm, lift.lower_arm, lift.wrist, lift.table_b, lift.score_b) == (
        3,
        2,
        2,
        5,
        6,
    )
    assert (lift.table_c, lift.reba, lift.action_level, lift.risk) == (10, 11, 4, "very high")

    # Reaching a shelf above the head: neck extended and twisted 3, trunk extended 25° 3,
    # on one foot 2 -> A 6; upper arm 130° raised and abducted 6, elbow 20° 2, wrist
    # extended 30° 2 -> B 9; C(6, 9) = 10, high.
    reach = score(
        Posture(
            neck_flexion=-30,
            neck_twist=25,
            trunk_flexion=-25,
            legs_bilateral=False,
            upper_arm_flexion=130,
            shoulder_raised=True,
            arm_abducted=True,
            lower_arm_flexion=20,
            wrist_flexion=-30,
        )
    )
    assert (reach.table_a, reach.table_b, reach.reba, reach.risk) == (6, 9, 10, "high")

    # Sorting parts at a bench, seated and supported: every segment in its best band.
    # A 1, B 1 -> 1, negligible.
    bench = score(
        Posture(
            neck_flexion=15,
            sitting=True,
            knee_flexion=90,
            upper_arm_flexion=15,
            arm_supported=True,
            lower_arm_flexion=80,
            wrist_flexion=5,
        )
    )
    assert (bench.table_a, bench.table_b, bench.reba, bench.action_level) == (1, 1, 1, 0)

    # Picking at waist height with a 12 kg load and a poor handle, static for minutes:
    # neck 1, trunk 2, legs 1 -> A 2, +2 load = 4; upper arm 2, lower arm 1, wrist 1 -> B 1,
    # +2 coupling = 3; C(4, 3) = 4, +1 static = 5, medium.
    waist = score(
        Posture(
            neck_flexion=10,
            trunk_flexion=15,
            upper_arm_flexion=30,
            lower_arm_flexion=70,
            load_kg=12,
            coupling=2,
            activity_static=True,
        )
    )
    assert (waist.score_a, waist.score_b, waist.table_c, waist.reba) == (4, 3, 4, 5)
    assert waist.risk == "medium"


@pytest.mark.parametrize(
    ("fields", "named"),
    [
        ({"neck_flexion": 120}, "neck_flexion"),
        ({"trunk_flexion": -80}, "trunk_flexion"),
        ({"knee_flexion": 200}, "knee_flexion"),
        ({"upper_arm_flexion": 181}, "upper_arm_flexion"),
        ({"wrist_flexion": float("nan")}, "wrist_flexion"),
        ({"coupling": 5}, "coupling"),
        ({"coupling": 1.5}, "coupling"),
        ({"load_kg": -1}, "load_kg"),
        ({"trunk_upright_tolerance": 30}, "trunk_upright_tolerance"),
        ({"elbow": 30}, "elbow"),
    ],
)
def test_impossible_postures_are_refused_naming_the_field(
    fields: dict[str, Any], named: str
) -> None:
    with pytest.raises(PostureError, match=named):
        parse_posture(fields, "posture.json")
    with pytest.raises(ValueError, match=named):
        Posture(**fields)


def test_arrays_refuse_a_bad_row_naming_field_and_row() -> None:
    flexion = np.zeros(10)
    flexion[7] = 140.0
    with pytest.raises(PostureError, match="trunk_flexion: row 7"):
        PostureArrays.build(10, trunk_flexion=flexion)
    with pytest.raises(PostureError, match="coupling"):
        PostureArrays.build(3, coupling=[0, 1, 4])
    with pytest.raises(PostureError, match="unknown"):
        PostureArrays.build(3, trunk=[0, 1, 4])


angle = {name: st.floats(low, high) for name, (low, high) in ANGLE_RANGES.items()}
flags = {
    name: st.booleans() for name, default in POSTURE_FIELDS.items() if isinstance(default, bool)
}
postures = st.builds(
    Posture,
    **angle,
    **flags,
    load_kg=st.floats(0, 40),
    coupling=st.integers(0, 3),
    trunk_upright_tolerance=st.floats(0, 20),
)


@settings(max_examples=60, deadline=None)
@given(st.lists(postures, min_size=1, max_size=20))
def test_vectorised_scores_equal_one_by_one(batch: list[Posture]) -> None:
    many = score_many(PostureArrays.from_postures(batch))
    assert len(many) == len(batch)
    for row, p in enumerate(batch):
        one = score(p)
        assert many.result(row) == one
        assert 1 <= one.reba <= 15
        assert one.reba == one.table_c + one.activity


@settings(max_examples=200, deadline=None)
@given(st.one_of(mutated(dict(POSTURE_FIELDS)), json_values))
def test_a_hostile_posture_is_refused_by_name_or_scored(data: Any) -> None:
    posture = refused_or_accepted(lambda: parse_posture(data), PostureError)
    if posture is not None:
        assert 1 <= score(posture).reba <= 15


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("neck_twist", True),
        ("trunk_flexion", True),
        ("load_kg", "5"),
        ("sitting", "yes"),
        ("shock", 1),
        ("coupling", 1.0),
        ("load_kg", 1e308),
        ("neck_flexion", float("nan")),
    ],
)
def test_a_posture_field_of_a_wrong_type_is_refused_by_name(field: str, value: Any) -> None:
    with pytest.raises(PostureError, match=f"^{field}: "):
        parse_posture({field: value})
