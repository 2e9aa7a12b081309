"""The one skeleton model of the pipeline, and CoKitting's own skeleton files (CSV, JSON).

A recording is a sequence of frames, whatever sensor made it: the readers of
`ergonomics.sources` map a Kinect's, a motion-capture suit's, an optical system's or a
camera's joints onto the 25 joints the angles are computed on (`angles.Joint`, in Kinect v2
order, the set the thesis's angles are defined on). Each frame has a time (seconds), a phase
(``relaxed`` for the subject standing relaxed, arms down, which is the reference of the
shoulder raise; ``pick`` while the hand is at an object; empty otherwise), the height of the
object being picked (cm, on ``pick`` frames), and for each joint its x, y, z in metres in the
source's own space and its tracking state (``tracked``, ``inferred`` or ``not_tracked``; the
Kinect's 2, 1, 0 are read too). The recording may say the subject's height (cm), the picking
arm, and where its vertical comes from: the Kinect's floor plane (a, b, c, d with
a x + b y + c z + d = 0 on the floor), an up vector (a motion-capture file's up axis), or
``relaxed`` (a camera's: the body's axis in the relaxed frames); without any, +Y is up. It
may name its source and list the angles its source measures too badly to score
(``excluded_angles``, e.g. a single camera's wrist and twists).

CSV: ``#`` lines first (``# cokitting-skeleton 1``, then ``# key: value`` for
``subject_height_cm``, ``arm``, ``floor`` as ``a,b,c,d``, ``up`` as ``x,y,z`` or
``relaxed``, ``source`` and ``excluded_angles`` as a comma-separated list), then a header row
``time_s,phase,object_height_cm,SpineBase_x,SpineBase_y,SpineBase_z,SpineBase_state,...``
(all 25 joints) and one row per frame.

JSON: ``{"format": "cokitting-skeleton", "version": 1, "subject_height_cm": 180,
"arm": "right", "floor": [a, b, c, d], "up": null, "source": "...", "excluded_angles": [],
"frames": [{"time_s": 0.0, "phase": "relaxed", "object_height_cm": null,
"joints": [[x, y, z, "tracked"], ... 25 joints]}, ...]}``.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np
import numpy.typing as npt

from cokitting.bounds import (
    MAX_COORDINATE_METRES,
    MAX_HEIGHT_CM,
    MAX_RECORDING_SECONDS,
    MAX_STATURE_CM,
    MIN_STATURE_CM,
)
from cokitting.documents import DecodeError, decode_json
from cokitting.ergonomics.angles import ANGLE_NAMES, JOINT_COUNT, SIDES, Joint, Side, Tracking

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

FORMAT: Final = "cokitting-skeleton"
VERSION: Final = 1
PHASES: Final = ("", "relaxed", "pick")
META_KEYS: Final = ("subject_height_cm", "arm", "floor", "up", "source", "excluded_angles")
FIXED_COLUMNS: Final = ("time_s", "phase", "object_height_cm")
JOINT_COLUMNS: Final = tuple(
    f"{joint.name}_{part}" for joint in Joint for part in ("x", "y", "z", "state")
)
COLUMNS: Final = FIXED_COLUMNS + JOINT_COLUMNS

Floor = tuple[float, float, float, float]
#: Where the vertical comes from when there is no floor plane: an up vector in the
#: recording's space, or ``relaxed``, the body's axis in the relaxed frames.
Up = tuple[float, float, float] | Literal["relaxed"]
RELAXED: Final = "relaxed"


class RecordingError(ValueError):
    """A recording that cannot be read; the message names the line or frame and the field."""


@dataclass(frozen=True)
class Recording:
    """Frames of one subject: times ``(n,)``, positions ``(n, 25, 3)`` m, states ``(n, 25)``,
    phases and object heights ``(n,)`` (NaN where none)."""

    times_s: FloatArray
    positions: FloatArray
    states: IntArray
    phases: tuple[str, ...]
    object_heights_cm: FloatArray
    subject_height_cm: float | None = None
    arm: Side | None = None
    floor: Floor | None = None
    up: Up | None = None
    source: str = ""
    excluded_angles: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.times_s)
        if n == 0:
            raise RecordingError("a recording needs at least one frame")
        shapes = {
            "positions": (self.positions.shape, (n, JOINT_COUNT, 3)),
            "states": (self.states.shape, (n, JOINT_COUNT)),
            "object_heights_cm": (self.object_heights_cm.shape, (n,)),
        }
        for name, (shape, expected) in shapes.items():
            if shape != expected:
                raise RecordingError(f"{name}: shape {shape}, expected {expected}")
        if len(self.phases) != n:
            raise RecordingError(f"phases: {len(self.phases)} for {n} frames")
        for k, phase in enumerate(self.phases):
            if phase not in PHASES:
                raise RecordingError(f"frame {k}: phase {phase!r} is not one of {PHASES}")
            if phase == "pick" and not math.isfinite(self.object_heights_cm[k]):
                raise RecordingError(f"frame {k}: a pick frame needs object_height_cm")
        if not np.all(np.isfinite(self.times_s)) or np.any(np.diff(self.times_s) < 0):
            raise RecordingError("time_s: times must be finite and never decrease")
        if np.any(np.abs(self.times_s) > MAX_RECORDING_SECONDS):
            raise RecordingError(f"time_s: a time beyond {MAX_RECORDING_SECONDS:g} s")
        if np.any(self.object_heights_cm < 0) or np.any(self.object_heights_cm > MAX_HEIGHT_CM):
            raise RecordingError(f"object_height_cm: a height outside [0, {MAX_HEIGHT_CM:g}] cm")
        tracked = self.states != Tracking.not_tracked
        if not np.all(np.isfinite(self.positions[tracked])):
            raise RecordingError("positions: a tracked joint without a finite position")
        if np.any(np.abs(self.positions[tracked]) > MAX_COORDINATE_METRES):
            raise RecordingError(f"positions: a joint beyond {MAX_COORDINATE_METRES:g} m")
        if self.subject_height_cm is not None and not (
            MIN_STATURE_CM <= self.subject_height_cm <= MAX_STATURE_CM
        ):
            raise RecordingError(
                f"subject_height_cm: {self.subject_height_cm:g} cm is outside "
                f"[{MIN_STATURE_CM:g}, {MAX_STATURE_CM:g}] cm"
            )
        if self.arm is not None and self.arm not in SIDES:
            raise RecordingError(f"arm: {self.arm!r} is neither right nor left")
        if self.floor is not None and (len(self.floor) != 4 or not math.hypot(*self.floor[:3]) > 0):
            raise RecordingError("floor: needs a, b, c, d with a non-zero normal (a, b, c)")
        if isinstance(self.up, str) and self.up != RELAXED:
            raise RecordingError(f"up: {self.up!r} is neither x, y, z nor relaxed")
        if isinstance(self.up, tuple) and not (len(self.up) == 3 and math.hypot(*self.up) > 0):
            raise RecordingError(f"up: {self.up!r} is not a non-zero x, y, z")
        unknown = sorted(set(self.excluded_angles) - set(ANGLE_NAMES))
        if unknown:
            raise RecordingError(f"excluded_angles: {', '.join(unknown)} is no angle")

    def __len__(self) -> int:
        return len(self.times_s)


def _state(value: Any, where: str) -> int:
    if isinstance(value, str):
        text = value.strip()
        if text in Tracking.__members__:
            return int(Tracking[text])
        if text in {"0", "1", "2"}:
            return int(text)
    elif isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 2:
        return value
    raise RecordingError(
        f"{where}: {value!r} is not a tracking state (tracked, inferred, not_tracked)"
    )


def _number(value: Any, where: str, *, optional: bool = False, text: bool = True) -> float:
    """A finite number; from text only when ``text`` (a CSV cell), never in JSON."""
    if optional and (value is None or value == ""):
        return math.nan
    if isinstance(value, bool) or (isinstance(value, str) and not text):
        raise RecordingError(f"{where}: {value!r} is not a number")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise RecordingError(f"{where}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise RecordingError(f"{where}: {value!r} is not a finite number")
    return number


def _numbers(value: Any, count: int, where: str, text: bool) -> tuple[float, ...]:
    parts = value.split(",") if isinstance(value, str) and text else value
    if not isinstance(parts, list | tuple) or len(parts) != count:
        raise RecordingError(f"{where}: needs {count} numbers")
    return tuple(_number(v, where, text=text) for v in parts)


def _meta(values: dict[str, Any], where: str, *, text: bool) -> dict[str, Any]:
    """The recording's fields from its header lines (CSV, ``text``) or top-level keys (JSON)."""
    unknown = sorted(set(values) - set(META_KEYS))
    if unknown:
        raise RecordingError(f"{where}unknown field(s) {', '.join(unknown)}")
    height = values.get("subject_height_cm")
    arm = values.get("arm")
    floor = values.get("floor")
    up = values.get("up")
    source = values.get("source") or ""
    excluded = values.get("excluded_angles") or ()
    if arm is not None and arm not in SIDES:
        raise RecordingError(f"{where}arm: {arm!r} is neither right nor left")
    if not isinstance(source, str):
        raise RecordingError(f"{where}source: {source!r} is not a text")
    if isinstance(excluded, str) and text:
        excluded = [name.strip() for name in excluded.split(",") if name.strip()]
    if not isinstance(excluded, list | tuple) or not all(isinstance(n, str) for n in excluded):
        raise RecordingError(f"{where}excluded_angles: a list of angle names is required")
    a, b, c, d = _numbers(floor, 4, f"{where}floor", text) if floor is not None else (0, 0, 0, 0)
    if up is not None and up != RELAXED:
        x, y, z = _numbers(up, 3, f"{where}up (x, y, z or relaxed)", text)
        up = (x, y, z)
    return {
        "subject_height_cm": (
            None if height is None else _number(height, f"{where}subject_height_cm", text=text)
        ),
        "arm": arm,
        "floor": (a, b, c, d) if floor is not None else None,
        "up": up,
        "source": source,
        "excluded_angles": tuple(excluded),
    }


