"""The camera path on MediaPipe-shaped landmark arrays (the Pose Landmarker's model file
cannot be had here: `pose_landmarks` runs only with it)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cokitting.ergonomics.angles import Joint, Tracking
from cokitting.ergonomics.reach import Picks
from cokitting.ergonomics.recording import Recording, RecordingError
from cokitting.ergonomics.skeleton import analyse
from cokitting.ergonomics.sources.camera import (
    CAMERA_EXCLUDED,
    LANDMARKS,
    landmark_recording,
    landmarks,
    pose_landmarks,
)
from conftest import function_of, with_phases, worst_pick_angles

#: The angles a camera scores come back within this (degrees), but for the shoulder's
#: elevation and raise: with no spine SpineShoulder is the mid-shoulders, which rises
#: with the raised shoulder, and the raise reads about half (8° of 18° here).
TOLERANCE_DEG = 4.0
SHOULDER_DEG = 10.0


def camera(picks: Picks, visibility: float = 1.0) -> Recording:
    world = landmarks(picks.joints)
    seen = np.full(world.shape[:2], visibility)
    return landmark_recording(world, seen, np.ones_like(seen), np.arange(len(world)) / 30.0)


def test_landmarks_give_the_angles_a_camera_measures(picks: Picks, kinect: Recording) -> None:
    recording = with_phases(camera(picks), kinect)
    analysis = analyse(recording)
    assert "relaxed frame" in analysis.vertical
    same_scoring = analyse(replace(kinect, excluded_angles=CAMERA_EXCLUDED))
    worst = worst_pick_angles(analysis, same_scoring)
    for name, value in worst.items():
        limit = SHOULDER_DEG if name.startswith("shoulder") else TOLERANCE_DEG
        assert value < limit, name
    assert all(np.isnan(analysis.angles[name]).all() for name in CAMERA_EXCLUDED)
    mine, kinects = (
        function_of(recording),
        function_of(replace(kinect, excluded_angles=CAMERA_EXCLUDED)),
    )
    for a, b in zip(mine.subjects[0].marks, kinects.subjects[0].marks, strict=True):
        assert a.a == b.a and abs(a.b - b.b) <= 1  # B: the shoulder raise at the top


def test_visibility_is_the_tracking_state(picks: Picks) -> None:
    world = landmarks(picks.joints)
    visibility = np.ones(world.shape[:2])
    presence = np.ones(world.shape[:2])
    visibility[2, LANDMARKS.index("right_elbow")] = 0.2
    visibility[3, LANDMARKS.index("right_elbow")] = 0.1
    presence[3, LANDMARKS.index("right_elbow")] = 0.1
    recording = landmark_recording(world, visibility, presence, np.arange(len(world)) / 30.0)
    assert recording.states[2, Joint.ElbowRight] == Tracking.inferred
    assert recording.states[3, Joint.ElbowRight] == Tracking.not_tracked
    assert recording.states[4, Joint.ElbowRight] == Tracking.tracked


def test_without_mediapipe_or_model_the_video_is_refused(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match=r"MediaPipe is not installed|--model"):
        pose_landmarks(tmp_path / "v.mp4", tmp_path / "missing.task")
