"""REBA, the Rapid Entire Body Assessment (Hignett & McAtamney 2000; thesis Appendix A).

A `Posture` holds the joint angles and the facts an observer (or the Kinect pipeline) records;
`score` turns it into a `RebaResult` with every intermediate score. The scoring itself is
written once, over numpy arrays (`score_many`), so that a stream of frames scores as fast as
one posture; `score` is the one-row case.

Conventions (docs/ergonomics.md): degrees, flexion positive and extension negative, elbow and knee 0
when straight; a printed range "a–b" is closed and ">x" strict, so a value exactly on a
boundary takes the milder score. Table B has the thesis's misprint E6 fixed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
import numpy.typing as npt
from pydantic import (
    BaseModel,
    ConfigDict,
    ValidationError,
    ValidationInfo,
    field_validator,
)

from cokitting.bounds import Flag, Kilograms, Number, Whole
from cokitting.model import validation_problems

IntArray = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

#: Table A (thesis Table A.1), indexed [trunk - 1, neck - 1, legs - 1].
TABLE_A: Final = np.array(
    [
        [[1, 2, 3, 4], [1, 2, 3, 4], [3, 3, 5, 6]],
        [[2, 3, 4, 5], [3, 4, 5, 6], [4, 5, 6, 7]],
        [[2, 4, 5, 6], [4, 5, 6, 7], [5, 6, 7, 8]],
        [[3, 5, 6, 7], [5, 6, 7, 8], [6, 7, 8, 9]],
        [[4, 6, 7, 8], [6, 7, 8, 9], [7, 8, 9, 9]],
    ],
    dtype=np.int64,
)

#: Table B (thesis Table A.2 with erratum E6: upper arm 1, lower arm 1, wrist 3 is 2),
#: indexed [upper_arm - 1, lower_arm - 1, wrist - 1].
TABLE_B: Final = np.array(
    [
        [[1, 2, 2], [1, 2, 3]],
        [[1, 2, 3], [2, 3, 4]],
        [[3, 4, 5], [4, 5, 5]],
        [[4, 5, 5], [5, 6, 7]],
        [[6, 7, 8], [7, 8, 8]],
        [[7, 8, 8], [8, 9, 9]],
    ],
    dtype=np.int64,
)

#: Table C (thesis Table A.3), indexed [score_a - 1, score_b - 1].
TABLE_C: Final = np.array(
    [
        [1, 1, 1, 2, 3, 3, 4, 5, 6, 7, 7, 7],
        [1, 2, 2, 3, 4, 4, 5, 6, 6, 7, 7, 8],
        [2, 3, 3, 3, 4, 5, 6, 7, 7, 8, 8, 8],
        [3, 4, 4, 4, 5, 6, 7, 8, 8, 9, 9, 9],
        [4, 4, 4, 5, 6, 7, 8, 8, 9, 9, 9, 9],
        [6, 6, 6, 7, 8, 8, 9, 9, 10, 10, 10, 10],
        [7, 7, 7, 8, 9, 9, 9, 10, 10, 11, 11, 11],
        [8, 8, 8, 9, 10, 10, 10, 10, 10, 11, 11, 11],
        [9, 9, 9, 10, 10, 10, 11, 11, 11, 12, 12, 12],
        [10, 10, 10, 11, 11, 11, 11, 12, 12, 12, 12, 12],
        [11, 11, 11, 11, 12, 12, 12, 12, 12, 12, 12, 12],
        [12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12],
    ],
    dtype=np.int64,
)

#: When a twist or a side bend counts (degrees, strictly above). REBA leaves them to the
#: observer; these are the thesis's experimental thresholds of Table 3.1. The thesis does not
#: measure neck side bending; it takes the neck twisting threshold.
NECK_TWIST_DEG: Final = 10.0
NECK_SIDE_BEND_DEG: Final = 10.0
TRUNK_TWIST_DEG: Final = 3.8
TRUNK_SIDE_BEND_DEG: Final = 10.0

#: The body's range for every angle of a posture, degrees, closed. Anything outside is not
#: a human posture (or a sensor reading gone wrong) and is refused, never clipped.
ANGLE_RANGES: Final[Mapping[str, tuple[float, float]]] = {
    "neck_flexion": (-90.0, 90.0),
    "neck_twist": (-90.0, 90.0),
    "neck_side_bend": (-60.0, 60.0),
    "trunk_flexion": (-60.0, 135.0),
    "trunk_twist": (-90.0, 90.0),
    "trunk_side_bend": (-60.0, 60.0),
    "knee_flexion": (-15.0, 160.0),
    "upper_arm_flexion": (-90.0, 180.0),
    "lower_arm_flexion": (-15.0, 160.0),
    "wrist_flexion": (-90.0, 90.0),
}

#: The widest trunk "upright" band a posture may ask for: beyond it the 0–20° band is gone.
MAX_UPRIGHT_TOLERANCE: Final = 20.0

ACTION_LEVEL_RISK: Final = ("negligible", "low", "medium", "high", "very high")


class PostureError(ValueError):
    """A posture that no human takes; the message names every field that is wrong."""


class Posture(BaseModel):
    """One posture of the picking side of the body (named as in docs/ergonomics.md), ready to score.

    Twist and side-bend fields are angles in degrees; one counts when its magnitude is above
    the threshold of Table 3.1 (`NECK_TWIST_DEG` and the others). The trunk scores 1
    ("upright") only while ``|trunk_flexion| <= trunk_upright_tolerance`` (default 0: a
    sensor never reads exactly 0, so a measured trunk needs a tolerance to be upright).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    neck_flexion: Number = 0.0
    neck_twist: Number = 0.0
    neck_side_bend: Number = 0.0
    trunk_flexion: Number = 0.0
    trunk_twist: Number = 0.0
    trunk_side_bend: Number = 0.0
    legs_bilateral: Flag = True
    knee_flexion: Number = 0.0
    sitting: Flag = False
    upper_arm_flexion: Number = 0.0
    arm_abducted: Flag = False
    arm_rotated: Flag = False
    shoulder_raised: Flag = False
    arm_supported: Flag = False
    lower_arm_flexion: Number = 0.0
    wrist_flexion: Number = 0.0
    wrist_deviated_or_twisted: Flag = False
    load_kg: Kilograms = 0.0
    shock: Flag = False
    coupling: Whole = 0
    activity_static: Flag = False
    activity_repeated: Flag = False
    activity_rapid_unstable: Flag = False
    trunk_upright_tolerance: Number = 0.0

    @field_validator(*ANGLE_RANGES)
    @classmethod
    def _within_body_range(cls, value: float, info: ValidationInfo) -> float:
        low, high = ANGLE_RANGES[str(info.field_name)]
        if not math.isfinite(value) or not low <= value <= high:
            raise ValueError(f"{value:g}° is outside the body's range [{low:g}, {high:g}]°")
        return value

    @field_validator("coupling")
    @classmethod
    def _coupling(cls, value: int) -> int:
        if not 0 <= value <= 3:
            raise ValueError(f"{value} is not a coupling score (0 good, 1 fair, 2 poor, 3 bad)")
        return value

    @field_validator("trunk_upright_tolerance")
    @classmethod
    def _tolerance(cls, value: float) -> float:
        if not math.isfinite(value) or not 0 <= value <= MAX_UPRIGHT_TOLERANCE:
            raise ValueError(f"{value:g}° must lie in [0, {MAX_UPRIGHT_TOLERANCE:g}]°")
        return value


