"""From skeletons to REBA angles: the frames of thesis 3.2.1 and the angles of 3.2.2.

Joint positions come as an array ``(frames, 25, 3)`` in metres, in the order of `Joint`
(Kinect v2's 25 joints, the set the thesis defines its angles on, onto which every source's
reader maps its own joints: `ergonomics.sources`), with a tracking state per joint.
Everything here is vectorised over frames.

Frames (X, Y, Z; right-handed, erratum E7: Y is the normal of the plane through Z and the
left and right joints, X = Y × Z, so X points to the subject's right and Y forward):

* GCF, origin SpineBase: Z from SpineBase to SpineShoulder, the hips (erratum E8: HipRight is
  joint 16) give Y. The trunk twist is measured in its XY plane.
* PCF, the pelvis upright frame, origin SpineBase: Z the floor's normal (up), the hips give
  Y. Decision K1 (docs/errata.md): the thesis measures trunk flexion and side bending
  against the GCF Z axis, which is the trunk vector itself, so both would be 0 by
  construction; they are measured against the vertical here, in the pelvis's sagittal (ZY)
  and frontal (ZX) planes. The vertical is the recording's (`skeleton.vertical`): a floor
  plane's normal, a motion-capture file's up axis, a camera's relaxed frames; without any,
  the camera's +Y, right only for a level camera.
* TCF, origin SpineShoulder: Z from SpineMid to SpineShoulder, the shoulders give Y.
* RSCF / LSCF, origin the shoulder: Z the TCF's, X the upper arm projected on the plane
  orthogonal to Z, Y = Z × X.
* RWCF / LWCF, origin the wrist: X from elbow to wrist, Y in the plane of the wrist, thumb and
  hand tip, orthogonal to X and toward the thumb, Z = X × Y.

Decision K2: with E7's axes, the thesis's "ZX plane" of a flexion is the ZY (sagittal) plane
here and its "ZY plane" of a side bend or abduction the ZX (frontal) plane: each angle is
computed in the anatomical plane the thesis means. Two definitions are completed where the
printed one is degenerate: K3, the *top abduction* (the thesis compares the RSCF X axis with
the upper arm projected on the RSCF XY plane, which is that same axis) is the angle of the
upper arm's horizontal direction out of the sagittal plane; K4, the wrist's *midline
bending* is the angle of the hand out of its flexion plane, which stays exact when flexion
and deviation combine. K5: the shoulder-raise and one-leg thresholds below are ours.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntEnum
from typing import Final, Literal

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

Side = Literal["right", "left"]
SIDES: Final[tuple[Side, Side]] = ("right", "left")


class Joint(IntEnum):
    """The pipeline's joints: Kinect v2's ``JointType``, in that sensor's order."""

    SpineBase = 0
    SpineMid = 1
    Neck = 2
    Head = 3
    ShoulderLeft = 4
    ElbowLeft = 5
    WristLeft = 6
    HandLeft = 7
    ShoulderRight = 8
    ElbowRight = 9
    WristRight = 10
    HandRight = 11
    HipLeft = 12
    KneeLeft = 13
    AnkleLeft = 14
    FootLeft = 15
    HipRight = 16
    KneeRight = 17
    AnkleRight = 18
    FootRight = 19
    SpineShoulder = 20
    HandTipLeft = 21
    ThumbLeft = 22
    HandTipRight = 23
    ThumbRight = 24


JOINT_COUNT: Final = len(Joint)


class Tracking(IntEnum):
    """How a joint was had in a frame (Kinect v2's ``TrackingState``, onto which every reader
    maps its own: a marker's gap, a landmark's visibility)."""

    not_tracked = 0
    inferred = 1
    tracked = 2


@dataclass(frozen=True)
class ArmJoints:
    shoulder: Joint
    elbow: Joint
    wrist: Joint
    hand: Joint
    hand_tip: Joint
    thumb: Joint
    sign: int  # +1 right, -1 left: the direction of "outward" along X


ARMS: Final[Mapping[Side, ArmJoints]] = {
    "right": ArmJoints(
        Joint.ShoulderRight,
        Joint.ElbowRight,
        Joint.WristRight,
        Joint.HandRight,
        Joint.HandTipRight,
        Joint.ThumbRight,
        +1,
    ),
    "left": ArmJoints(
        Joint.ShoulderLeft,
        Joint.ElbowLeft,
        Joint.WristLeft,
        Joint.HandLeft,
        Joint.HandTipLeft,
        Joint.ThumbLeft,
        -1,
    ),
}

