"""How the kinematic human reaches an object on the rack, and the recordings it makes.

The worker faces the rack with the object in front of the picking shoulder, and the grip
point (the Kinect's Hand joint) must reach it. The strategy, by the object's height:

* up to the shoulder the worker stands so that the wrist is at a comfortable reach, leaning
  slightly toward the rack with the picking shoulder turned a little forward, and the arm
  reaches with the elbow bent (two-link inverse kinematics, elbow down);
* below what the arm reaches standing, the worker goes down along one path: the trunk flexes
  and turns the picking shoulder forward, and past half way the knees bend as well (stoop,
  then squat); the least depth that lets the arm reach is taken, so low picks end with a
  nearly straight elbow;
* above the shoulder the arm straightens and the worker steps in; beyond what that reaches
  the worker rises on the toes, bends the trunk away from the picking arm and leans back,
  the least that lets the arm reach. The shoulder girdle rises with the raised arm.

The hand keeps its palm down and points into the shelf, the wrist bending once the forearm
is steeper than a comfortable band; the eyes look at the hand and the neck makes up what
the eyes alone cannot. Every constant below is a named anthropometric or behavioural
choice. They were set by hand with the thesis's three zones (Fig. 3.5) as the aim, not
fitted to its marks one by one; ``cokit ergo compare`` measures the result.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Final

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import ARMS, JOINT_COUNT, Joint, Side, Tracking
from cokitting.ergonomics.humanmodel import (
    UP,
    Arm,
    Body,
    Camera,
    Pose,
    arm_points,
    place_arm,
    pose,
    trunk_frame,
)
from cokitting.ergonomics.recording import Recording

FloatArray = npt.NDArray[np.float64]

#: Where the worker stands. Up to the shoulder: so that the wrist is at a comfortable reach,
#: ``COMFORTABLE_REACH`` of the arm's length (shoulder to wrist) from the shoulder, the hand
#: ahead of it. Above the shoulder the arm straightens, up to ``HIGH_REACH`` of its length
#: once the object is ``HIGH_RISE`` of stature above the shoulder, the worker stepping in as
#: needed. The object is never closer to the ankles than ``CLOSEST_DISTANCE`` of stature (the
#: feet and the rack are in the way), or ``CLOSEST_DISTANCE_HIGH`` above the shoulder.
COMFORTABLE_REACH: Final = 0.90
HIGH_REACH: Final = 0.94
HIGH_RISE: Final = 0.15
CLOSEST_DISTANCE: Final = 0.18
CLOSEST_DISTANCE_HIGH: Final = 0.10
#: The farthest the arm is stretched: shoulder to wrist over the arm's length.
ARM_STRETCH: Final = 0.97
#: Leaning toward the rack while picking (degrees of trunk flexion).
STANCE_LEAN_DEG: Final = 5.0
#: The low path: trunk flexion at full depth, the depth at which the knees start to bend,
#: the knee flexion and the trunk twist toward the picking side at full depth.
LOW_TRUNK_DEG: Final = 90.0
LOW_KNEES_FROM: Final = 0.5
LOW_KNEE_DEG: Final = 110.0
LOW_TWIST_DEG: Final = 12.0
#: The trunk turns the picking shoulder toward the object on every pick (degrees).
REACH_TWIST_DEG: Final = 6.0
#: The high path at full lift: on the toes (fraction of stature), trunk side bend away
#: from the picking arm and trunk extension (degrees).
HIGH_HEEL_RISE: Final = 0.035
HIGH_SIDE_BEND_DEG: Final = 14.0
HIGH_EXTENSION_DEG: Final = 10.0
#: The shoulder girdle rises by this many degrees per degree of arm elevation past
#: ``SHRUG_FROM_DEG``, up to ``SHRUG_MAX_DEG``.
SHRUG_FROM_DEG: Final = 60.0
SHRUG_RATE: Final = 0.25
SHRUG_MAX_DEG: Final = 20.0
#: The band (degrees around horizontal) within which the hand follows the forearm; the
#: wrist's range beyond it (flexion, extension).
HAND_BAND_DEG: Final = 20.0
WRIST_RANGE_DEG: Final = (-55.0, 65.0)
#: How far the eyes turn down and up in their orbits before the head follows.
EYES_DOWN_DEG: Final = 25.0
EYES_UP_DEG: Final = 15.0
#: The hand's direction depends on the forearm's, which depends on where the wrist must be:
#: at most this many rounds, until the hand is within the tolerance (share of stature) of
#: the object.
HAND_STEPS: Final = 12
HAND_TOLERANCE: Final = 0.001
#: The low or high path is scanned in ``PATH_SCAN`` steps for the first point that reaches
#: (leaning back too far can lose reach again), then bisected ``PATH_STEPS`` times.
PATH_SCAN: Final = 8
PATH_STEPS: Final = 12
#: How far the elbow leans out of the vertical plane through shoulder and wrist: a little
#: for objects up to the shoulder, more and more above it, up to ``ELBOW_OUT_HIGH`` when
#: the hand goes ``ELBOW_OUT_RISE`` degrees above the shoulder's horizontal.
ELBOW_OUT: Final = 0.1
ELBOW_OUT_HIGH: Final = 1.0
ELBOW_OUT_RISE: Final = 60.0


@dataclass(frozen=True)
class Reach:
    """A posture that reaches an object: the whole-body angles and the 25 joints (world)."""

    object_height_m: float
    pose: Pose
    joints: FloatArray


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v)


def _body_pose(body: Body, side: Side, depth: float, lift: float) -> Pose:
    """The trunk and legs at a point of the low path (``depth``) or the high path (``lift``)."""
    sign = ARMS[side].sign
    knees = LOW_KNEE_DEG * max(0.0, (depth - LOW_KNEES_FROM) / (1 - LOW_KNEES_FROM))
    return Pose(
        trunk_flexion=STANCE_LEAN_DEG
        + (LOW_TRUNK_DEG - STANCE_LEAN_DEG) * depth
        - (HIGH_EXTENSION_DEG + STANCE_LEAN_DEG) * lift,
        trunk_side_bend=-sign * HIGH_SIDE_BEND_DEG * lift,
        trunk_twist=sign * (REACH_TWIST_DEG + LOW_TWIST_DEG * depth),
        knee_flexion_left=knees,
        knee_flexion_right=knees,
        heel_rise=HIGH_HEEL_RISE * body.stature_m * lift,
    )


def _wrist_flexion(forearm: FloatArray) -> float:
    """Palm down, the hand points within the band around horizontal: the wrist flexes
    (toward the palm, down) when the forearm points up, and extends when it points down."""
    pitch = math.degrees(math.asin(float(np.clip(np.dot(forearm, UP), -1, 1))))
    low, high = WRIST_RANGE_DEG
    return float(np.clip(pitch - np.clip(pitch, -HAND_BAND_DEG, HAND_BAND_DEG), low, high))


def _elbow(
    shoulder: FloatArray, wrist: FloatArray, body: Body, outward: FloatArray
) -> FloatArray | None:
    """Two-link inverse kinematics, the elbow below the shoulder-wrist line and a little out."""
    line = wrist - shoulder
    r = float(np.linalg.norm(line))
    u, f = body.upper_arm, body.forearm
    if r > ARM_STRETCH * (u + f) or r < abs(u - f):
        return None
    w = line / r
    rise = math.degrees(math.asin(float(np.clip(np.dot(w, UP), -1, 1))))
    out = ELBOW_OUT + (ELBOW_OUT_HIGH - ELBOW_OUT) * min(1.0, max(0.0, rise / ELBOW_OUT_RISE))
    pole = -UP + out * outward
    pole = _unit(pole - np.dot(pole, w) * w)
    cos_alpha = (u * u + r * r - f * f) / (2 * u * r)
    alpha = math.acos(max(-1.0, min(1.0, cos_alpha)))
    return np.asarray(shoulder + u * (math.cos(alpha) * w + math.sin(alpha) * pole))


def _gaze_neck_flexion(head: FloatArray, hand: FloatArray, trunk_flexion: float) -> float:
    """The neck flexion that lets the eyes see the hand: the head turns down (or up) by what
    the eyes cannot, and the trunk's own inclination already tilts it."""
    v = hand - head
    down = math.degrees(math.atan2(-v[2], math.hypot(v[0], v[1])))
    head_pitch = max(0.0, down - EYES_DOWN_DEG) - max(0.0, -down - EYES_UP_DEG)
    return float(np.clip(head_pitch - trunk_flexion, -60.0, 60.0))