#: Every posture field with its default, in the model's order.
POSTURE_FIELDS: Final[Mapping[str, Any]] = {
    name: info.default for name, info in Posture.model_fields.items()
}


def parse_posture(data: Any, source: str | None = None) -> Posture:
    """Validate a mapping into a `Posture`, or raise `PostureError` naming the fields."""
    where = f"{source}: " if source else ""
    if not isinstance(data, Mapping):
        raise PostureError(f"{where}a posture must be a JSON object")
    try:
        return Posture.model_validate(data)
    except ValidationError as exc:
        raise PostureError(where + "; ".join(validation_problems(exc, data))) from None


class RebaResult(BaseModel):
    """Every score of the REBA sheet, in the order it is filled in."""

    model_config = ConfigDict(frozen=True)

    neck: int
    trunk: int
    legs: int
    table_a: int
    load: int
    score_a: int
    upper_arm: int
    lower_arm: int
    wrist: int
    table_b: int
    coupling: int
    score_b: int
    table_c: int
    activity: int
    reba: int
    action_level: int
    risk: str


#: The integer scores of a result, which `score_many` gives as arrays.
SCORE_NAMES: Final = tuple(name for name in RebaResult.model_fields if name != "risk")


@dataclass(frozen=True)
class PostureArrays:
    """Many postures as one array per field, all of one length: the input of `score_many`."""

    columns: Mapping[str, npt.NDArray[Any]]
    size: int

    @classmethod
    def build(cls, size: int, **values: npt.ArrayLike) -> PostureArrays:
        """Postures from per-field arrays (or scalars, broadcast); a missing field takes its
        default. Refuses unknown fields and, naming the field and the first bad row, any
        value outside the body's range."""
        unknown = sorted(set(values) - set(POSTURE_FIELDS))
        if unknown:
            raise PostureError(f"unknown posture field(s): {', '.join(unknown)}")
        columns: dict[str, npt.NDArray[Any]] = {}
        for name, default in POSTURE_FIELDS.items():
            kind = _column_kind(default)
            raw = np.asarray(values.get(name, default))
            try:
                column = np.broadcast_to(raw.astype(kind, casting="same_kind"), (size,))
            except (TypeError, ValueError) as exc:
                raise PostureError(f"{name}: cannot be read as {size} {kind.__name__}s") from exc
            columns[name] = column
        arrays = cls(columns, size)
        arrays.check()
        return arrays

    @classmethod
    def from_postures(cls, postures: Sequence[Posture]) -> PostureArrays:
        return cls.build(
            len(postures),
            **{name: [getattr(p, name) for p in postures] for name in POSTURE_FIELDS},
        )

    def __getitem__(self, name: str) -> npt.NDArray[Any]:
        return self.columns[name]

    def __len__(self) -> int:
        return self.size

    def check(self) -> None:
        """Raise `PostureError` naming the field and the first row that no body can take."""
        for name, bad in outside_body_range(self.columns).items():
            low, high = ANGLE_RANGES[name]
            _first_bad(name, self[name], bad, f"° is outside the body's range [{low:g}, {high:g}]")
        load = self["load_kg"]
        _first_bad("load_kg", load, ~(load >= 0) | ~np.isfinite(load), " kg is not a load")
        coupling = self["coupling"]
        _first_bad("coupling", coupling, (coupling < 0) | (coupling > 3), " is not 0-3")
        tolerance = self["trunk_upright_tolerance"]
        _first_bad(
            "trunk_upright_tolerance",
            tolerance,
            ~((tolerance >= 0) & (tolerance <= MAX_UPRIGHT_TOLERANCE)),
            f"° is not an upright tolerance in [0, {MAX_UPRIGHT_TOLERANCE:g}]",
        )


