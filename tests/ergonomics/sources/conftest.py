"""The kinematic human model's picks, the Kinect recording of them and its analysis: what
every format's fixture is written from and compared with."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cokitting.ergonomics.function import FunctionFile
from cokitting.ergonomics.identify import identify
from cokitting.ergonomics.reach import Picks, kinect_recording, pick_postures
from cokitting.ergonomics.recording import Recording
from cokitting.ergonomics.skeleton import SkeletonAnalysis, analyse

STATURE_CM = 176.0
HEIGHTS = (20.0, 60.0, 100.0, 150.0, 190.0)


@pytest.fixture(scope="session")
def picks() -> Picks:
    return pick_postures(STATURE_CM, HEIGHTS, "right", frames_per_pick=2)


@pytest.fixture(scope="session")
def kinect(picks: Picks) -> Recording:
    return kinect_recording(picks, STATURE_CM, "right")


@pytest.fixture(scope="session")
def reference(kinect: Recording) -> SkeletonAnalysis:
    return analyse(kinect)


def with_phases(recording: Recording, kinect: Recording) -> Recording:
    """A read recording with the Kinect recording's phases, height and arm."""
    return replace(
        recording,
        phases=kinect.phases,
        object_heights_cm=kinect.object_heights_cm,
        subject_height_cm=kinect.subject_height_cm,
        arm=kinect.arm,
    )


def worst_pick_angles(a: SkeletonAnalysis, b: SkeletonAnalysis) -> dict[str, float]:
    """Per angle, the largest difference over the pick frames (degrees; NaN when both are)."""
    picks = np.array([p == "pick" for p in a.recording.phases])
    return {
        name: float(np.nanmax(np.abs(a.angles[name][picks] - b.angles[name][picks])))
        for name in a.angles
        if not np.all(np.isnan(a.angles[name][picks]))
    }


def function_of(recording: Recording) -> FunctionFile:
    return identify([("file", recording)], "f")[0]