#: Thresholds of thesis Table 3.1 for the movements REBA leaves undefined (degrees). The
#: twist and side-bend ones are applied by the REBA scorer (`reba.NECK_TWIST_DEG` ...).
FRONT_ABDUCTION_DEG: Final = 10.0
TOP_ABDUCTION_DEG: Final = 15.0
RADIAL_DEVIATION_DEG: Final = 10.1
ULNAR_DEVIATION_DEG: Final = -5.1

#: Not in Table 3.1: the shoulder counts as raised when the line from SpineShoulder to the
#: shoulder has risen by more than this against the relaxed reference (our choice).
SHOULDER_RAISE_DEG: Final = 10.0

#: The weight is on one leg when one ankle is this much higher than the other (metres).
ONE_LEG_ANKLE_RISE_M: Final = 0.10

#: The vertical when a recording carries no floor plane: the camera's +Y axis.
CAMERA_UP: Final = np.array([0.0, 1.0, 0.0])


def _unit(v: FloatArray) -> FloatArray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 1e-9, v / norm, np.nan)


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.asarray(np.einsum("...i,...i->...", a, b), dtype=np.float64)


def _deg(radians: FloatArray) -> FloatArray:
    return np.degrees(radians)


@dataclass(frozen=True)
class BodyFrame:
    """One coordinate frame per skeleton frame: origin and unit axes, each ``(n, 3)``."""

    origin: FloatArray
    x: FloatArray
    y: FloatArray
    z: FloatArray

    @classmethod
    def from_z_and_line(cls, origin: FloatArray, z: FloatArray, line: FloatArray) -> BodyFrame:
        """Z given; Y the normal of the plane through Z and ``line`` (left to right joint),
        so Y points forward; X = Y × Z points to the right (erratum E7)."""
        z = _unit(z)
        y = _unit(np.cross(z, line))
        return cls(origin, np.cross(y, z), y, z)

    def coords(self, v: FloatArray) -> FloatArray:
        """A vector's components along X, Y, Z, ``(n, 3)``."""
        return np.stack([_dot(v, self.x), _dot(v, self.y), _dot(v, self.z)], axis=-1)

    @property
    def axes(self) -> FloatArray:
        """The rotation matrices, columns X, Y, Z: ``(n, 3, 3)``."""
        return np.stack([self.x, self.y, self.z], axis=-1)


@dataclass(frozen=True)
class Frames:
    """The frames of thesis 3.2.1 (and the PCF) for every skeleton frame."""

    gcf: BodyFrame
    pcf: BodyFrame
    tcf: BodyFrame
    shoulder: Mapping[Side, BodyFrame]  # RSCF, LSCF
    wrist: Mapping[Side, BodyFrame]  # RWCF, LWCF


def up_vector(floor: tuple[float, float, float, float] | None) -> FloatArray:
    """The vertical in camera space: the floor plane's normal, or the camera's +Y."""
    if floor is None:
        return CAMERA_UP
    normal = np.asarray(floor[:3], dtype=np.float64)
    return normal / np.linalg.norm(normal)