def read_recording(text: str, source: str = "recording") -> Recording:
    """A recording from CSV or JSON text (JSON when it starts with ``{``)."""
    if text.lstrip().startswith("{"):
        return read_json(text, source)
    return read_csv(text, source)


def read_csv(text: str, source: str = "recording") -> Recording:
    lines = text.splitlines()
    meta: dict[str, Any] = {}
    k = 0
    while k < len(lines) and lines[k].startswith("#"):
        content = lines[k][1:].strip()
        if k == 0 and content.startswith(FORMAT):
            if content != f"{FORMAT} {VERSION}":
                raise RecordingError(f"{source} line 1: unsupported version {content!r}")
        elif content:
            key, sep, value = content.partition(":")
            if not sep:
                raise RecordingError(f"{source} line {k + 1}: expected '# key: value'")
            meta[key.strip()] = value.strip()
        k += 1
    fields = _meta(meta, f"{source}: ", text=True)
    rows = list(csv.reader(lines[k:]))
    if not rows:
        raise RecordingError(f"{source}: no header row")
    header = [c.strip() for c in rows[0]]
    missing = [c for c in COLUMNS if c not in header]
    extra = [c for c in header if c not in COLUMNS]
    if missing or extra:
        problems = ([f"missing {', '.join(missing[:4])}"] if missing else []) + (
            [f"unknown {', '.join(extra[:4])}"] if extra else []
        )
        raise RecordingError(f"{source} line {k + 1}: header: {'; '.join(problems)}")
    index = {name: header.index(name) for name in COLUMNS}
    frames = [r for r in rows[1:] if any(cell.strip() for cell in r)]
    n = len(frames)
    times = np.empty(n)
    positions = np.empty((n, JOINT_COUNT, 3))
    states = np.empty((n, JOINT_COUNT), dtype=np.int64)
    heights = np.empty(n)
    phases: list[str] = []
    for f, row in enumerate(frames):
        line = f"{source} line {k + 2 + f}"
        if len(row) != len(header):
            raise RecordingError(f"{line}: {len(row)} values for {len(header)} columns")
        times[f] = _number(row[index["time_s"]], f"{line}: time_s")
        phases.append(row[index["phase"]].strip())
        heights[f] = _number(
            row[index["object_height_cm"]], f"{line}: object_height_cm", optional=True
        )
        for joint in Joint:
            state = _state(row[index[f"{joint.name}_state"]], f"{line}: {joint.name}_state")
            states[f, joint] = state
            for axis, part in enumerate("xyz"):
                column = f"{joint.name}_{part}"
                positions[f, joint, axis] = _number(
                    row[index[column]], f"{line}: {column}", optional=state == 0
                )
    return _built(source, times, positions, states, tuple(phases), heights, fields)


