"""Skeleton recordings: CSV and JSON round trips, and bad files named by line and field."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cokitting.ergonomics.angles import Tracking
from cokitting.ergonomics.reach import pick_recording
from cokitting.ergonomics.recording import (
    Recording,
    RecordingError,
    read_recording,
    write_csv,
    write_json,
)


@pytest.fixture(scope="module")
def recording() -> Recording:
    made = pick_recording(172, [60, 110, 170], side="left", frames_per_pick=2, noise_m=0.002)
    states = made.states.copy()
    states[3, 6] = Tracking.not_tracked
    states[4, 21] = Tracking.inferred
    positions = made.positions.copy()
    positions[3, 6] = np.nan
    return Recording(
        made.times_s,
        positions,
        states,
        made.phases,
        made.object_heights_cm,
        made.subject_height_cm,
        made.arm,
        made.floor,
    )


def same(a: Recording, b: Recording) -> None:
    np.testing.assert_allclose(a.times_s, b.times_s, atol=1e-5)
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-5)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.object_heights_cm, b.object_heights_cm)
    assert a.phases == b.phases
    assert (a.subject_height_cm, a.arm) == (b.subject_height_cm, b.arm)
    assert a.floor is not None and b.floor is not None
    np.testing.assert_allclose(a.floor, b.floor, atol=1e-5)


@pytest.mark.parametrize("write", [write_csv, write_json])
def test_round_trip(recording: Recording, write: object) -> None:
    text = write(recording)  # type: ignore[operator]
    same(read_recording(text, "file"), recording)


def test_csv_reads_kinect_integer_states_and_the_header_lines(recording: Recording) -> None:
    text = write_csv(recording)
    assert text.startswith("# cokitting-skeleton 1\n# subject_height_cm: 172\n# arm: left\n")
    numeric = text.replace(",tracked", ",2").replace(",inferred", ",1")
    same(read_recording(numeric.replace(",not_tracked", ",0")), recording)


@pytest.mark.parametrize(
    ("mangle", "message"),
    [
        (lambda t: t.replace("# arm: left", "# arm: middle"), "arm"),
        (lambda t: t.replace("# arm: left", "# colour: red"), "colour"),
        (lambda t: t.replace("SpineBase_x,", "SpineBasex,", 1), "header"),
        (lambda t: _cell(t, 6, "WristLeft_x", "abc"), r"line 6: WristLeft_x: 'abc' is not a"),
        (lambda t: _cell(t, 7, "Head_state", "seen"), r"line 7: Head_state"),
        (lambda t: _cell(t, 6, "phase", "reach"), "phase 'reach'"),
        (lambda t: _cell(t, 7, "object_height_cm", ""), "needs object_height_cm"),
        (lambda t: _cell(t, 7, "time_s", "5"), "time_s"),
    ],
)
def test_bad_csv_is_refused_naming_line_and_field(
    recording: Recording, mangle: object, message: str
) -> None:
    text = mangle(write_csv(recording))  # type: ignore[operator]
    with pytest.raises(RecordingError, match=message):
        read_recording(text, "rec.csv")


def _cell(text: str, line: int, column: str, value: str) -> str:
    lines = text.splitlines()
    header = next(i for i, row in enumerate(lines) if row.startswith("time_s,"))
    index = lines[header].split(",").index(column)
    cells = lines[line - 1].split(",")
    cells[index] = value
    lines[line - 1] = ",".join(cells)
    return "\n".join(lines) + "\n"


def test_bad_json_names_the_frame_and_joint(recording: Recording) -> None:
    data = json.loads(write_json(recording))
    data["frames"][2]["joints"][9][1] = "x"
    with pytest.raises(RecordingError, match=r"frames\[2\]\.joints\[9\] \(ElbowRight\)"):
        read_recording(json.dumps(data), "rec.json")
    data = json.loads(write_json(recording))
    data["frames"][1]["joints"] = data["frames"][1]["joints"][:24]
    with pytest.raises(RecordingError, match=r"frames\[1\]\.joints: 25 joints"):
        read_recording(json.dumps(data), "rec.json")
    with pytest.raises(RecordingError, match="format"):
        read_recording(json.dumps({"frames": []}), "rec.json")


def test_a_tracked_joint_needs_a_position(recording: Recording) -> None:
    text = _cell(write_csv(recording), 6, "WristLeft_x", "")
    with pytest.raises(RecordingError, match="WristLeft_x"):
        read_recording(text)