def body_frames(positions: FloatArray, up: FloatArray = CAMERA_UP) -> Frames:
    """Every frame of 3.2.1 from joint positions ``(n, 25, 3)``."""
    p = positions
    hips = p[:, Joint.HipRight] - p[:, Joint.HipLeft]
    gcf = BodyFrame.from_z_and_line(
        p[:, Joint.SpineBase], p[:, Joint.SpineShoulder] - p[:, Joint.SpineBase], hips
    )
    vertical = np.broadcast_to(up, hips.shape)
    pcf = BodyFrame.from_z_and_line(p[:, Joint.SpineBase], vertical, hips)
    tcf = BodyFrame.from_z_and_line(
        p[:, Joint.SpineShoulder],
        p[:, Joint.SpineShoulder] - p[:, Joint.SpineMid],
        p[:, Joint.ShoulderRight] - p[:, Joint.ShoulderLeft],
    )
    shoulder: dict[Side, BodyFrame] = {}
    wrist: dict[Side, BodyFrame] = {}
    for side, arm in ARMS.items():
        upper = p[:, arm.elbow] - p[:, arm.shoulder]
        x = _unit(upper - _dot(upper, tcf.z)[:, None] * tcf.z)
        shoulder[side] = BodyFrame(p[:, arm.shoulder], x, np.cross(tcf.z, x), tcf.z)
        forearm = _unit(p[:, arm.wrist] - p[:, arm.elbow])
        thumb = p[:, arm.thumb] - p[:, arm.wrist]
        palm_normal = np.cross(thumb, p[:, arm.hand_tip] - p[:, arm.wrist])
        radial = _unit(np.cross(palm_normal, forearm))
        radial = np.where(_dot(radial, thumb)[:, None] < 0, -radial, radial)
        wrist[side] = BodyFrame(p[:, arm.wrist], forearm, radial, np.cross(forearm, radial))
    return Frames(gcf, pcf, tcf, shoulder, wrist)


def _angle_between(a: FloatArray, b: FloatArray) -> FloatArray:
    cos = _dot(_unit(a), _unit(b))
    return _deg(np.arccos(np.clip(cos, -1.0, 1.0)))


_TRUNK: Final = (Joint.SpineBase, Joint.SpineShoulder, Joint.HipLeft, Joint.HipRight)
_TCF: Final = (Joint.SpineMid, Joint.SpineShoulder, Joint.ShoulderLeft, Joint.ShoulderRight)


def angle_joints(side: Side) -> Mapping[str, tuple[Joint, ...]]:
    """The joints each angle is computed from, for a pick with the ``side`` arm."""
    arm = ARMS[side]
    upper = (*_TCF, arm.shoulder, arm.elbow)
    return {
        "trunk_flexion": _TRUNK,
        "trunk_side_bend": _TRUNK,
        "trunk_twist": (*_TRUNK, Joint.ShoulderLeft, Joint.ShoulderRight),
        "neck_flexion": (*_TCF, Joint.Head),
        "neck_twist": (*_TCF, Joint.Head, arm.wrist),
        "knee_flexion_left": (Joint.HipLeft, Joint.KneeLeft, Joint.AnkleLeft),
        "knee_flexion_right": (Joint.HipRight, Joint.KneeRight, Joint.AnkleRight),
        "ankle_rise": (Joint.AnkleLeft, Joint.AnkleRight),
        "upper_arm_flexion": upper,
        "front_abduction": upper,
        "top_abduction": upper,
        "shoulder_elevation": (*_TCF, arm.shoulder),
        "shoulder_raise": (*_TCF, arm.shoulder),
        "lower_arm_flexion": (arm.shoulder, arm.elbow, arm.wrist),
        "wrist_flexion": (arm.elbow, arm.wrist, arm.hand_tip, arm.thumb),
        "wrist_deviation": (arm.elbow, arm.wrist, arm.hand_tip, arm.thumb),
    }


#: Every angle `angles` returns, in its order.
ANGLE_NAMES: Final = tuple(angle_joints("right"))


