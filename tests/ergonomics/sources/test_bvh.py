"""BVH fixtures written by pybvh from the model's postures, read back through the reader."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cokitting.ergonomics.humanmodel import Body, t_pose
from cokitting.ergonomics.reach import Picks
from cokitting.ergonomics.recording import Recording, RecordingError
from cokitting.ergonomics.skeleton import SkeletonAnalysis, analyse
from cokitting.ergonomics.sources.bvh import SKELETONS, read_bvh, write_bvh
from conftest import function_of, with_phases, worst_pick_angles

#: Every angle of a pick frame comes back within this (degrees): the file keeps 6 decimals.
TOLERANCE_DEG = 0.01


def written(tmp_path: Path, picks: Picks, skeleton: str, units: str = "cm", up: str = "+y") -> Path:
    path = tmp_path / f"{skeleton}.bvh"
    rest = t_pose(Body(1.76))
    write_bvh(path, picks.joints, rest, skeleton=skeleton, units=units, up_axis=up)
    return path


@pytest.mark.parametrize("skeleton", sorted(SKELETONS))
def test_every_naming_gives_the_posed_angles_and_the_same_function(
    tmp_path: Path,
    picks: Picks,
    kinect: Recording,
    reference: SkeletonAnalysis,
    skeleton: str,
) -> None:
    recording = read_bvh(written(tmp_path, picks, skeleton), arm="right")
    assert SKELETONS[skeleton].name in recording.source  # found from the names alone
    marked = with_phases(recording, kinect)
    analysis = analyse(marked)
    worst = worst_pick_angles(analysis, reference)
    assert max(worst.values()) < TOLERANCE_DEG, worst
    assert function_of(marked) == function_of(kinect)


@pytest.mark.parametrize(("units", "up"), [("m", "+z"), ("inch", "+y"), ("mm", "+z")])
def test_units_and_up_axis_are_found(
    *,
    tmp_path: Path,
    picks: Picks,
    kinect: Recording,
    reference: SkeletonAnalysis,
    units: str,
    up: str,
) -> None:
    recording = read_bvh(written(tmp_path, picks, "xsens", units, up), arm="right")
    assert f"{units}, {up} up" in recording.source
    worst = worst_pick_angles(analyse(with_phases(recording, kinect)), reference)
    assert max(worst.values()) < TOLERANCE_DEG
    np.testing.assert_allclose(
        recording.positions[0, 0] @ np.array(recording.up), picks.joints[0, 0, 2], atol=1e-5
    )


def _edit(path: Path, change: object) -> Path:
    lines = path.read_text().splitlines()
    header = next(k for k, line in enumerate(lines) if line.startswith("Frame Time"))
    out = path.with_name("edited.bvh")
    out.write_text("\n".join(change(lines, header)) + "\n")  # type: ignore[operator]
    return out


def test_bad_files_are_refused_naming_what(tmp_path: Path, picks: Picks) -> None:
    path = written(tmp_path, picks, "xsens")
    cut = _edit(path, lambda lines, h: lines[: h + 5])
    last = len(cut.read_text().splitlines())
    with pytest.raises(
        RecordingError, match=rf"truncated: 11 frames declared.* after 4 \(line {last}\)"
    ):
        read_bvh(cut)
    partial = _edit(path, lambda lines, h: [*lines[: h + 5], " ".join(lines[h + 5].split()[:9])])
    with pytest.raises(RecordingError, match=r"line \d+: the motion data is cut short"):
        read_bvh(partial)

    def metres_root(lines: list[str], h: int) -> list[str]:
        rows = [line.split() for line in lines[h + 1 :]]
        moved = [" ".join([*(f"{float(v) / 100:.6f}" for v in r[:3]), *r[3:]]) for r in rows]
        return [*lines[: h + 1], *moved]

    with pytest.raises(RecordingError, match="mixed units"):
        read_bvh(_edit(path, metres_root))
    with pytest.raises(RecordingError, match="not a person in m"):
        read_bvh(path, units="m")
    renamed = _edit(
        path, lambda lines, h: [line.replace("RightElbow", "RightLowArm") for line in lines]
    )
    with pytest.raises(
        RecordingError,
        match=r"no ElbowRight \(looked for RightElbow\): it stops .*lower_arm_flexion",
    ):
        read_bvh(renamed, arm="right")
    assert read_bvh(renamed, arm="left").source  # the left arm does not need it
