"""Picking phases from a marks file or from the hand's stops."""

from __future__ import annotations

import numpy as np
import pytest

from cokitting.ergonomics.reach import Picks, kinect_recording
from cokitting.ergonomics.recording import RecordingError
from cokitting.ergonomics.sources.marks import (
    apply_marks,
    detect_marks,
    marks_of,
    read_marks,
    write_marks,
)

HOLD, MOVE = 30, 15  # frames at 30 Hz: a 1 s stop, a 0.5 s move


def timeline(picks: Picks) -> Picks:
    """The picks as a motion: relaxed, then to each shelf posture and back to the box
    (the relaxed posture), holding each, moving in between."""
    postures = [picks.joints[0]]
    heights = [np.nan]
    for k in range(1, len(picks.joints), 2):
        postures += [picks.joints[k], picks.joints[0]]
        heights += [picks.object_heights_cm[k], np.nan]
    frames, phases, marks = [], [], []
    for k, posture in enumerate(postures):
        if k:
            for t in np.linspace(0, 1, MOVE, endpoint=False)[1:]:
                frames.append((1 - t) * postures[k - 1] + t * posture)
                phases.append("")
                marks.append(np.nan)
        frames += [posture] * HOLD
        phases += ["relaxed" if k == 0 else ("pick" if k % 2 else "")] * HOLD
        marks += [heights[k]] * HOLD
    return Picks(np.array(frames), tuple(phases), np.array(marks))


def test_the_picks_are_found_from_the_hands_stops(picks: Picks) -> None:
    moving = timeline(picks)
    recording = kinect_recording(moving, 176, "right")
    found = detect_marks(recording, "right")
    assert found[0].phase == "relaxed" and found[0].start_s == 0
    heights = [m.object_height_cm for m in found[1:]]
    assert heights == pytest.approx([20, 60, 100, 150, 190], abs=3)  # the foot joint's 1.7 cm
    marked = apply_marks(recording, found)
    assert marked.phases.count("pick") >= 5 * (HOLD - 8)


def test_a_recording_that_starts_moving_needs_a_marks_file(picks: Picks) -> None:
    moving = timeline(picks)
    late = Picks(moving.joints[HOLD:], moving.phases[HOLD:], moving.object_heights_cm[HOLD:])
    with pytest.raises(RecordingError, match="relaxed stance"):
        detect_marks(kinect_recording(late, 176, "right"), "right")


def test_marks_files_round_trip_and_bad_ones_are_named(picks: Picks) -> None:
    times = np.arange(len(picks.joints)) / 30
    marks = marks_of(times, picks.phases, picks.object_heights_cm)
    again = read_marks(write_marks(marks))
    assert [(round(m.start_s, 3), m.phase, m.object_height_cm) for m in again][1:] == [
        (round(m.start_s, 3), m.phase, m.object_height_cm) for m in marks
    ][1:]
    recording = apply_marks(kinect_recording(picks, 176, "right"), marks)
    assert recording.phases == picks.phases
    with pytest.raises(RecordingError, match="line 2: a pick needs object_height_cm"):
        read_marks("start_s,end_s,phase,object_height_cm\n0,1,pick,\n", "m.csv")
    with pytest.raises(RecordingError, match="overlap"):
        read_marks("start_s,end_s,phase,object_height_cm\n0,1,relaxed,\n0.5,2,pick,40\n")