def outside_body_range(columns: Mapping[str, npt.ArrayLike]) -> dict[str, BoolArray]:
    """For each angle field among ``columns``: where it is outside the body's range (or
    not a number)."""
    bad: dict[str, BoolArray] = {}
    for name, (low, high) in ANGLE_RANGES.items():
        if name in columns:
            value = np.asarray(columns[name], dtype=np.float64)
            bad[name] = ~((value >= low) & (value <= high))
    return bad


def _column_kind(default: Any) -> type[np.generic]:
    if isinstance(default, bool):
        return np.bool_
    if isinstance(default, int):
        return np.int64
    return np.float64


def _first_bad(name: str, column: npt.NDArray[Any], bad: BoolArray, message: str) -> None:
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise PostureError(f"{name}: row {row}: {column[row]:g}{message}")


@dataclass(frozen=True)
class RebaArrays:
    """The scores of many postures, one integer array per name of `SCORE_NAMES`."""

    scores: Mapping[str, IntArray]

    def __getitem__(self, name: str) -> IntArray:
        return self.scores[name]

    def __len__(self) -> int:
        return len(self.scores["reba"])

    def result(self, row: int) -> RebaResult:
        values = {name: int(self.scores[name][row]) for name in SCORE_NAMES}
        return RebaResult(**values, risk=ACTION_LEVEL_RISK[values["action_level"]])


