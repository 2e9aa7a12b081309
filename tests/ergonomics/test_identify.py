"""Identification reproduces the A' and B that synthetic recordings were made from."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cokitting.ergonomics.angles import JOINT_COUNT, Joint, Tracking, angles, up_vector
from cokitting.ergonomics.function import TabulatedFunction
from cokitting.ergonomics.humanmodel import Arm, Body, Camera, Pose, pose
from cokitting.ergonomics.identify import identify, pick_segments
from cokitting.ergonomics.reba import Posture, score
from cokitting.ergonomics.recording import Recording

CAMERA = Camera()

# Per mark (object height, cm): a whole-body posture, away from every REBA boundary.
MARKS: dict[float, tuple[Pose, Arm]] = {
    35.0: (
        Pose(
            trunk_flexion=75,
            trunk_twist=12,
            neck_flexion=-25,
            knee_flexion_left=80,
            knee_flexion_right=85,
        ),
        Arm(flexion=70, abduction=30, elbow_flexion=25, wrist_flexion=-30),
    ),
    70.0: (
        Pose(trunk_flexion=45, neck_flexion=-10),
        Arm(flexion=60, abduction=5, elbow_flexion=30, wrist_flexion=-25),
    ),
    105.0: (
        Pose(trunk_flexion=8, neck_flexion=30),
        Arm(flexion=30, abduction=5, elbow_flexion=80, wrist_flexion=5),
    ),
    140.0: (
        Pose(trunk_flexion=8, neck_flexion=10),
        Arm(flexion=60, abduction=5, elbow_flexion=80, wrist_flexion=30, wrist_deviation=20),
    ),
    190.0: (
        Pose(trunk_flexion=-10, trunk_side_bend=-15, neck_flexion=-30, heel_rise=0.05),
        Arm(flexion=140, abduction=35, shoulder_elevation=20, elbow_flexion=25, wrist_flexion=40),
    ),
}


def known_scores(stature_cm: float, height: float) -> tuple[int, int]:
    """A' and B of the generating posture, from its known angles (the neck twist, which
    the pipeline derives from where the hand is, from the noise-free skeleton)."""
    body_pose, arm = MARKS[height]
    skeleton = CAMERA.to_camera(pose(Body(stature_cm / 100), _with_arm(body_pose, arm)))[None]
    neck_twist = float(angles(skeleton, "right", up_vector(CAMERA.floor_plane()))["neck_twist"][0])
    result = score(
        Posture(
            neck_flexion=body_pose.neck_flexion,
            neck_twist=neck_twist,
            trunk_flexion=body_pose.trunk_flexion,
            trunk_twist=body_pose.trunk_twist,
            trunk_side_bend=body_pose.trunk_side_bend,
            knee_flexion=max(body_pose.knee_flexion_left, body_pose.knee_flexion_right),
            upper_arm_flexion=arm.flexion,
            arm_abducted=arm.abduction > 15 and front_abduction(arm) > 10,
            shoulder_raised=arm.shoulder_elevation > 10,
            lower_arm_flexion=arm.elbow_flexion,
            wrist_flexion=arm.wrist_flexion,
            wrist_deviated_or_twisted=arm.wrist_deviation > 10.1 or arm.wrist_deviation < -5.1,
        )
    )
    return result.table_a, result.score_b


def front_abduction(arm: Arm) -> float:
    """The upper arm's angle in the frontal plane, from its elevation and top abduction."""
    e, a = np.radians(abs(arm.flexion)), np.radians(arm.abduction)
    return float(np.degrees(np.arctan2(np.sin(e) * np.sin(a), np.cos(e))))


def _with_arm(body_pose: Pose, arm: Arm) -> Pose:
    return Pose(**{**body_pose.__dict__, "arms": {"right": arm, "left": Arm()}})


def synthetic_recording(stature_cm: float, seed: int, lose_every: int = 7) -> Recording:
    """Per mark 12 jittered frames (2 mm); every ``lose_every``-th frame loses a wrist."""
    rng = np.random.default_rng(seed)
    body = Body(stature_cm / 100)
    frames = [pose(body, Pose())]
    phases, heights = ["relaxed"], [np.nan]
    for height, (body_pose, arm) in MARKS.items():
        for _ in range(12):
            frames.append(pose(body, _with_arm(body_pose, arm)))
            phases.append("pick")
            heights.append(height)
        frames.append(pose(body, Pose()))  # walking back between marks
        phases.append("")
        heights.append(np.nan)
    world = np.array(frames) + rng.normal(0, 0.002, (len(frames), JOINT_COUNT, 3))
    states = np.full((len(frames), JOINT_COUNT), int(Tracking.tracked), dtype=np.int64)
    states[1::lose_every, Joint.WristRight] = Tracking.not_tracked
    return Recording(
        np.arange(len(frames)) / 30,
        CAMERA.to_camera(world),
        states,
        tuple(phases),
        np.array(heights),
        stature_cm,
        "right",
        CAMERA.floor_plane(),
    )


def test_identification_reproduces_the_generating_scores() -> None:
    recordings = [
        ("a.csv", synthetic_recording(170, seed=1)),
        ("b.csv", synthetic_recording(170, seed=2)),
        ("c.csv", synthetic_recording(185, seed=3)),
    ]
    function, reports = identify(recordings, "synthetic")
    assert [s.worker_height_cm for s in function.subjects] == [170, 185]
    for subject in function.subjects:
        assert subject.arm == "right"
        got = {m.object_height_cm: (m.a, m.b) for m in subject.marks}
        want = {h: known_scores(subject.worker_height_cm, h) for h in MARKS}
        assert got == want
        assert len({b for _, b in want.values()}) > 2  # the marks differ: a real test
    first = reports[0]
    assert first.sources == ["a.csv", "b.csv"]
    assert first.missing[Joint.WristRight] > 0  # lost frames are counted...
    assert first.scored < first.frames  # ...and not scored
    assert all(m.scored < m.frames for m in first.marks.values() if m.frames > 12)
    # The fill below the lowest mark and the interpolation between subjects.
    f = TabulatedFunction(function)
    assert f.scores(170, 10) == f.scores(170, 35)
    assert f.reach_cm(170) == 190


def test_marks_without_a_scored_frame_are_left_out_and_reported() -> None:
    recording = synthetic_recording(175, seed=4, lose_every=1)  # every wrist lost
    with pytest.raises(ValueError, match="no pick frame"):
        identify([("lost.csv", recording)], "lost")


def test_pick_segments_split_on_height_and_phase() -> None:
    recording = synthetic_recording(175, seed=5)
    segments = pick_segments(recording)
    assert [s.object_height_cm for s in segments] == list(MARKS)
    assert all(s.stop - s.start == 12 for s in segments)


def test_identification_needs_the_subjects_height() -> None:
    recording = replace(synthetic_recording(175, seed=6), subject_height_cm=None)
    with pytest.raises(ValueError, match="subject_height_cm"):
        identify([("x.csv", recording)], "x")