def _attempt(
    body: Body, side: Side, place: Callable[[FloatArray], FloatArray], base: Pose
) -> Reach | None:
    """Reach the object with the ``side`` arm from the trunk and legs of ``base``; ``place``
    puts the object for a position of the picking shoulder."""
    arm = ARMS[side]
    sign = arm.sign
    other: Side = "left" if side == "right" else "right"
    elevation = 0.0
    neck = 0.0
    for _ in range(3):
        shrug = min(SHRUG_MAX_DEG, max(0.0, SHRUG_RATE * (elevation - SHRUG_FROM_DEG)))
        angles = replace(
            base, neck_flexion=neck, arms={side: Arm(shoulder_elevation=shrug), other: Arm()}
        )
        joints = pose(body, angles)
        trunk = trunk_frame(angles, joints[Joint.HipRight] - joints[Joint.HipLeft])
        shoulder = joints[arm.shoulder]
        target = place(shoulder)
        hand = _unit(np.array([0.0, 1.0, 0.0]))
        points: dict[str, FloatArray] = {}
        wrist_angle = 0.0
        for _ in range(HAND_STEPS):
            wrist = target - body.palm * hand
            elbow = _elbow(shoulder, wrist, body, sign * trunk.x)
            if elbow is None:
                return None
            upper = _unit(elbow - shoulder)
            forearm = _unit(wrist - elbow)
            medial = -sign * trunk.x
            radial = _unit(medial - np.dot(medial, forearm) * forearm)
            wrist_angle = _wrist_flexion(forearm)
            points = arm_points(
                shoulder,
                upper,
                forearm,
                radial,
                arm=Arm(wrist_flexion=wrist_angle),
                sign=sign,
                body=body,
            )
            settled = np.linalg.norm(points["hand"] - target) < HAND_TOLERANCE * body.stature_m
            hand = _unit(points["hand"] - points["wrist"])
            if settled:
                break
        place_arm(joints, side, points)
        elevation = math.degrees(math.acos(float(np.clip(-np.dot(upper, trunk.z), -1, 1))))
        neck = _gaze_neck_flexion(joints[Joint.Head], points["hand"], base.trunk_flexion)
    return Reach(float(target[2]), angles, joints)