def _ints(values: Any) -> IntArray:
    return np.asarray(values, dtype=np.int64)


def neck_score(flexion: FloatArray, twist: FloatArray, side_bend: FloatArray) -> IntArray:
    """1 for 0–20° of flexion; 2 beyond, or for any extension; +1 twisted or side-bent."""
    base = np.where((flexion >= 0) & (flexion <= 20), 1, 2)
    bent = (np.abs(twist) > NECK_TWIST_DEG) | (np.abs(side_bend) > NECK_SIDE_BEND_DEG)
    return _ints(base + bent)


def trunk_score(
    flexion: FloatArray, twist: FloatArray, side_bend: FloatArray, upright_tolerance: FloatArray
) -> IntArray:
    """1 upright; 2 for 0–20° either way; 3 for 20–60° of flexion or over 20° of extension;
    4 over 60° of flexion; +1 twisted or side-bent."""
    base = np.select(
        [np.abs(flexion) <= upright_tolerance, np.abs(flexion) <= 20, flexion <= 60, flexion > 60],
        [1, 2, 3, 4],
    )
    bent = (np.abs(twist) > TRUNK_TWIST_DEG) | (np.abs(side_bend) > TRUNK_SIDE_BEND_DEG)
    return _ints(base + bent)


def legs_score(bilateral: BoolArray, knee_flexion: FloatArray, sitting: BoolArray) -> IntArray:
    """1 with the weight on both legs (or sitting), 2 on one; +1 for knees at 30–60°, +2
    beyond 60° (not when sitting: a seated knee is bent by design)."""
    base = np.where(bilateral | sitting, 1, 2)
    knees = np.select([knee_flexion > 60, knee_flexion >= 30], [2, 1], 0)
    return _ints(base + np.where(sitting, 0, knees))


def load_score(load_kg: npt.ArrayLike, shock: npt.ArrayLike = False) -> IntArray:
    """The thesis's payload score: 0 up to 5 kg, 1 up to 10 kg, 2 beyond; +1 for a shock."""
    load = np.asarray(load_kg, dtype=np.float64)
    return _ints(np.select([load > 10, load > 5], [2, 1], 0) + np.asarray(shock, dtype=bool))


def upper_arm_score(
    flexion: FloatArray,
    abducted_or_rotated: BoolArray,
    raised: BoolArray,
    supported: BoolArray,
) -> IntArray:
    """1 within ±20°; 2 for 20–45° of flexion or over 20° of extension; 3 for 45–90°; 4 over
    90°; +1 abducted or rotated, +1 shoulder raised, −1 arm supported; kept in 1..6."""
    base = np.select([flexion < -20, flexion <= 20, flexion <= 45, flexion <= 90], [2, 1, 2, 3], 4)
    adjusted = base + abducted_or_rotated + raised - supported.astype(np.int64)
    return _ints(np.clip(adjusted, 1, 6))


