"""Identification (thesis 3.2.3–3.3): A'(h_w, h_o) and B(h_w, h_o) from skeleton recordings.

Subjects of known height pick at marked object heights; the ``pick`` frames of a recording
carry the mark. For each subject and mark, every scored frame gives A' (REBA Table A) and B
(Table B plus coupling); the mark's A' and B are their medians over those frames (rounded
half up), pooled over all recordings of subjects of that height. The result is a
`FunctionFile`; the fill below the lowest mark and the interpolation between marks and
between subjects happen when the function is evaluated (`function.TabulatedFunction`).
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from cokitting.ergonomics.angles import Joint, Side
from cokitting.ergonomics.function import FunctionFile, MarkScores, SubjectScores
from cokitting.ergonomics.recording import Recording
from cokitting.ergonomics.skeleton import SkeletonAnalysis, analyse


@dataclass(frozen=True)
class PickSegment:
    """Consecutive ``pick`` frames at one object height: frames ``start`` to ``stop - 1``."""

    start: int
    stop: int
    object_height_cm: float


def pick_segments(recording: Recording) -> list[PickSegment]:
    segments: list[PickSegment] = []
    start: int | None = None
    for k in range(len(recording) + 1):
        same = (
            start is not None
            and k < len(recording)
            and recording.phases[k] == "pick"
            and recording.object_heights_cm[k] == recording.object_heights_cm[start]
        )
        if same:
            continue
        if start is not None:
            segments.append(PickSegment(start, k, float(recording.object_heights_cm[start])))
            start = None
        if k < len(recording) and recording.phases[k] == "pick":
            start = k
    return segments


def _median(values: Sequence[int]) -> int:
    return math.floor(float(np.median(values)) + 0.5)


@dataclass
class MarkEvidence:
    """What one mark of one subject rests on."""

    object_height_cm: float
    frames: int = 0
    a: list[int] = field(default_factory=list)
    b: list[int] = field(default_factory=list)

    @property
    def scored(self) -> int:
        return len(self.a)

    def scores(self) -> tuple[int, int] | None:
        return (_median(self.a), _median(self.b)) if self.a else None


@dataclass
class SubjectReport:
    """How the recordings of one subject height went through the pipeline."""

    worker_height_cm: float
    sources: list[str] = field(default_factory=list)
    frames: int = 0
    scored: int = 0
    missing: Counter[Joint] = field(default_factory=Counter)
    implausible: Counter[str] = field(default_factory=Counter)
    inferred_frames: int = 0
    relaxed_references: list[str] = field(default_factory=list)
    arms: set[Side] = field(default_factory=set)
    marks: dict[float, MarkEvidence] = field(default_factory=dict)

    def add(self, source: str, analysis: SkeletonAnalysis) -> None:
        self.sources.append(source)
        self.arms.add(analysis.side)
        self.frames += len(analysis.recording)
        self.scored += len(analysis.rows)
        self.inferred_frames += sum(1 for joints in analysis.inferred if joints)
        self.relaxed_references.append(analysis.relaxed_reference)
        for joints in analysis.missing:
            self.missing.update(joints)
        for names in analysis.implausible:
            self.implausible.update(names)
        row_of = {int(frame): k for k, frame in enumerate(analysis.rows)}
        table_a, score_b = analysis.scores["table_a"], analysis.scores["score_b"]
        for segment in pick_segments(analysis.recording):
            mark = self.marks.setdefault(
                segment.object_height_cm, MarkEvidence(segment.object_height_cm)
            )
            for frame in range(segment.start, segment.stop):
                mark.frames += 1
                if frame in row_of:
                    mark.a.append(int(table_a[row_of[frame]]))
                    mark.b.append(int(score_b[row_of[frame]]))

    def unscored_marks(self) -> list[float]:
        return sorted(h for h, m in self.marks.items() if not m.scored)


def identify(
    recordings: Sequence[tuple[str, Recording]],
    name: str,
    *,
    arm: Side | None = None,
    accept_inferred: bool = True,
    trunk_upright_tolerance: float = 0.0,
    smooth_s: float = 0.0,
    description: str = "",
) -> tuple[FunctionFile, list[SubjectReport]]:
    """The function file of these recordings (each named by its source), and a report per
    subject height. Raises ValueError when a recording lacks its subject's height or arm,
    or when a subject has no mark with a scored frame."""
    reports: dict[float, SubjectReport] = defaultdict(lambda: SubjectReport(0.0))
    for source, recording in recordings:
        if recording.subject_height_cm is None:
            raise ValueError(f"{source}: subject_height_cm: identification needs it")
        side = arm or recording.arm
        if side is None:
            raise ValueError(f"{source}: arm: the recording does not say which arm picks")
        analysis = analyse(
            recording,
            side,
            accept_inferred=accept_inferred,
            trunk_upright_tolerance=trunk_upright_tolerance,
            smooth_s=smooth_s,
        )
        report = reports[recording.subject_height_cm]
        report.worker_height_cm = recording.subject_height_cm
        report.add(source, analysis)
    subjects = []
    for height, report in sorted(reports.items()):
        marks = tuple(
            MarkScores(object_height_cm=h, a=scores[0], b=scores[1], frames=evidence.scored)
            for h, evidence in sorted(report.marks.items())
            if (scores := evidence.scores()) is not None
        )
        if not marks:
            raise ValueError(
                f"{', '.join(report.sources)}: no pick frame of the {height:g} cm subject "
                "could be scored"
            )
        only_arm = next(iter(report.arms)) if len(report.arms) == 1 else None
        subjects.append(SubjectScores(worker_height_cm=height, arm=only_arm, marks=marks))
    function = FunctionFile(name=name, description=description, subjects=tuple(subjects))
    return function, [reports[h] for h in sorted(reports)]