def angles(
    positions: FloatArray,
    side: Side,
    up: FloatArray = CAMERA_UP,
    relaxed_shoulder_elevation: float = 0.0,
) -> dict[str, FloatArray]:
    """Every angle of thesis 3.2.2 for a pick with the ``side`` arm, in degrees, per frame.

    Signs: flexion positive (forward), side bend and neck twist positive to the right,
    trunk twist positive when the right shoulder comes forward, abductions positive outward,
    wrist flexion positive toward the palm and deviation toward the thumb (radial).
    ``ankle_rise`` is how much higher one ankle is than the other, in metres.
    ``shoulder_raise`` is the shoulder's elevation above ``relaxed_shoulder_elevation``,
    the elevation of the same shoulder in a relaxed standing frame.
    """
    p = positions
    f = body_frames(p, up)
    arm = ARMS[side]
    s = arm.sign

    trunk = f.pcf.coords(p[:, Joint.SpineShoulder] - p[:, Joint.SpineBase])
    shoulders = f.gcf.coords(p[:, Joint.ShoulderRight] - p[:, Joint.ShoulderLeft])
    head = f.tcf.coords(p[:, Joint.Head] - p[:, Joint.SpineShoulder])
    gaze = f.tcf.coords(p[:, arm.wrist] - p[:, Joint.Head])
    upper = f.tcf.coords(p[:, arm.elbow] - p[:, arm.shoulder])
    collar = f.tcf.coords(p[:, arm.shoulder] - p[:, Joint.SpineShoulder])
    tip = f.wrist[side].coords(p[:, arm.hand_tip] - p[:, arm.wrist])

    elevation = _deg(np.arctan2(np.hypot(upper[:, 0], upper[:, 1]), -upper[:, 2]))
    shoulder_elevation = _deg(np.arctan2(collar[:, 2], s * collar[:, 0]))
    ankles = p[:, Joint.AnkleLeft] - p[:, Joint.AnkleRight]
    return {
        "trunk_flexion": _deg(np.arctan2(trunk[:, 1], trunk[:, 2])),
        "trunk_side_bend": _deg(np.arctan2(trunk[:, 0], trunk[:, 2])),
        "trunk_twist": _deg(np.arctan2(shoulders[:, 1], shoulders[:, 0])),
        "neck_flexion": _deg(np.arctan2(head[:, 1], head[:, 2])),
        "neck_twist": _deg(np.arctan2(gaze[:, 0], gaze[:, 1])),
        "knee_flexion_left": _knee(p, Joint.HipLeft, Joint.KneeLeft, Joint.AnkleLeft),
        "knee_flexion_right": _knee(p, Joint.HipRight, Joint.KneeRight, Joint.AnkleRight),
        "ankle_rise": np.abs(_dot(ankles, np.broadcast_to(up, ankles.shape))),
        "upper_arm_flexion": np.where(upper[:, 1] < 0, -elevation, elevation),
        "front_abduction": _deg(np.arctan2(s * upper[:, 0], -upper[:, 2])),
        "top_abduction": _deg(np.arctan2(s * upper[:, 0], np.abs(upper[:, 1]))),
        "shoulder_elevation": shoulder_elevation,
        "shoulder_raise": shoulder_elevation - relaxed_shoulder_elevation,
        "lower_arm_flexion": 180.0
        - _angle_between(p[:, arm.shoulder] - p[:, arm.elbow], p[:, arm.wrist] - p[:, arm.elbow]),
        "wrist_flexion": _deg(np.arctan2(-s * tip[:, 2], tip[:, 0])),
        "wrist_deviation": _deg(np.arctan2(tip[:, 1], np.hypot(tip[:, 0], tip[:, 2]))),
    }


def _knee(p: FloatArray, hip: Joint, knee: Joint, ankle: Joint) -> FloatArray:
    return 180.0 - _angle_between(p[:, hip] - p[:, knee], p[:, ankle] - p[:, knee])


def posture_fields(measured: Mapping[str, FloatArray]) -> dict[str, npt.NDArray[np.generic]]:
    """The REBA posture fields of the measured angles, Table 3.1's thresholds applied.

    Not measured (the thesis leaves them out for the Kinect's accuracy, or they cannot be
    seen): neck side bending, upper arm rotation, wrist twist, arm support, sitting.
    """
    m = measured
    return {
        "neck_flexion": m["neck_flexion"],
        "neck_twist": m["neck_twist"],
        "trunk_flexion": m["trunk_flexion"],
        "trunk_twist": m["trunk_twist"],
        "trunk_side_bend": m["trunk_side_bend"],
        "legs_bilateral": m["ankle_rise"] <= ONE_LEG_ANKLE_RISE_M,
        "knee_flexion": np.maximum(m["knee_flexion_left"], m["knee_flexion_right"]),
        "upper_arm_flexion": m["upper_arm_flexion"],
        "arm_abducted": (m["front_abduction"] > FRONT_ABDUCTION_DEG)
        & (m["top_abduction"] > TOP_ABDUCTION_DEG),
        "shoulder_raised": m["shoulder_raise"] > SHOULDER_RAISE_DEG,
        "lower_arm_flexion": m["lower_arm_flexion"],
        "wrist_flexion": m["wrist_flexion"],
        "wrist_deviated_or_twisted": (m["wrist_deviation"] > RADIAL_DEVIATION_DEG)
        | (m["wrist_deviation"] < ULNAR_DEVIATION_DEG),
    }
