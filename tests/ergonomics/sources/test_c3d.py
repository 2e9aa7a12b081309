"""C3D fixtures: the model's postures as Plug-in Gait markers written by ezc3d, read back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cokitting.ergonomics.angles import Joint, Tracking
from cokitting.ergonomics.reach import Picks
from cokitting.ergonomics.recording import Recording, RecordingError
from cokitting.ergonomics.skeleton import SkeletonAnalysis, analyse
from cokitting.ergonomics.sources.c3d import read_c3d, write_c3d
from conftest import function_of, with_phases, worst_pick_angles

ezc3d = pytest.importorskip("ezc3d")

#: With the medial markers every angle comes back within this (degrees).
TOLERANCE_DEG = 0.01
#: Without them (lateral markers as joint centres, inferred) the posed angles are this far
#: off at most, on these postures: knees 8.6°, elbow 7.9°, abductions 15-20°.
LATERAL_ONLY_DEG = 21.0


def test_markers_give_the_posed_angles_and_the_same_function(
    tmp_path: Path, picks: Picks, kinect: Recording, reference: SkeletonAnalysis
) -> None:
    path = tmp_path / "picks.c3d"
    write_c3d(path, picks.joints)
    recording = read_c3d(path, arm="right")
    assert recording.up == (0.0, 0.0, 1.0)
    marked = with_phases(recording, kinect)
    worst = worst_pick_angles(analyse(marked), reference)
    assert max(worst.values()) < TOLERANCE_DEG, worst
    assert function_of(marked) == function_of(kinect)


def test_without_medial_markers_the_joints_are_inferred(
    tmp_path: Path, picks: Picks, kinect: Recording, reference: SkeletonAnalysis
) -> None:
    path = tmp_path / "lateral.c3d"
    write_c3d(path, picks.joints, medial=False)
    recording = read_c3d(path, arm="right")
    assert (recording.states[:, Joint.KneeLeft] == Tracking.inferred).all()
    analysis = analyse(with_phases(recording, kinect))
    assert max(worst_pick_angles(analysis, reference).values()) < LATERAL_ONLY_DEG
    refused = analyse(with_phases(recording, kinect), accept_inferred=False)
    assert len(refused.rows) == 0


def test_a_gap_loses_the_joints_of_that_marker_in_that_frame(tmp_path: Path, picks: Picks) -> None:
    path = tmp_path / "gap.c3d"
    write_c3d(path, picks.joints)
    c3d = ezc3d.c3d(str(path))
    labels = list(c3d["parameters"]["POINT"]["LABELS"]["value"])
    points = c3d["data"]["points"]
    points[:3, labels.index("RELB"), 3] = np.nan
    c3d["data"]["points"] = points
    c3d.write(str(path))
    recording = read_c3d(path, arm="right")
    assert recording.states[3, Joint.ElbowRight] == Tracking.not_tracked
    assert recording.states[4, Joint.ElbowRight] == Tracking.tracked


def test_units_that_do_not_fit_are_refused(tmp_path: Path, picks: Picks) -> None:
    path = tmp_path / "picks.c3d"
    write_c3d(path, picks.joints)
    with pytest.raises(RecordingError, match="mixed units: the file's POINT:UNITS is 'mm'"):
        read_c3d(path, units="cm")
    c3d = ezc3d.c3d(str(path))
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["m"]
    c3d.write(str(path))
    with pytest.raises(RecordingError, match="mixed units: ankles to head"):
        read_c3d(path)