def _built(source: str, *args: Any) -> Recording:
    *frames, fields = args
    try:
        return Recording(*frames, **fields)
    except RecordingError as exc:
        raise RecordingError(f"{source}: {exc}") from None


def read_json(text: str, source: str = "recording") -> Recording:
    try:
        data = decode_json(text)
    except DecodeError as exc:
        raise RecordingError(f"{source}: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise RecordingError(f"{source}: format: not a {FORMAT} file")
    if data.get("version") != VERSION:
        raise RecordingError(f"{source}: version: {data.get('version')!r} is not {VERSION}")
    frames = data.get("frames")
    if not isinstance(frames, list):
        raise RecordingError(f"{source}: frames: a list of frames is required")
    meta = {k: v for k, v in data.items() if k not in ("format", "version", "frames")}
    fields = _meta(meta, f"{source}: ", text=False)
    n = len(frames)
    times = np.empty(n)
    positions = np.empty((n, JOINT_COUNT, 3))
    states = np.empty((n, JOINT_COUNT), dtype=np.int64)
    heights = np.empty(n)
    phases: list[str] = []
    for f, frame in enumerate(frames):
        where = f"{source}: frames[{f}]"
        if not isinstance(frame, dict):
            raise RecordingError(f"{where}: a frame must be an object")
        unknown = sorted(set(frame) - {"time_s", "phase", "object_height_cm", "joints"})
        if unknown:
            raise RecordingError(f"{where}: unknown field(s) {', '.join(unknown)}")
        times[f] = _number(frame.get("time_s"), f"{where}.time_s", text=False)
        phase = frame.get("phase", "")
        phases.append("" if phase is None else phase if isinstance(phase, str) else repr(phase))
        heights[f] = _number(
            frame.get("object_height_cm"), f"{where}.object_height_cm", optional=True, text=False
        )
        joints = frame.get("joints")
        if not isinstance(joints, list) or len(joints) != JOINT_COUNT:
            raise RecordingError(f"{where}.joints: {JOINT_COUNT} joints [x, y, z, state] needed")
        for j, joint in enumerate(joints):
            at = f"{where}.joints[{j}] ({Joint(j).name})"
            if not isinstance(joint, list) or len(joint) != 4:
                raise RecordingError(f"{at}: expected [x, y, z, state]")
            states[f, j] = _state(joint[3], at)
            for axis in range(3):
                positions[f, j, axis] = _number(
                    joint[axis], at, optional=states[f, j] == 0, text=False
                )
    return _built(source, times, positions, states, tuple(phases), heights, fields)


def _format(value: float) -> str:
    return "" if not math.isfinite(value) else f"{value:.5f}".rstrip("0").rstrip(".")


def write_csv(recording: Recording) -> str:
    buffer = io.StringIO()
    buffer.write(f"# {FORMAT} {VERSION}\n")
    for key, value in _meta_items(recording):
        buffer.write(f"# {key}: {value}\n")
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMNS)
    for f in range(len(recording)):
        row = [_format(recording.times_s[f]), recording.phases[f]]
        row.append(_format(recording.object_heights_cm[f]))
        for j in range(JOINT_COUNT):
            row.extend(_format(v) for v in recording.positions[f, j])
            row.append(Tracking(int(recording.states[f, j])).name)
        writer.writerow(row)
    return buffer.getvalue()


