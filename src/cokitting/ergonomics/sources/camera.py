"""A single camera through MediaPipe's Pose Landmarker: world landmarks onto the joints.

`pose_landmarks` runs the Pose Landmarker (the ``video`` extra; the model file, e.g.
``pose_landmarker_full.task``, is given by path: nothing is downloaded) on every frame of a
video and returns its world landmarks (metres, origin midway between the hips) with each
landmark's visibility and presence. `landmark_recording` maps them onto the pipeline's
joints by `TABLE`: SpineBase the mid-hips, SpineShoulder the mid-shoulders, SpineMid midway
(a camera sees no spine), the head the mid-ears, the hand tip the mid-knuckles (index and
little finger), the thumb the thumb's landmark. A landmark visible (visibility at least
`VISIBLE`) is tracked, one MediaPipe places in the frame without seeing it (presence at
least `PRESENT`) inferred, any other not tracked.

A single camera measures depth badly, and the small hand and the rotations about the
vertical worst: the wrist's flexion and deviation and the trunk's and neck's twists
(`CAMERA_EXCLUDED`) are not scored. They enter REBA neutral, so the wrist scores 1 (up to
2 lower than measured, so B can be lower) and no twist adds its +1 to the neck or the
trunk (each can be 1 lower, and so A'). The vertical is the body's axis in the relaxed
frames (the camera's tilt is unknown).
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import SIDES, Joint, Side, Tracking
from cokitting.ergonomics.recording import RELAXED, Recording, RecordingError
from cokitting.ergonomics.sources.mapping import Points, Rule, Table, map_joints

FloatArray = npt.NDArray[np.float64]

#: MediaPipe Pose's 33 landmarks, in its order ("left" is the person's left).
LANDMARKS: Final = (
    "nose",
    "left_eye_inner",
    "left_eye",
    "left_eye_outer",
    "right_eye_inner",
    "right_eye",
    "right_eye_outer",
    "left_ear",
    "right_ear",
    "mouth_left",
    "mouth_right",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_pinky",
    "right_pinky",
    "left_index",
    "right_index",
    "left_thumb",
    "right_thumb",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_heel",
    "right_heel",
    "left_foot_index",
    "right_foot_index",
)
VISIBLE: Final = 0.5
PRESENT: Final = 0.5
CAMERA_EXCLUDED: Final = ("wrist_flexion", "wrist_deviation", "trunk_twist", "neck_twist")
SOURCE: Final = "camera, MediaPipe Pose Landmarker"


def _rules() -> tuple[Rule, ...]:
    hips, shoulders = ("left_hip", "right_hip"), ("left_shoulder", "right_shoulder")
    ears = ("left_ear", "right_ear")
    rules = [
        Rule(Joint.SpineBase, hips, note="mid-hips"),
        Rule(Joint.SpineMid, (*hips, *shoulders), note="midway: a camera sees no spine"),
        Rule(Joint.SpineShoulder, shoulders, note="mid-shoulders"),
        Rule(Joint.Neck, (*ears, *shoulders)),
        Rule(Joint.Head, ears, note="mid-ears"),
    ]
    for side in SIDES:
        arm = "Right" if side == "right" else "Left"
        knuckles = (f"{side}_index", f"{side}_pinky")
        rules += [
            Rule(Joint[f"Shoulder{arm}"], (f"{side}_shoulder",)),
            Rule(Joint[f"Elbow{arm}"], (f"{side}_elbow",)),
            Rule(Joint[f"Wrist{arm}"], (f"{side}_wrist",)),
            Rule(Joint[f"Hand{arm}"], (f"{side}_wrist", *knuckles)),
            Rule(Joint[f"HandTip{arm}"], knuckles, note="mid-knuckles"),
            Rule(Joint[f"Thumb{arm}"], (f"{side}_thumb",)),
            Rule(Joint[f"Hip{arm}"], (f"{side}_hip",)),
            Rule(Joint[f"Knee{arm}"], (f"{side}_knee",)),
            Rule(Joint[f"Ankle{arm}"], (f"{side}_ankle",)),
            Rule(Joint[f"Foot{arm}"], (f"{side}_foot_index",)),
        ]
    return tuple(rules)


TABLE: Final = Table("MediaPipe Pose", _rules())


def landmark_recording(
    world: FloatArray,
    visibility: FloatArray,
    presence: FloatArray,
    times_s: FloatArray,
    *,
    arm: Side | None = None,
    subject_height_cm: float | None = None,
    source: str = "video",
) -> Recording:
    """The recording of world landmarks ``(n, 33, 3)`` with their visibility and presence
    ``(n, 33)``, frame times ``(n,)``; no phases (`sources.marks` adds them)."""
    n = len(world)
    if world.shape != (n, len(LANDMARKS), 3) or visibility.shape != (n, len(LANDMARKS)):
        raise RecordingError(f"{source}: landmarks of shape {world.shape}, expected (n, 33, 3)")
    states = np.where(
        visibility >= VISIBLE,
        int(Tracking.tracked),
        np.where(presence >= PRESENT, int(Tracking.inferred), int(Tracking.not_tracked)),
    ).astype(np.int64)
    points = Points(LANDMARKS, world, states)
    positions, joint_states = map_joints(
        TABLE, points, source=source, arm=arm, excluded_angles=CAMERA_EXCLUDED
    )
    return Recording(
        times_s=times_s,
        positions=positions,
        states=joint_states,
        phases=("",) * n,
        object_heights_cm=np.full(n, np.nan),
        subject_height_cm=subject_height_cm,
        arm=arm,
        up=RELAXED,
        source=SOURCE,
        excluded_angles=CAMERA_EXCLUDED,
    )


def pose_landmarks(
    video: Path, model: Path
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """World landmarks ``(n, 33, 3)``, visibility and presence ``(n, 33)`` and times
    ``(n,)`` of every frame of ``video``, by MediaPipe's Pose Landmarker with the model
    file ``model``. A frame without a person has every landmark not present."""
    try:
        import cv2  # noqa: PLC0415
        import mediapipe as mp  # noqa: PLC0415
    except ImportError:
        raise RecordingError(
            "video: MediaPipe is not installed: pip install 'cokitting[video]'"
        ) from None
    if not model.is_file():
        raise RecordingError(f"--model: {model}: no such file (a pose_landmarker .task file)")
    if not video.is_file():
        raise RecordingError(f"{video}: no such file")
    vision = mp.tasks.vision
    options = vision.PoseLandmarkerOptions(
        base_options=mp.tasks.BaseOptions(model_asset_path=str(model)),
        running_mode=vision.RunningMode.VIDEO,
    )
    try:
        landmarker = vision.PoseLandmarker.create_from_options(options)
    except (RuntimeError, ValueError) as exc:
        raise RecordingError(f"--model: {model}: not a Pose Landmarker model ({exc})") from None
    capture = cv2.VideoCapture(str(video))
    if not capture.isOpened():
        raise RecordingError(f"{video}: not a video OpenCV can read")
    rate = capture.get(cv2.CAP_PROP_FPS) or 30.0
    world, visible, present = [], [], []
    with landmarker:
        frame = 0
        while True:
            ok, image = capture.read()
            if not ok:
                break
            rgb = mp.Image(
                image_format=mp.ImageFormat.SRGB, data=cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
            )
            found = landmarker.detect_for_video(rgb, round(1000 * frame / rate))
            if found.pose_world_landmarks:
                marks = found.pose_world_landmarks[0]
                world.append([[m.x, m.y, m.z] for m in marks])
                visible.append([m.visibility or 0.0 for m in marks])
                present.append([m.presence or 0.0 for m in marks])
            else:
                world.append([[np.nan] * 3] * len(LANDMARKS))
                visible.append([0.0] * len(LANDMARKS))
                present.append([0.0] * len(LANDMARKS))
            frame += 1
    capture.release()
    if not world:
        raise RecordingError(f"{video}: no frame could be read")
    times = np.arange(len(world)) / rate
    return np.array(world), np.array(visible), np.array(present), times


# MediaPipe-shaped landmarks of skeletons (the kinematic human model's) -------------------

#: The writer's camera: in front of the worker, tilted down by this much (degrees).
CAMERA_TILT_DEG: Final = 20.0
EAR_HALF_M: Final = 0.075
KNUCKLE_HALF_M: Final = 0.02


def landmarks(joints: FloatArray) -> FloatArray:
    """World landmarks ``(n, 33, 3)`` MediaPipe would give for skeletons ``(n, 25, 3)``
    (world: x right, y forward, z up), seen by a camera in front of the worker tilted down
    by `CAMERA_TILT_DEG`: image axes (x to the image's right, y down, z away from the camera),
    origin midway between the hips in every frame."""
    from cokitting.ergonomics.angles import body_frames  # noqa: PLC0415
    from cokitting.ergonomics.humanmodel import UP  # noqa: PLC0415

    p = joints
    frames = body_frames(p, UP)
    across = p[:, Joint.ShoulderRight] - p[:, Joint.ShoulderLeft]
    across = across / np.linalg.norm(across, axis=1, keepdims=True)
    ahead = frames.tcf.y
    at: dict[str, FloatArray] = {
        "nose": p[:, Joint.Head] + 0.09 * ahead,
        "left_ear": p[:, Joint.Head] - EAR_HALF_M * across,
        "right_ear": p[:, Joint.Head] + EAR_HALF_M * across,
        "mouth_left": p[:, Joint.Head] + 0.08 * ahead - 0.03 * frames.tcf.z - 0.02 * across,
        "mouth_right": p[:, Joint.Head] + 0.08 * ahead - 0.03 * frames.tcf.z + 0.02 * across,
    }
    for name, sign in (("left", -1.0), ("right", 1.0)):
        for part, height in (("eye_inner", 0.015), ("eye", 0.035), ("eye_outer", 0.05)):
            at[f"{name}_{part}"] = p[:, Joint.Head] + 0.08 * ahead + sign * height * across
    for side in SIDES:
        arm = "Right" if side == "right" else "Left"
        radial = frames.wrist[side].y
        tip = p[:, Joint[f"HandTip{arm}"]]
        at |= {
            f"{side}_shoulder": p[:, Joint[f"Shoulder{arm}"]],
            f"{side}_elbow": p[:, Joint[f"Elbow{arm}"]],
            f"{side}_wrist": p[:, Joint[f"Wrist{arm}"]],
            f"{side}_index": tip + KNUCKLE_HALF_M * radial,
            f"{side}_pinky": tip - KNUCKLE_HALF_M * radial,
            f"{side}_thumb": p[:, Joint[f"Thumb{arm}"]],
            f"{side}_hip": p[:, Joint[f"Hip{arm}"]],
            f"{side}_knee": p[:, Joint[f"Knee{arm}"]],
            f"{side}_ankle": p[:, Joint[f"Ankle{arm}"]],
            f"{side}_heel": p[:, Joint[f"Ankle{arm}"]] - 0.05 * np.array([0.0, 1.0, 0.0]),
            f"{side}_foot_index": p[:, Joint[f"Foot{arm}"]],
        }
    world = np.stack([at[name] for name in LANDMARKS], axis=1)
    world = world - (at["left_hip"] + at["right_hip"])[:, None] / 2
    t = np.radians(CAMERA_TILT_DEG)
    # the camera faces the worker (looks along -y), tilted down: image x is the worker's
    # left, image y down, depth away from the camera
    image_x = np.array([-1.0, 0.0, 0.0])
    image_y = np.array([0.0, -np.sin(t), -np.cos(t)])
    depth = np.cross(image_x, image_y)
    return np.asarray(world @ np.stack([image_x, image_y, depth]).T)
