"""The Kinect pipeline: frames of 3.2.1 and a round trip of the angles of 3.2.2."""

from __future__ import annotations

import numpy as np
import pytest

from cokitting.ergonomics.angles import Joint, Side, angles, body_frames, up_vector
from cokitting.ergonomics.humanmodel import Arm, Body, Camera, Pose, pose

SIDES: tuple[Side, Side] = ("right", "left")

# Postures with known joint angles: standing, stooping and twisting, squatting with the
# arm forward, reaching overhead, and a one-sided asymmetric pick.
POSTURES = {
    "standing": (
        Pose(trunk_flexion=3.0, neck_flexion=10.0),
        Arm(flexion=25.0, abduction=10.0, elbow_flexion=70.0, wrist_flexion=5.0),
    ),
    "stoop": (
        Pose(trunk_flexion=65.0, trunk_twist=15.0, neck_flexion=-20.0),
        Arm(flexion=80.0, abduction=30.0, elbow_flexion=20.0, wrist_flexion=-35.0),
    ),
    "squat": (
        Pose(
            trunk_flexion=40.0,
            trunk_side_bend=-8.0,
            knee_flexion_left=95.0,
            knee_flexion_right=100.0,
        ),
        Arm(flexion=55.0, abduction=5.0, elbow_flexion=35.0, pronation=60.0, wrist_deviation=12.0),
    ),
    "overhead": (
        Pose(trunk_flexion=-12.0, trunk_side_bend=10.0, neck_flexion=-35.0, heel_rise=0.06),
        Arm(
            flexion=150.0,
            abduction=40.0,
            shoulder_elevation=18.0,
            elbow_flexion=15.0,
            wrist_flexion=40.0,
            wrist_deviation=-8.0,
        ),
    ),
    "behind": (
        Pose(trunk_twist=-25.0, trunk_side_bend=12.0, knee_flexion_right=35.0),
        Arm(flexion=-40.0, abduction=20.0, elbow_flexion=110.0, forearm_plane=60.0),
    ),
}

BODY = Body(1.78)
CAMERA = Camera()


def measure(pose_angles: Pose, side: Side, noise: float = 0.0, frames: int = 1) -> dict[str, float]:
    world = pose(BODY, pose_angles)
    rng = np.random.default_rng(7)
    positions = CAMERA.to_camera(world)[None] + rng.normal(0, noise, (frames, 25, 3))
    measured = angles(positions, side, up_vector(CAMERA.floor_plane()))
    return {name: float(np.median(value)) for name, value in measured.items()}


def expected(pose_angles: Pose, arm: Arm) -> dict[str, float]:
    e, a = np.radians(abs(arm.flexion)), np.radians(arm.abduction)
    front = np.degrees(np.arctan2(np.sin(e) * np.sin(a), np.cos(e)))
    return {
        "trunk_flexion": pose_angles.trunk_flexion,
        "trunk_side_bend": pose_angles.trunk_side_bend,
        "trunk_twist": pose_angles.trunk_twist,
        "neck_flexion": pose_angles.neck_flexion,
        "knee_flexion_left": pose_angles.knee_flexion_left,
        "knee_flexion_right": pose_angles.knee_flexion_right,
        "upper_arm_flexion": arm.flexion,
        "top_abduction": arm.abduction,
        "front_abduction": float(front),
        "shoulder_raise": arm.shoulder_elevation,
        "lower_arm_flexion": arm.elbow_flexion,
        "wrist_flexion": arm.wrist_flexion,
        "wrist_deviation": arm.wrist_deviation,
    }


def posed(name: str, side: Side) -> tuple[Pose, Arm]:
    body_pose, arm = POSTURES[name]
    other: Side = "left" if side == "right" else "right"
    return Pose(**{**body_pose.__dict__, "arms": {side: arm, other: Arm()}}), arm


@pytest.mark.parametrize("side", SIDES)
@pytest.mark.parametrize("name", sorted(POSTURES))
def test_a_posed_skeleton_gives_its_angles_back(name: str, side: Side) -> None:
    pose_angles, arm = posed(name, side)
    measured = measure(pose_angles, side)
    for angle, value in expected(pose_angles, arm).items():
        assert measured[angle] == pytest.approx(value, abs=2.0), angle


