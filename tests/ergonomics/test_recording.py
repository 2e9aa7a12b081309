"""Skeleton recordings: CSV and JSON round trips, and bad files named by line and field."""

from __future__ import annotations

import copy
import json
import re
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cokitting.ergonomics.angles import Tracking
from cokitting.ergonomics.reach import pick_recording
from cokitting.ergonomics.recording import (
    Recording,
    RecordingError,
    read_recording,
    write_csv,
    write_json,
)
from cokitting.ergonomics.sources import read_skeleton
from hostile_input import (
    HOSTILE_SCALARS,
    hostile_texts,
    json_text,
    json_values,
    mutated,
    refused_or_accepted,
    written,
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


SMALL = pick_recording(172, [90], side="right", frames_per_pick=1)
SMALL_JSON: dict[str, Any] = json.loads(write_json(SMALL))
SMALL_CSV_ROWS = [line.split(",") for line in write_csv(SMALL).splitlines()]
FUZZ = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _usable(recording: Recording) -> None:
    tracked = recording.states != Tracking.not_tracked
    assert np.all(np.isfinite(recording.positions[tracked]))
    assert read_recording(write_csv(recording)).phases == recording.phases


@FUZZ
@given(mutated(SMALL_JSON))
def test_a_mutated_json_recording_is_refused_by_name_or_usable(data: Any) -> None:
    recording = refused_or_accepted(lambda: read_recording(json_text(data)), RecordingError)
    if recording is not None:
        _usable(recording)


@FUZZ
@given(
    st.lists(
        st.tuples(st.integers(min_value=0, max_value=1000), HOSTILE_SCALARS.map(str)),
        min_size=1,
        max_size=4,
    )
)
def test_a_mutated_csv_recording_is_refused_by_name_or_usable(
    changes: list[tuple[int, str]],
) -> None:
    rows = [list(row) for row in SMALL_CSV_ROWS]
    cells = [(r, c) for r, row in enumerate(rows) for c in range(len(row))]
    for position, value in changes:
        r, c = cells[position % len(cells)]
        rows[r][c] = value
    text = "\n".join(",".join(row) for row in rows)
    recording = refused_or_accepted(lambda: read_recording(text), RecordingError)
    if recording is not None:
        _usable(recording)


@FUZZ
@given(st.one_of(json_values.map(json_text), hostile_texts))
def test_any_text_as_a_recording_is_refused_by_name_or_usable(data: str | bytes) -> None:
    with written(data, "recording.json") as path:
        recording = refused_or_accepted(lambda: read_skeleton(path), RecordingError)
    if recording is not None:
        _usable(recording)


def test_a_number_written_as_text_in_json_is_refused_by_name() -> None:
    data = copy.deepcopy(SMALL_JSON)
    data["frames"][0]["time_s"] = "0.15"
    with pytest.raises(RecordingError, match=re.escape("frames[0].time_s: '0.15' is not a number")):
        read_recording(json.dumps(data))
    data = copy.deepcopy(SMALL_JSON)
    data["frames"][0]["joints"][0][0] = 1e308
    with pytest.raises(RecordingError, match="positions: a joint beyond"):
        read_recording(json.dumps(data))