def _meta_items(recording: Recording) -> Iterable[tuple[str, str]]:
    if recording.subject_height_cm is not None:
        yield "subject_height_cm", f"{recording.subject_height_cm:g}"
    if recording.arm is not None:
        yield "arm", recording.arm
    if recording.floor is not None:
        yield "floor", _vector(recording.floor)
    if recording.up is not None:
        yield "up", recording.up if isinstance(recording.up, str) else _vector(recording.up)
    if recording.source:
        yield "source", recording.source
    if recording.excluded_angles:
        yield "excluded_angles", ",".join(recording.excluded_angles)


def _vector(values: tuple[float, ...]) -> str:
    return ",".join(f"{v:.6g}" for v in values)


def write_json(recording: Recording) -> str:
    def number(value: float) -> float | None:
        return round(float(value), 5) if math.isfinite(value) else None

    frames = [
        {
            "time_s": number(recording.times_s[f]),
            "phase": recording.phases[f],
            "object_height_cm": number(recording.object_heights_cm[f]),
            "joints": [
                [*(number(v) for v in recording.positions[f, j]), Tracking(int(s)).name]
                for j, s in enumerate(recording.states[f])
            ],
        }
        for f in range(len(recording))
    ]
    document: dict[str, Any] = {"format": FORMAT, "version": VERSION}
    document["subject_height_cm"] = recording.subject_height_cm
    document["arm"] = recording.arm
    document["floor"] = None if recording.floor is None else list(recording.floor)
    document["up"] = recording.up if recording.up in (None, RELAXED) else list(recording.up)
    document["source"] = recording.source
    document["excluded_angles"] = list(recording.excluded_angles)
    document["frames"] = frames
    return json.dumps(document, separators=(",", ":")) + "\n"