@pytest.mark.parametrize("side", SIDES)
def test_with_sensor_noise_the_median_of_a_second_is_within_two_degrees(side: Side) -> None:
    pose_angles, arm = posed("stoop", side)
    measured = measure(pose_angles, side, noise=0.004, frames=30)
    for angle, value in expected(pose_angles, arm).items():
        if not angle.startswith("wrist"):  # a 4 mm jitter on a 8 cm hand is beyond 2°
            assert measured[angle] == pytest.approx(value, abs=2.0), angle


def test_the_neck_twist_follows_the_engaged_wrist() -> None:
    pose_angles, _ = posed("standing", "right")
    world = pose(BODY, pose_angles)
    positions = CAMERA.to_camera(world)[None]
    up = up_vector(CAMERA.floor_plane())
    frames = body_frames(positions, up)
    for side in SIDES:
        wrist = Joint.WristRight if side == "right" else Joint.WristLeft
        gaze = frames.tcf.coords(positions[:, wrist] - positions[:, Joint.Head])[0]
        twist = np.degrees(np.arctan2(gaze[0], gaze[1]))
        assert angles(positions, side, up)["neck_twist"][0] == pytest.approx(twist)
    right = angles(positions, "right", up)["neck_twist"][0]
    left = angles(positions, "left", up)["neck_twist"][0]
    assert right > 0 > left  # toward the picking hand's side


def test_frames_are_right_handed_with_y_forward_and_x_to_the_right() -> None:
    arm = Arm(flexion=30.0, elbow_flexion=40.0)
    world = pose(BODY, Pose(arms={"right": arm, "left": arm}))
    positions = CAMERA.to_camera(world)[None]
    frames = body_frames(positions, up_vector(CAMERA.floor_plane()))
    forward = CAMERA.to_camera(np.array([0.0, 1.0, 0.0])) - CAMERA.to_camera(np.zeros(3))
    right = CAMERA.to_camera(np.array([1.0, 0.0, 0.0])) - CAMERA.to_camera(np.zeros(3))
    for frame in (frames.gcf, frames.pcf, frames.tcf):
        assert np.linalg.det(frame.axes[0]) == pytest.approx(1.0)
        assert np.dot(frame.y[0], forward) == pytest.approx(1.0, abs=1e-6)
        assert np.dot(frame.x[0], right) == pytest.approx(1.0, abs=1e-6)
    for side in SIDES:
        assert np.linalg.det(frames.shoulder[side].axes[0]) == pytest.approx(1.0)
        assert np.linalg.det(frames.wrist[side].axes[0]) == pytest.approx(1.0)


def test_without_a_floor_plane_the_camera_y_axis_is_up() -> None:
    level = Camera(position=(0.0, 3.0, 1.0), target=(0.0, 0.0, 1.0))
    assert level.floor_plane()[:3] == pytest.approx((0.0, 1.0, 0.0))
    np.testing.assert_allclose(up_vector(None), [0.0, 1.0, 0.0])


def test_trunk_flexion_and_side_bend_are_measured_against_the_floor_normal() -> None:
    """Decision K1 of docs/errata.md: 3.2.2 as printed takes both against the GCF Z axis, which
    is the trunk vector itself, so they would always be 0; we take them against the
    vertical (the recording's floor plane) in the pelvis's sagittal and frontal planes."""
    pose_angles, _ = posed("squat", "right")  # trunk flexion 40°, side bend -8°
    positions = CAMERA.to_camera(pose(BODY, pose_angles))[None]
    floor_up = up_vector(CAMERA.floor_plane())
    trunk = positions[:, Joint.SpineShoulder] - positions[:, Joint.SpineBase]
    as_printed = body_frames(positions, floor_up).gcf.coords(trunk)[0]
    assert np.degrees(np.arctan2(as_printed[1], as_printed[2])) == pytest.approx(0.0, abs=1e-9)
    assert np.degrees(np.arctan2(as_printed[0], as_printed[2])) == pytest.approx(0.0, abs=1e-9)
    measured = angles(positions, "right", floor_up)
    assert measured["trunk_flexion"][0] == pytest.approx(40.0, abs=0.5)
    assert measured["trunk_side_bend"][0] == pytest.approx(-8.0, abs=0.5)
    # the vertical is the floor's normal, not the camera's +Y: this camera is tilted down
    level = angles(positions, "right", up_vector(None))
    assert abs(level["trunk_flexion"][0] - 40.0) > 5.0
