"""The picking phases of a recording: from a marks file, or from the picking hand's stops.

A marks file is CSV with the header ``start_s,end_s,phase,object_height_cm`` and a row per
span of frames (times inclusive): ``relaxed`` (standing relaxed, arms down) or ``pick``
(the hand at an object of that height, cm). Frames in no span have no phase.

Without one, the phases are detected under the protocol of the thesis's experiment: the
worker stands relaxed, arms down, before the first pick; then takes each object from the
shelf and puts it in the box, the hand stopping briefly at each. The hand is still when it
moves slower than `STILL_SPEED_M_S` for at least `MIN_STOP_S`; a stop from the start of the
recording is the relaxed stance, the stops after it alternate shelf (a pick) and box. The
object's height is the hand's (the Hand joint, the grip) above the lower foot joint of the
same frame (the foot stays on the floor; a camera's landmarks are centred on the hips), so
it reads the foot joint's height (1-3 cm) low; it is rounded to ``step_cm``. The hand's
speed is the source's: for a camera, relative to the hips.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from itertools import pairwise
from typing import Final

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import ARMS, Joint, Side, Tracking
from cokitting.ergonomics.recording import PHASES, RELAXED, Recording, RecordingError

FloatArray = npt.NDArray[np.float64]

HEADER: Final = ("start_s", "end_s", "phase", "object_height_cm")
#: The hand is still below this speed (m/s), averaged over `SPEED_WINDOW_S`.
STILL_SPEED_M_S: Final = 0.12
SPEED_WINDOW_S: Final = 0.2
#: A stop lasts at least this long (s).
MIN_STOP_S: Final = 0.25
#: The relaxed stance is a stop that begins within this of the recording's start (s).
RELAXED_START_S: Final = 0.5


@dataclass(frozen=True)
class Mark:
    """A span of frames, times inclusive: ``relaxed``, or ``pick`` at an object height."""

    start_s: float
    end_s: float
    phase: str
    object_height_cm: float = math.nan


def read_marks(text: str, source: str = "marks") -> list[Mark]:
    rows = [r for r in csv.reader(text.splitlines()) if any(c.strip() for c in r)]
    if not rows or tuple(c.strip() for c in rows[0]) != HEADER:
        raise RecordingError(f"{source} line 1: the header must be {','.join(HEADER)}")
    marks = []
    for k, row in enumerate(rows[1:], start=2):
        where = f"{source} line {k}"
        if len(row) != len(HEADER):
            raise RecordingError(f"{where}: {len(row)} values for {len(HEADER)} columns")
        start, end, phase, height = (c.strip() for c in row)
        try:
            mark = Mark(float(start), float(end), phase, float(height) if height else math.nan)
        except ValueError:
            raise RecordingError(
                f"{where}: start_s, end_s and object_height_cm are numbers"
            ) from None
        if phase not in PHASES or not phase:
            raise RecordingError(f"{where}: phase {phase!r} is neither relaxed nor pick")
        if not mark.start_s <= mark.end_s:
            raise RecordingError(f"{where}: the span ends before it starts")
        if phase == "pick" and not mark.object_height_cm >= 0:
            raise RecordingError(f"{where}: a pick needs object_height_cm")
        marks.append(mark)
    ordered = sorted(marks, key=lambda m: m.start_s)
    for before, after in pairwise(ordered):
        if after.start_s <= before.end_s:
            raise RecordingError(
                f"{source}: the spans at {before.start_s:g} s and {after.start_s:g} s overlap"
            )
    return marks


def write_marks(marks: Sequence[Mark]) -> str:
    lines = [",".join(HEADER)]
    for m in marks:
        height = "" if math.isnan(m.object_height_cm) else f"{m.object_height_cm:g}"
        lines.append(f"{m.start_s:.6f},{m.end_s:.6f},{m.phase},{height}")
    return "\n".join(lines) + "\n"


def marks_of(times_s: FloatArray, phases: Sequence[str], heights_cm: FloatArray) -> list[Mark]:
    """The marks of a recording's phases: one span per run of frames of one phase and
    object height."""
    marks: list[Mark] = []
    for k, phase in enumerate(phases):
        same = (
            k > 0
            and phases[k - 1] == phase
            and (phase != "pick" or heights_cm[k - 1] == heights_cm[k])
        )
        if not phase:
            continue
        if same:
            marks[-1] = replace(marks[-1], end_s=float(times_s[k]))
        else:
            marks.append(Mark(float(times_s[k]), float(times_s[k]), phase, float(heights_cm[k])))
    return marks


def apply_marks(recording: Recording, marks: Sequence[Mark]) -> Recording:
    """The recording with its phases and object heights those of the marks."""
    phases = [""] * len(recording)
    heights = np.full(len(recording), np.nan)
    times = recording.times_s
    for mark in marks:
        inside = (times >= mark.start_s - 1e-6) & (times <= mark.end_s + 1e-6)
        for k in np.flatnonzero(inside):
            phases[k] = mark.phase
        heights[inside] = mark.object_height_cm
    return replace(recording, phases=tuple(phases), object_heights_cm=heights)


def _stops(times: FloatArray, hand: FloatArray) -> list[tuple[int, int]]:
    """Runs of frames (first, last) in which the hand is still."""
    speed = (
        np.linalg.norm(np.gradient(hand, times, axis=0), axis=1) if len(times) > 1 else np.zeros(1)
    )
    window = np.searchsorted(times, times - SPEED_WINDOW_S, side="left")
    filled = np.where(np.isfinite(speed), speed, np.inf)
    total = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(filled), filled, 0.0))])
    lost = np.concatenate([[0], np.cumsum(~np.isfinite(filled))])
    end = np.arange(len(times)) + 1
    mean = (total[end] - total[window]) / (end - window)
    still = (mean < STILL_SPEED_M_S) & (lost[end] - lost[window] == 0)
    runs, start = [], None
    for k, quiet in enumerate([*still, False]):
        if quiet and start is None:
            start = k
        elif not quiet and start is not None:
            if times[k - 1] - times[start] >= MIN_STOP_S:
                runs.append((start, k - 1))
            start = None
    return runs


def detect_marks(recording: Recording, side: Side, step_cm: float = 1.0) -> list[Mark]:
    """The relaxed stance and the picks of a recording, from the ``side`` hand's stops.
    Raises RecordingError when the recording does not start with the relaxed stance or
    has no pick."""
    from cokitting.ergonomics.skeleton import vertical  # noqa: PLC0415 (skeleton reads recordings)

    arm = ARMS[side]
    usable = recording.states != Tracking.not_tracked
    hand = np.where(usable[:, arm.hand, None], recording.positions[:, arm.hand], np.nan)
    times = recording.times_s
    stops = _stops(times, hand)
    if not stops or times[stops[0][0]] - times[0] > RELAXED_START_S:
        raise RecordingError(
            "marks: the recording does not start with the worker standing still (the relaxed "
            "stance): give a marks file"
        )
    relaxed = Mark(float(times[stops[0][0]]), float(times[stops[0][1]]), RELAXED)
    marked = apply_marks(recording, [relaxed])
    up, _ = vertical(marked, marked.positions, usable)
    feet = np.where(
        usable[:, [Joint.FootLeft, Joint.FootRight]],
        marked.positions[:, [Joint.FootLeft, Joint.FootRight]] @ up,
        np.nan,
    )
    above = hand @ up - np.nanmin(feet, axis=1)  # per frame: a camera centres on the hips
    marks = [relaxed]
    for start, stop in stops[1::2]:
        height = 100 * float(np.nanmedian(above[start : stop + 1]))
        rounded = step_cm * math.floor(max(0.0, height) / step_cm + 0.5)
        marks.append(Mark(float(times[start]), float(times[stop]), "pick", rounded))
    if len(marks) == 1:
        raise RecordingError("marks: the hand never stops after the relaxed stance: no pick found")
    return marks