def object_distance(body: Body, object_height_m: float, shoulder: FloatArray) -> float:
    """How far in front of the ankles the object is when the worker, picking shoulder at
    ``shoulder``, picks it (metres)."""
    rise = object_height_m - float(shoulder[2])
    straightening = min(1.0, max(0.0, rise / (HIGH_RISE * body.stature_m)))
    share = COMFORTABLE_REACH + (HIGH_REACH - COMFORTABLE_REACH) * straightening
    reach = share * (body.upper_arm + body.forearm)
    ahead = float(shoulder[1]) + math.sqrt(max(0.0, reach**2 - rise**2)) + body.palm
    closest = CLOSEST_DISTANCE if rise <= 0 else CLOSEST_DISTANCE_HIGH
    return max(closest * body.stature_m, ahead)


def reach(body: Body, object_height_m: float, side: Side = "right") -> Reach | None:
    """The posture that picks an object at ``object_height_m`` with the ``side`` hand, or
    None when the object is out of reach (above the highest the worker gets to).

    Objects up to the standing shoulder stay where the standing worker found them while
    the worker bends; for higher ones the worker's position follows the raised shoulder."""
    sign = ARMS[side].sign
    standing = pose(body, Pose(trunk_flexion=STANCE_LEAN_DEG))[ARMS[side].shoulder]
    low = object_height_m <= standing[2]

    def place(shoulder: FloatArray) -> FloatArray:
        reference = standing if low else shoulder
        return np.array(
            [
                sign * body.shoulder_half_width,
                object_distance(body, object_height_m, reference),
                object_height_m,
            ]
        )

    def at(depth: float, lift: float) -> Reach | None:
        return _attempt(body, side, place, _body_pose(body, side, depth, lift))

    upright = at(0.0, 0.0)
    if upright is not None:
        return upright

    def path(t: float) -> Reach | None:
        return at(t, 0.0) if low else at(0.0, t)

    steps = range(1, PATH_SCAN + 1)
    feasible = next((k for k in steps if path(k / PATH_SCAN) is not None), None)
    if feasible is None:
        return None
    lo, hi = (feasible - 1) / PATH_SCAN, feasible / PATH_SCAN  # path(lo) fails, path(hi) not
    for _ in range(PATH_STEPS):
        mid = (lo + hi) / 2
        if path(mid) is None:
            lo = mid
        else:
            hi = mid
    return path(hi)