def lower_arm_score(flexion: FloatArray) -> IntArray:
    """1 for 60–100° of flexion, 2 otherwise."""
    return _ints(np.where((flexion >= 60) & (flexion <= 100), 1, 2))


def wrist_score(flexion: FloatArray, deviated_or_twisted: BoolArray) -> IntArray:
    """1 within ±15°, 2 beyond; +1 deviated or twisted."""
    return _ints(np.where(np.abs(flexion) <= 15, 1, 2) + deviated_or_twisted)


def table_a(trunk: npt.ArrayLike, neck: npt.ArrayLike, legs: npt.ArrayLike) -> IntArray:
    return _ints(TABLE_A[np.asarray(trunk) - 1, np.asarray(neck) - 1, np.asarray(legs) - 1])


def table_b(upper_arm: npt.ArrayLike, lower_arm: npt.ArrayLike, wrist: npt.ArrayLike) -> IntArray:
    upper, lower = np.asarray(upper_arm) - 1, np.asarray(lower_arm) - 1
    return _ints(TABLE_B[upper, lower, np.asarray(wrist) - 1])


def table_c(score_a: npt.ArrayLike, score_b: npt.ArrayLike) -> IntArray:
    """Table C; scores above 12 (a heavy load on a bad posture) read the last row/column."""
    a = np.clip(np.asarray(score_a), 1, 12)
    b = np.clip(np.asarray(score_b), 1, 12)
    return _ints(TABLE_C[a - 1, b - 1])


def action_level(reba: npt.ArrayLike) -> IntArray:
    """0 negligible (1), 1 low (2–3), 2 medium (4–7), 3 high (8–10), 4 very high (11–15)."""
    score = np.asarray(reba)
    return _ints(np.select([score >= 11, score >= 8, score >= 4, score >= 2], [4, 3, 2, 1], 0))


def score_many(postures: PostureArrays) -> RebaArrays:
    """Score every posture at once; see the segment functions for the rules."""
    p = postures
    neck = neck_score(p["neck_flexion"], p["neck_twist"], p["neck_side_bend"])
    trunk = trunk_score(
        p["trunk_flexion"], p["trunk_twist"], p["trunk_side_bend"], p["trunk_upright_tolerance"]
    )
    legs = legs_score(p["legs_bilateral"], p["knee_flexion"], p["sitting"])
    a = table_a(trunk, neck, legs)
    load = load_score(p["load_kg"], p["shock"])
    upper_arm = upper_arm_score(
        p["upper_arm_flexion"],
        p["arm_abducted"] | p["arm_rotated"],
        p["shoulder_raised"],
        p["arm_supported"],
    )
    lower_arm = lower_arm_score(p["lower_arm_flexion"])
    wrist = wrist_score(p["wrist_flexion"], p["wrist_deviated_or_twisted"])
    b = table_b(upper_arm, lower_arm, wrist)
    coupling = p["coupling"].astype(np.int64)
    c = table_c(a + load, b + coupling)
    activity = p["activity_static"].astype(np.int64) + p["activity_repeated"]
    activity = activity + p["activity_rapid_unstable"]
    reba = c + activity
    values = {
        "neck": neck,
        "trunk": trunk,
        "legs": legs,
        "table_a": a,
        "load": load,
        "score_a": a + load,
        "upper_arm": upper_arm,
        "lower_arm": lower_arm,
        "wrist": wrist,
        "table_b": b,
        "coupling": coupling,
        "score_b": b + coupling,
        "table_c": c,
        "activity": activity,
        "reba": reba,
        "action_level": action_level(reba),
    }
    return RebaArrays({name: np.asarray(values[name], dtype=np.int64) for name in SCORE_NAMES})


def score(posture: Posture) -> RebaResult:
    """The REBA sheet of one posture."""
    return score_many(PostureArrays.from_postures([posture])).result(0)
