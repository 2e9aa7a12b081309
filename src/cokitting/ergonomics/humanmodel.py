"""A kinematic human model that writes Kinect v2 skeletons: the sensor-free default.

`Body` takes segment lengths from stature by the proportions of Drillis & Contini, as
tabulated by Winter (*Biomechanics and Motor Control of Human Movement*, Fig. 4.1). `pose`
is the forward kinematics: joint angles in, the 25 Kinect joints out, in world coordinates
(metres; x to the subject's right, y forward, z up, origin on the floor between the feet).
`Camera` turns world points into the Kinect's camera space with the matching floor plane.

The angles of `Pose` are those the Kinect pipeline measures (`kinect.angles`), defined the
same way, so that a skeleton posed with known angles gives them back; the reach strategy
that chooses them for an object height lives in `reach.py`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Final

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import ARMS, JOINT_COUNT, Joint, Side

FloatArray = npt.NDArray[np.float64]

UP: Final = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class Body:
    """Segment lengths (metres) of a person of the given stature (Drillis & Contini)."""

    stature_m: float

    def _of(self, fraction: float) -> float:
        return fraction * self.stature_m

    @property
    def ankle_height(self) -> float:
        return self._of(0.039)

    @property
    def shank(self) -> float:
        return self._of(0.285 - 0.039)

    @property
    def thigh(self) -> float:
        return self._of(0.530 - 0.285)

    @property
    def hip_half_width(self) -> float:
        """Hip joint centres, about half of the bitrochanteric width 0.191 H."""
        return self._of(0.052)

    @property
    def trunk(self) -> float:
        """Hip joint line to shoulder line (0.530 H to 0.818 H)."""
        return self._of(0.818 - 0.530)

    @property
    def shoulder_half_width(self) -> float:
        return self._of(0.259 / 2)

    @property
    def head(self) -> float:
        """Shoulder line to the centre of the head (0.818 H to 0.935 H)."""
        return self._of(0.935 - 0.818)

    @property
    def upper_arm(self) -> float:
        return self._of(0.186)

    @property
    def forearm(self) -> float:
        return self._of(0.146)

    @property
    def hand(self) -> float:
        """Wrist to the tip of the middle finger."""
        return self._of(0.108)

    @property
    def palm(self) -> float:
        """Wrist to the centre of the hand, the Kinect's Hand joint and the grip point."""
        return 0.45 * self.hand

    @property
    def thumb(self) -> float:
        return 0.6 * self.hand

    @property
    def foot_forward(self) -> float:
        """Ankle to the Kinect's Foot joint (the ball of the foot), along the ground."""
        return self._of(0.11)

    @property
    def shoulder_height(self) -> float:
        return self.ankle_height + self.shank + self.thigh + self.trunk


#: The angle (degrees) between the thumb's tip and the hand's axis, seen from the wrist.
THUMB_SPREAD_DEG: Final = 35.0


@dataclass(frozen=True)
class Arm:
    """One arm's angles, as `kinect.angles` measures them (degrees)."""

    flexion: float = 0.0  # elevation from hanging, negative behind the frontal plane
    abduction: float = 0.0  # the upper arm out of the sagittal plane (top abduction)
    shoulder_elevation: float = 0.0  # the collar line above the trunk's horizontal
    elbow_flexion: float = 10.0
    forearm_plane: float = 0.0  # the elbow's bending plane, turned about the upper arm
    pronation: float = 0.0  # the thumb turned toward the body, about the forearm
    wrist_flexion: float = 0.0
    wrist_deviation: float = 0.0


@dataclass(frozen=True)
class Pose:
    """The angles of a whole-body posture (degrees; ``heel_rise`` in metres)."""

    trunk_flexion: float = 0.0
    trunk_side_bend: float = 0.0
    trunk_twist: float = 0.0
    neck_flexion: float = 0.0
    knee_flexion_left: float = 0.0
    knee_flexion_right: float = 0.0
    heel_rise: float = 0.0
    arms: Mapping[Side, Arm] = field(default_factory=lambda: {"right": Arm(), "left": Arm()})


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v)


def _perpendicular(v: FloatArray, to: FloatArray) -> FloatArray:
    """The unit component of ``v`` orthogonal to the unit vector ``to``."""
    return _unit(v - np.dot(v, to) * to)