def max_reach_m(body: Body, side: Side = "right") -> float:
    """The highest object the worker reaches (to the millimetre)."""
    lo, hi = body.shoulder_height, 1.5 * body.stature_m
    while hi - lo > 1e-3:
        mid = (lo + hi) / 2
        if reach(body, mid, side) is None:
            hi = mid
        else:
            lo = mid
    return lo


@dataclass(frozen=True)
class Picks:
    """The model's skeletons picking at each object height in turn (world coordinates,
    `humanmodel`): ``(n, 25, 3)``, with each frame's phase and object height."""

    joints: FloatArray
    phases: tuple[str, ...]
    object_heights_cm: FloatArray


def pick_postures(
    worker_height_cm: float,
    object_heights_cm: Sequence[float],
    side: Side = "right",
    *,
    frames_per_pick: int = 1,
    noise_m: float = 0.0,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> Picks:
    """One relaxed frame first (standing, arms down), then ``frames_per_pick`` frames per
    object, with Gaussian noise of ``noise_m`` on every joint. Heights out of reach are left
    out. ``progress(done, total)`` is called before each height."""
    body = Body(worker_height_cm / 100)
    rng = np.random.default_rng(seed)
    skeletons = [pose(body, Pose())]
    phases, heights = ["relaxed"], [math.nan]
    for done, height in enumerate(object_heights_cm):
        if progress is not None:
            progress(done, len(object_heights_cm))
        posture = reach(body, height / 100, side)
        if posture is None:
            continue
        skeletons.extend([posture.joints] * frames_per_pick)
        phases.extend(["pick"] * frames_per_pick)
        heights.extend([height] * frames_per_pick)
    world = np.array(skeletons)
    world = world + rng.normal(0.0, noise_m, world.shape) if noise_m > 0 else world
    return Picks(world, tuple(phases), np.array(heights))


def pick_recording(
    worker_height_cm: float,
    object_heights_cm: Sequence[float],
    side: Side = "right",
    *,
    camera: Camera | None = None,
    frames_per_pick: int = 1,
    noise_m: float = 0.0,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> Recording:
    """A Kinect recording of the model picking at each object height in turn
    (`pick_postures`), seen by ``camera``, at 30 frames a second."""
    picks = pick_postures(
        worker_height_cm,
        object_heights_cm,
        side,
        frames_per_pick=frames_per_pick,
        noise_m=noise_m,
        seed=seed,
        progress=progress,
    )
    return kinect_recording(picks, worker_height_cm, side, camera)


def kinect_recording(
    picks: Picks, worker_height_cm: float, side: Side, camera: Camera | None = None
) -> Recording:
    """The Kinect recording of the model's postures, seen by ``camera``, at 30 Hz."""
    camera = camera or Camera()
    n = len(picks.joints)
    return Recording(
        times_s=np.arange(n) / 30.0,
        positions=camera.to_camera(picks.joints),
        states=np.full((n, JOINT_COUNT), int(Tracking.tracked), dtype=np.int64),
        phases=picks.phases,
        object_heights_cm=picks.object_heights_cm,
        subject_height_cm=worker_height_cm,
        arm=side,
        floor=camera.floor_plane(),
    )
