"""The kinematic human model and its reach strategy."""

from __future__ import annotations

import numpy as np
import pytest

from cokitting.ergonomics.angles import Joint
from cokitting.ergonomics.humanmodel import Body, Pose, pose
from cokitting.ergonomics.reach import max_reach_m, pick_recording, reach
from cokitting.ergonomics.skeleton import analyse


def test_segment_lengths_follow_stature() -> None:
    body = Body(1.80)
    standing = pose(body, Pose())
    assert standing[Joint.ShoulderRight][2] == pytest.approx(0.818 * 1.80, abs=1e-9)
    assert standing[Joint.Head][2] == pytest.approx(0.935 * 1.80, abs=1e-9)
    assert standing[Joint.KneeLeft][2] == pytest.approx(0.285 * 1.80, abs=1e-9)
    width = standing[Joint.ShoulderRight] - standing[Joint.ShoulderLeft]
    assert np.linalg.norm(width) == pytest.approx(0.259 * 1.80)
    arm = standing[Joint.WristRight] - standing[Joint.ShoulderRight]
    assert np.linalg.norm(arm) == pytest.approx((0.186 + 0.146) * 1.80, rel=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("stature", [1.60, 1.75, 1.90])
def test_the_hand_reaches_the_object(stature: float) -> None:
    body = Body(stature)
    for share in (0.05, 0.3, 0.55, 0.8, 1.0, 1.1):
        posture = reach(body, share * stature)
        assert posture is not None
        assert posture.joints[Joint.HandRight][2] == pytest.approx(share * stature, abs=0.01)
    assert reach(body, 1.4 * stature) is None
    assert 1.08 < max_reach_m(body) / stature < 1.20


@pytest.mark.slow
def test_low_objects_bend_trunk_and_knees_high_ones_raise_the_arm() -> None:
    body = Body(1.75)
    floor = reach(body, 0.10)
    waist = reach(body, 1.05)
    top = reach(body, 1.95)
    assert floor is not None and waist is not None and top is not None
    assert floor.pose.trunk_flexion > 60 and floor.pose.knee_flexion_right > 60
    assert waist.pose.trunk_flexion < 10 and waist.pose.knee_flexion_right == 0
    shoulder, elbow = top.joints[Joint.ShoulderRight], top.joints[Joint.ElbowRight]
    assert elbow[2] > shoulder[2]  # the arm above the horizontal
    highest = reach(body, max_reach_m(body))
    assert highest is not None
    assert highest.pose.heel_rise > 0 and highest.pose.trunk_side_bend < 0  # away from the arm


@pytest.mark.slow
def test_three_zones_effort_comfort_effort() -> None:
    heights = list(range(10, 200, 10))
    analysis = analyse(pick_recording(175, heights))
    c0 = dict(zip(heights, analysis.scores["table_c"][1:], strict=True))
    assert min(c0[h] for h in (10, 20, 30)) >= 9
    assert max(c0[h] for h in (100, 110, 120)) <= 5
    assert c0[190] >= 8


@pytest.mark.slow
def test_postures_scale_with_stature_and_mirror_between_arms() -> None:
    relative = [0.1, 0.4, 0.6, 0.9, 1.05]
    short = analyse(pick_recording(155, [155 * r for r in relative]))
    tall = analyse(pick_recording(195, [195 * r for r in relative]))
    left = analyse(pick_recording(155, [155 * r for r in relative], side="left"))
    picks = slice(1, None)  # after the relaxed frame
    for name in ("table_a", "score_b"):
        np.testing.assert_array_equal(short.scores[name][picks], tall.scores[name][picks])
        np.testing.assert_array_equal(short.scores[name][picks], left.scores[name][picks])
    for name, values in short.angles.items():
        np.testing.assert_allclose(values[picks], tall.angles[name][picks], atol=1e-6)


def test_recordings_are_seeded() -> None:
    a = pick_recording(170, [50, 150], noise_m=0.003, seed=3)
    b = pick_recording(170, [50, 150], noise_m=0.003, seed=3)
    c = pick_recording(170, [50, 150], noise_m=0.003, seed=4)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)