def _rotate(v: FloatArray, axis: FloatArray, degrees: float) -> FloatArray:
    """Rodrigues: ``v`` turned about the unit ``axis`` by ``degrees`` (right hand)."""
    t = math.radians(degrees)
    turned = v * math.cos(t) + np.cross(axis, v) * math.sin(t)
    return np.asarray(turned + axis * np.dot(axis, v) * (1 - math.cos(t)), dtype=np.float64)


@dataclass(frozen=True)
class Trunk:
    """The trunk's frame in the world: the axes the TCF of the pipeline will find."""

    x: FloatArray
    y: FloatArray
    z: FloatArray


def trunk_frame(pose: Pose, hips: FloatArray) -> Trunk:
    """Flexion and side bend tilt the trunk in the pelvis's sagittal and frontal planes
    (angles of the trunk's projections there); the twist turns it about its own axis."""
    py = _unit(np.cross(UP, hips))
    px = np.cross(py, UP)
    f, s = math.radians(pose.trunk_flexion), math.radians(pose.trunk_side_bend)
    z = _unit(
        math.sin(s) * math.cos(f) * px
        + math.sin(f) * math.cos(s) * py
        + math.cos(f) * math.cos(s) * UP
    )
    x = _rotate(_perpendicular(hips, z), z, pose.trunk_twist)
    return Trunk(x, np.cross(z, x), z)


def upper_arm_direction(trunk: Trunk, arm: Arm, sign: int) -> FloatArray:
    e, a = math.radians(abs(arm.flexion)), math.radians(arm.abduction)
    forward = -1.0 if arm.flexion < 0 else 1.0
    return (
        sign * math.sin(e) * math.sin(a) * trunk.x
        + forward * math.sin(e) * math.cos(a) * trunk.y
        - math.cos(e) * trunk.z
    )


def _reference(v: FloatArray, trunk: Trunk) -> FloatArray:
    """A direction orthogonal to ``v`` that varies smoothly: the trunk's forward axis, or
    its up axis when ``v`` is nearly forward."""
    base = trunk.y if abs(np.dot(v, trunk.y)) < 0.95 else trunk.z
    return _perpendicular(base, v)


def arm_points(
    shoulder: FloatArray,
    upper: FloatArray,
    forearm: FloatArray,
    radial: FloatArray,
    *,
    arm: Arm,
    sign: int,
    body: Body,
) -> dict[str, FloatArray]:
    """Elbow, wrist, hand, hand tip and thumb from the directions of the upper arm and the
    forearm, the forearm's radial (thumb) side and the wrist's angles."""
    elbow = shoulder + body.upper_arm * upper
    wrist = elbow + body.forearm * forearm
    palm = -sign * np.cross(forearm, radial)
    phi, psi = math.radians(arm.wrist_flexion), math.radians(arm.wrist_deviation)
    bent = math.cos(phi) * forearm + math.sin(phi) * palm
    hand = math.cos(psi) * bent + math.sin(psi) * radial
    hand_radial = -math.sin(psi) * bent + math.cos(psi) * radial
    spread = math.radians(THUMB_SPREAD_DEG)
    thumb = math.cos(spread) * hand + math.sin(spread) * hand_radial
    return {
        "elbow": elbow,
        "wrist": wrist,
        "hand": wrist + body.palm * hand,
        "hand_tip": wrist + body.hand * hand,
        "thumb": wrist + body.thumb * thumb,
    }


def pose(body: Body, angles: Pose) -> FloatArray:
    """The 25 Kinect joints ``(25, 3)`` of ``body`` in the posture ``angles``."""
    joints = np.zeros((JOINT_COUNT, 3))
    hips = legs(body, angles, joints)
    trunk = trunk_frame(angles, hips)
    upper_body(body, angles, trunk, joints)
    for side, arm in angles.arms.items():
        sign = ARMS[side].sign
        upper = upper_arm_direction(trunk, arm, sign)
        bend = _rotate(_reference(upper, trunk), upper, arm.forearm_plane)
        c = math.radians(arm.elbow_flexion)
        forearm = math.cos(c) * upper + math.sin(c) * bend
        radial = _rotate(_reference(forearm, trunk), forearm, -sign * arm.pronation)
        place_arm(
            joints,
            side,
            arm_points(
                joints[ARMS[side].shoulder], upper, forearm, radial, arm=arm, sign=sign, body=body
            ),
        )
    return joints


