"""A recording through the pipeline: angles, postures and REBA per frame, with what was missing.

Every angle needs certain joints (`kinect.angle_joints`). A frame is scored only when every
joint the posture needs is usable: tracked, or inferred by the Kinect if inferred joints are
accepted. Otherwise the frame is reported with the joints that were missing; it is never
scored from positions the sensor did not see. A frame whose angles fall outside the body's
range is reported too, and not scored.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Final

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import (
    CAMERA_UP,
    Joint,
    Side,
    Tracking,
    angle_joints,
    angles,
    posture_fields,
    up_vector,
)
from cokitting.ergonomics.reba import (
    PostureArrays,
    RebaArrays,
    RebaResult,
    outside_body_range,
    score_many,
)
from cokitting.ergonomics.recording import RELAXED, Recording

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]

#: The angles a REBA posture is made of (the others are reported, not scored).
POSTURE_ANGLES: Final = (
    "trunk_flexion",
    "trunk_side_bend",
    "trunk_twist",
    "neck_flexion",
    "neck_twist",
    "knee_flexion_left",
    "knee_flexion_right",
    "ankle_rise",
    "upper_arm_flexion",
    "front_abduction",
    "top_abduction",
    "shoulder_raise",
    "lower_arm_flexion",
    "wrist_flexion",
    "wrist_deviation",
)


@dataclass(frozen=True)
class SkeletonAnalysis:
    """Angles of every frame, and REBA of the frames that could be scored."""

    recording: Recording
    side: Side
    angles: Mapping[str, FloatArray]  # per frame; NaN where a joint it needs is missing
    missing: tuple[tuple[Joint, ...], ...]  # per frame: joints the posture needs, not usable
    inferred: tuple[tuple[Joint, ...], ...]  # per frame: inferred joints that were used
    implausible: tuple[tuple[str, ...], ...]  # per frame: posture fields out of the body's range
    rows: IntArray  # the frames that were scored
    scores: RebaArrays  # their REBA, in the order of ``rows``
    postures: PostureArrays  # their postures
    relaxed_reference: str  # where the shoulder raise's reference came from
    vertical: str  # where the vertical came from

    def result(self, frame: int) -> RebaResult | None:
        where = np.flatnonzero(self.rows == frame)
        return self.scores.result(int(where[0])) if len(where) else None

    def problem(self, frame: int) -> str | None:
        """Why a frame was not scored, or None."""
        if self.missing[frame]:
            return "not tracked: " + ", ".join(j.name for j in self.missing[frame])
        if self.implausible[frame]:
            return "outside the body's range: " + ", ".join(self.implausible[frame])
        return None


def analyse(
    recording: Recording,
    side: Side | None = None,
    *,
    accept_inferred: bool = True,
    trunk_upright_tolerance: float = 0.0,
    load_kg: float = 0.0,
    coupling: int = 0,
    smooth_s: float = 0.0,
) -> SkeletonAnalysis:
    """Angles, postures and REBA of every frame of ``recording`` picked with ``side`` (by
    default the recording's arm). ``load_kg`` and ``coupling`` apply to every frame;
    ``smooth_s`` > 0 averages each joint over that trailing window first (`smooth`)."""
    arm = side or recording.arm
    if arm is None:
        raise ValueError("arm: the recording does not say which arm picks; give it")
    usable = recording.states == Tracking.tracked
    if accept_inferred:
        usable |= recording.states == Tracking.inferred
    needs = angle_joints(arm)

    positions = recording.positions
    if smooth_s > 0:
        positions = smooth(positions, recording.times_s, usable, smooth_s)
    up, where_up = vertical(recording, positions, usable)
    relaxed_elevation, reference = _relaxed_reference(positions, recording.phases, arm, usable, up)
    measured = angles(positions, arm, up, relaxed_elevation)
    for name, joints in needs.items():
        measured[name] = np.where(usable[:, list(joints)].all(axis=1), measured[name], np.nan)
    excluded = set(recording.excluded_angles)
    neutral = {name: np.zeros(len(recording)) for name in excluded}
    for name in excluded:
        measured[name] = np.full(len(recording), np.nan)

    scored_angles = [name for name in POSTURE_ANGLES if name not in excluded]
    posture_joints = sorted({j for name in scored_angles for j in needs[name]})
    missing = tuple(
        tuple(Joint(j) for j in posture_joints if not usable[f, j]) for f in range(len(recording))
    )
    inferred_state = recording.states == Tracking.inferred
    inferred = tuple(
        tuple(Joint(j) for j in posture_joints if accept_inferred and inferred_state[f, j])
        for f in range(len(recording))
    )
    fields = posture_fields({**measured, **neutral})
    out_of_range = outside_body_range(fields)
    complete = np.array([not m for m in missing])
    implausible = tuple(
        tuple(name for name, bad in out_of_range.items() if complete[f] and bad[f])
        for f in range(len(recording))
    )
    rows = np.flatnonzero(complete & ~np.array([bool(i) for i in implausible]))
    postures = PostureArrays.build(
        len(rows),
        **{name: np.asarray(value)[rows] for name, value in fields.items()},
        trunk_upright_tolerance=trunk_upright_tolerance,
        load_kg=load_kg,
        coupling=coupling,
    )
    return SkeletonAnalysis(
        recording,
        arm,
        measured,
        missing,
        inferred,
        implausible,
        rows,
        score_many(postures),
        postures,
        reference,
        where_up,
    )


def vertical(
    recording: Recording, positions: FloatArray, usable: BoolArray
) -> tuple[FloatArray, str]:
    """The vertical in the recording's space and where it came from: the floor plane's
    normal, the source's up axis, or the body's axis (mid-ankles to SpineShoulder) standing
    in the ``relaxed`` frames; the camera's +Y when the recording says none of these.
    Raises ValueError when the vertical is to come from relaxed frames and there are none."""
    if recording.floor is not None:
        return up_vector(recording.floor), "the floor plane's normal"
    if isinstance(recording.up, tuple):
        axis = np.asarray(recording.up, dtype=np.float64)
        return axis / np.linalg.norm(axis), "the source's up axis"
    if recording.up == RELAXED:
        body = [Joint.SpineShoulder, Joint.AnkleLeft, Joint.AnkleRight]
        relaxed = np.array([p == "relaxed" for p in recording.phases]) & usable[:, body].all(1)
        if not relaxed.any():
            raise ValueError(
                "up: the vertical is the body's axis in the relaxed frames, and no relaxed "
                "frame has SpineShoulder and both ankles tracked: mark the relaxed frames"
            )
        standing = positions[relaxed]
        axis = standing[:, Joint.SpineShoulder] - standing[
            :, [Joint.AnkleLeft, Joint.AnkleRight]
        ].mean(1)
        axis = np.median(axis / np.linalg.norm(axis, axis=1, keepdims=True), axis=0)
        return axis / np.linalg.norm(
            axis
        ), f"the body's axis in {int(relaxed.sum())} relaxed frame(s)"
    return CAMERA_UP, "the camera's +Y (no floor plane)"


def smooth(
    positions: FloatArray, times_s: FloatArray, usable: BoolArray, window_s: float
) -> FloatArray:
    """Each joint averaged over the frames of the trailing ``window_s`` in which it was
    usable, as the Kinect does with its 300 ms buffer. A joint that is not usable in a frame
    stays unusable there: smoothing never fills in what the sensor lost."""
    start = np.searchsorted(times_s, times_s - window_s, side="left")
    seen = usable[..., None]
    zero = np.zeros((1, *positions.shape[1:]))
    total = np.concatenate([zero, np.cumsum(np.where(seen, positions, 0.0), axis=0)])
    count = np.concatenate([zero[..., :1], np.cumsum(seen, axis=0)])
    end = np.arange(len(times_s)) + 1
    summed, counted = total[end] - total[start], count[end] - count[start]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counted > 0, summed / counted, positions)


def _relaxed_reference(
    positions: FloatArray, phases: tuple[str, ...], side: Side, usable: BoolArray, up: FloatArray
) -> tuple[float, str]:
    """The shoulder's elevation standing relaxed: the median over the ``relaxed`` frames
    where its joints are usable; 0 (the collar line level) when there are none."""
    joints = list(angle_joints(side)["shoulder_elevation"])
    relaxed = np.array([p == "relaxed" for p in phases]) & usable[:, joints].all(axis=1)
    if not relaxed.any():
        return 0.0, "no usable relaxed frame: the shoulder line level (0°) is the reference"
    elevation = angles(positions[relaxed], side, up)["shoulder_elevation"]
    value = float(np.median(elevation))
    return value, f"median of {int(relaxed.sum())} relaxed frame(s): {value:.1f}°"
