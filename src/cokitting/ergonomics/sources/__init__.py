"""Readers: every supported source onto the one skeleton model (`recording.Recording`).

``csv`` and ``json`` are CoKitting's own skeleton files (a Kinect v2 recording, or any
source converted); ``bvh`` motion capture (`sources.bvh`); ``c3d`` optical markers
(`sources.c3d`, the ``mocap`` extra); camera video goes through `sources.camera`
(``cokit ergo video``, the ``video`` extra). The format is the file's extension unless
given.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Final

from cokitting.documents import DecodeError, read_text_file
from cokitting.ergonomics.angles import Side
from cokitting.ergonomics.recording import Recording, RecordingError, read_recording

FORMATS: Final = {"csv": ".csv", "json": ".json", "bvh": ".bvh", "c3d": ".c3d"}


@dataclass(frozen=True)
class Options:
    """What a file may not say for itself: the subject's height (cm) and picking arm, and
    for motion capture the skeleton naming or marker set, the units and the up axis."""

    subject_height_cm: float | None = None
    arm: Side | None = None
    skeleton: str | None = None
    units: str | None = None
    up_axis: str | None = None


def format_of(path: Path, given: str | None = None) -> str:
    if given is not None:
        if given not in FORMATS:
            raise RecordingError(f"--format: {given!r} is none of {', '.join(FORMATS)}")
        return given
    suffix = path.suffix.lower()
    for name, extension in FORMATS.items():
        if suffix == extension:
            return name
    raise RecordingError(
        f"{path}: {suffix or 'no extension'} is none of {', '.join(FORMATS.values())}: "
        "give --format"
    )


def read_skeleton(path: Path, fmt: str | None = None, options: Options | None = None) -> Recording:
    """The recording of a skeleton file of any supported format."""
    options = options or Options()
    kind = format_of(path, fmt)
    if kind in ("csv", "json"):
        try:
            text = read_text_file(path)
        except DecodeError as exc:
            raise RecordingError(f"{path}: {exc}") from None
        recording = read_recording(text, str(path))
    elif kind == "bvh":
        from cokitting.ergonomics.sources.bvh import read_bvh  # noqa: PLC0415

        recording = read_bvh(
            path,
            skeleton=options.skeleton,
            units=options.units,
            up_axis=options.up_axis,
            arm=options.arm,
        )
    else:
        from cokitting.ergonomics.sources.c3d import read_c3d  # noqa: PLC0415

        recording = read_c3d(
            path, marker_set=options.skeleton, units=options.units, arm=options.arm
        )
    return replace(
        recording,
        subject_height_cm=options.subject_height_cm or recording.subject_height_cm,
        arm=options.arm or recording.arm,
    )