def t_pose(body: Body) -> FloatArray:
    """The rest pose of motion-capture skeletons: standing, arms straight out to the sides,
    palms down, thumbs forward."""
    out = Arm(flexion=90.0, abduction=90.0, elbow_flexion=0.0)
    return pose(body, Pose(arms={"right": out, "left": out}))


_LEG_JOINTS: Final = {
    "left": (Joint.HipLeft, Joint.KneeLeft, Joint.AnkleLeft, Joint.FootLeft),
    "right": (Joint.HipRight, Joint.KneeRight, Joint.AnkleRight, Joint.FootRight),
}


def legs(body: Body, angles: Pose, joints: FloatArray) -> FloatArray:
    """Feet flat on the floor (or on their toes by ``heel_rise``); each knee bends by moving
    forward half its flexion while the thigh leans back the other half. Returns the hip line."""
    knees = {"left": angles.knee_flexion_left, "right": angles.knee_flexion_right}
    for side, knee_flexion in knees.items():
        x = (1 if side == "right" else -1) * body.hip_half_width
        half = math.radians(knee_flexion / 2)
        ankle = np.array([x, 0.0, body.ankle_height + angles.heel_rise])
        knee = ankle + body.shank * np.array([0.0, math.sin(half), math.cos(half)])
        hip = knee + body.thigh * np.array([0.0, -math.sin(half), math.cos(half)])
        foot = np.array([x, body.foot_forward, body.ankle_height * 0.25])
        for joint, point in zip(_LEG_JOINTS[side], (hip, knee, ankle, foot), strict=True):
            joints[joint] = point
    joints[Joint.SpineBase] = (joints[Joint.HipLeft] + joints[Joint.HipRight]) / 2
    hips: FloatArray = joints[Joint.HipRight] - joints[Joint.HipLeft]
    return hips


def upper_body(body: Body, angles: Pose, trunk: Trunk, joints: FloatArray) -> None:
    """Spine, head and shoulders on the trunk frame."""
    base = joints[Joint.SpineBase]
    joints[Joint.SpineMid] = base + 0.5 * body.trunk * trunk.z
    top = base + body.trunk * trunk.z
    joints[Joint.SpineShoulder] = top
    n = math.radians(angles.neck_flexion)
    head = math.cos(n) * trunk.z + math.sin(n) * trunk.y
    joints[Joint.Neck] = top + 0.45 * body.head * head
    joints[Joint.Head] = top + body.head * head
    for side, arm in angles.arms.items():
        e = math.radians(arm.shoulder_elevation)
        collar = math.cos(e) * ARMS[side].sign * trunk.x + math.sin(e) * trunk.z
        joints[ARMS[side].shoulder] = top + body.shoulder_half_width * collar


def place_arm(joints: FloatArray, side: Side, points: Mapping[str, FloatArray]) -> None:
    arm = ARMS[side]
    for name, joint in (
        ("elbow", arm.elbow),
        ("wrist", arm.wrist),
        ("hand", arm.hand),
        ("hand_tip", arm.hand_tip),
        ("thumb", arm.thumb),
    ):
        joints[joint] = points[name]


@dataclass(frozen=True)
class Camera:
    """A Kinect placed in the world, looking at a point: world points to camera space.

    Camera space is the Kinect's: right-handed, +Z out of the sensor, +Y up, +X to the
    sensor's left. The default sits up and to the side, tilted down, as in the thesis's
    set-up ("the Kinect was placed in an elevated position").
    """

    position: tuple[float, float, float] = (0.9, 2.6, 1.9)
    target: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def axes(self) -> FloatArray:
        forward = _unit(np.subtract(self.target, self.position).astype(np.float64))
        up = _perpendicular(UP, forward)
        return np.stack([np.cross(up, forward), up, forward])

    def to_camera(self, points: FloatArray) -> FloatArray:
        """World points ``(..., 3)`` in camera space."""
        moved: FloatArray = (points - np.asarray(self.position)) @ self.axes().T
        return moved

    def floor_plane(self) -> tuple[float, float, float, float]:
        """The Kinect's FloorClipPlane (a, b, c, d): a x + b y + c z + d = 0 on the floor."""
        normal = self.axes() @ UP
        return (float(normal[0]), float(normal[1]), float(normal[2]), float(self.position[2]))
