"""A recording through the pipeline: what is scored, what is reported and why."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cokitting.ergonomics.angles import JOINT_COUNT, Joint, Tracking
from cokitting.ergonomics.humanmodel import Arm, Body, Camera, Pose, pose
from cokitting.ergonomics.reach import pick_recording
from cokitting.ergonomics.recording import Recording
from cokitting.ergonomics.skeleton import analyse, smooth


@pytest.fixture(scope="module")
def recording() -> Recording:
    return pick_recording(180, [40, 100, 150, 190], frames_per_pick=3)


def with_states(recording: Recording, frame: int, joint: Joint, state: Tracking) -> Recording:
    states = recording.states.copy()
    states[frame, joint] = state
    positions = recording.positions.copy()
    if state == Tracking.not_tracked:
        positions[frame, joint] = 0.0  # what the Kinect reports for a joint it lost
    return replace(recording, states=states, positions=positions)


def test_every_frame_of_a_clean_recording_is_scored(recording: Recording) -> None:
    analysis = analyse(recording)
    assert list(analysis.rows) == list(range(len(recording)))
    assert all(analysis.problem(f) is None for f in range(len(recording)))
    assert "median of 1 relaxed frame" in analysis.relaxed_reference
    reba = analysis.scores["table_c"]
    picks = [k for k, p in enumerate(recording.phases) if p == "pick"]
    low, middle, high = reba[picks[0]], reba[picks[3]], reba[picks[-1]]
    assert low > middle < high  # effort below, comfort in the middle, effort above


def test_an_untracked_joint_is_reported_and_its_frame_not_scored(recording: Recording) -> None:
    broken = with_states(recording, 4, Joint.WristRight, Tracking.not_tracked)
    analysis = analyse(broken)
    assert 4 not in analysis.rows
    assert analysis.result(4) is None
    assert analysis.problem(4) == "not tracked: WristRight"
    assert np.isnan(analysis.angles["lower_arm_flexion"][4])
    assert np.isnan(analysis.angles["neck_twist"][4])
    assert not np.isnan(analysis.angles["trunk_flexion"][4])  # needs no wrist
    assert analysis.result(5) == analyse(recording).result(5)


def test_a_joint_of_the_other_arm_does_not_matter(recording: Recording) -> None:
    analysis = analyse(with_states(recording, 4, Joint.WristLeft, Tracking.not_tracked))
    assert 4 in analysis.rows


def test_inferred_joints_are_used_and_listed_or_refused(recording: Recording) -> None:
    guessed = with_states(recording, 2, Joint.KneeLeft, Tracking.inferred)
    accepted = analyse(guessed)
    assert 2 in accepted.rows
    assert accepted.inferred[2] == (Joint.KneeLeft,)
    refused = analyse(guessed, accept_inferred=False)
    assert 2 not in refused.rows
    assert refused.problem(2) == "not tracked: KneeLeft"


def test_an_impossible_angle_is_reported_not_scored(recording: Recording) -> None:
    positions = recording.positions.copy()
    positions[3, Joint.AnkleRight] = positions[3, Joint.HipRight] + 0.02  # knee folded shut
    analysis = analyse(replace(recording, positions=positions))
    assert 3 not in analysis.rows
    assert analysis.problem(3) == "outside the body's range: knee_flexion"


def test_the_shoulder_raise_is_measured_against_the_relaxed_frame() -> None:
    body, camera = Body(1.7), Camera()
    relaxed = pose(body, Pose())
    raised = Arm(flexion=100.0, elbow_flexion=20.0)
    frames = [relaxed]
    for elevation in (0.0, 15.0):
        arms = {"right": replace(raised, shoulder_elevation=elevation), "left": Arm()}
        frames.append(pose(body, Pose(trunk_flexion=10.0, arms=arms)))
    positions = camera.to_camera(np.array(frames))
    n = len(frames)
    recording = Recording(
        np.arange(n) / 30,
        positions,
        np.full((n, JOINT_COUNT), 2, dtype=np.int64),
        ("relaxed", "pick", "pick"),
        np.array([np.nan, 150.0, 160.0]),
        170.0,
        "right",
        camera.floor_plane(),
    )
    analysis = analyse(recording)
    assert analysis.angles["shoulder_raise"][1:] == pytest.approx([0.0, 15.0], abs=1e-6)
    assert list(analysis.postures["shoulder_raised"]) == [False, False, True]
    unlabelled = analyse(replace(recording, phases=("", "pick", "pick")))
    assert "no usable relaxed frame" in unlabelled.relaxed_reference


def test_an_arm_is_needed() -> None:
    recording = pick_recording(170, [100])
    with pytest.raises(ValueError, match="arm"):
        analyse(replace(recording, arm=None))


def test_smoothing_averages_the_trailing_window_and_fills_nothing_in() -> None:
    noisy = pick_recording(175, [100.0], frames_per_pick=40, noise_m=0.01, seed=2)
    times = noisy.times_s
    usable = np.ones(noisy.states.shape, dtype=bool)
    usable[20, Joint.HandTipRight] = False
    smoothed = smooth(noisy.positions, times, usable, 0.31)
    # frame 30 averages frames 21..30 (10 frames at 30 Hz), frame 0 only itself
    np.testing.assert_allclose(smoothed[30], noisy.positions[21:31].mean(axis=0))
    np.testing.assert_allclose(smoothed[0], noisy.positions[0])
    window = [f for f in range(16, 26) if f != 20]
    np.testing.assert_allclose(
        smoothed[25, Joint.HandTipRight], noisy.positions[window, Joint.HandTipRight].mean(axis=0)
    )
    raw = analyse(noisy).angles["wrist_flexion"][1:]
    steady = analyse(noisy, smooth_s=0.3).angles["wrist_flexion"][11:]
    assert np.std(steady) < np.std(raw) / 2
