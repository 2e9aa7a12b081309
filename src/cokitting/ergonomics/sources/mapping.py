"""A source's named points onto the pipeline's joints, by one mapping table per source.

A table has a rule per joint: the joint is the mean of the named points (one point: that
point; two: their midpoint), each name possibly listing alternatives (``"A|B"``: the first
the source has). When a rule cannot be followed, its ``fallback`` is, and the joint is
then ``inferred`` (an estimate beyond what the rule measures). A joint's state in a frame
is the worst of its points'. A joint the angles need that the source cannot give at all
is refused when the file is read, naming the joint and the angles it stops.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cokitting.ergonomics.angles import JOINT_COUNT, SIDES, Joint, Side, Tracking, angle_joints
from cokitting.ergonomics.recording import RecordingError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class Rule:
    """How one joint is had from a source's points."""

    joint: Joint
    points: tuple[str, ...]
    fallback: tuple[str, ...] = ()
    note: str = ""


@dataclass(frozen=True)
class Table:
    """The mapping table of one source (a skeleton naming, a marker set, a landmark set)."""

    name: str
    rules: tuple[Rule, ...]

    def names(self) -> set[str]:
        """Every point name the table mentions, alternatives apart."""
        return {
            name
            for rule in self.rules
            for entry in (*rule.points, *rule.fallback)
            for name in entry.split("|")
        }

    def rows(self) -> list[tuple[str, str, str]]:
        """The table for people: joint, source points, note."""
        rows = []
        for rule in self.rules:
            source = _described(rule.points)
            if rule.fallback:
                source += f"; without: {_described(rule.fallback)} (inferred)"
            rows.append((rule.joint.name, source, rule.note))
        return rows


def _described(points: tuple[str, ...]) -> str:
    names = [entry.replace("|", " or ") for entry in points]
    return names[0] if len(names) == 1 else "mean of " + ", ".join(names)


@dataclass(frozen=True)
class Points:
    """A source's named points over ``n`` frames: positions ``(n, k, 3)`` in metres and
    tracking states ``(n, k)``."""

    names: tuple[str, ...]
    positions: FloatArray
    states: IntArray

    def index(self) -> dict[str, int]:
        return {name: k for k, name in enumerate(self.names)}


def _resolve(entries: Sequence[str], index: dict[str, int]) -> list[int] | None:
    found = []
    for entry in entries:
        hit = next((index[name] for name in entry.split("|") if name in index), None)
        if hit is None:
            return None
        found.append(hit)
    return found


def stopped_angles(joint: Joint, sides: Iterable[Side]) -> list[str]:
    """The angles that need ``joint`` for picks with these arms."""
    return sorted({name for side in sides for name, j in angle_joints(side).items() if joint in j})


def map_joints(
    table: Table,
    points: Points,
    *,
    source: str,
    arm: Side | None = None,
    excluded_angles: Sequence[str] = (),
) -> tuple[FloatArray, IntArray]:
    """Positions ``(n, 25, 3)`` and states ``(n, 25)`` of the pipeline's joints. Raises
    RecordingError when a joint that an angle of the ``arm`` (either arm when None) needs
    cannot be had, naming the joint, what was looked for and the angles it stops."""
    index = points.index()
    n = points.positions.shape[0]
    positions = np.full((n, JOINT_COUNT, 3), np.nan)
    states = np.full((n, JOINT_COUNT), int(Tracking.not_tracked), dtype=np.int64)
    sides = (arm,) if arm else SIDES
    for rule in table.rules:
        found = _resolve(rule.points, index)
        inferred = False
        if found is None and rule.fallback:
            found = _resolve(rule.fallback, index)
            inferred = True
        if found is None:
            stops = [a for a in stopped_angles(rule.joint, sides) if a not in excluded_angles]
            if stops:
                wanted = ", ".join(e.replace("|", " or ") for e in (*rule.points, *rule.fallback))
                raise RecordingError(
                    f"{source}: the {table.name} skeleton has no {rule.joint.name} "
                    f"(looked for {wanted}): it stops {', '.join(stops)}"
                )
            continue
        state = np.min(points.states[:, found], axis=1)
        if inferred:
            state = np.minimum(state, int(Tracking.inferred))
        positions[:, rule.joint] = points.positions[:, found].mean(axis=1)
        states[:, rule.joint] = state
    positions[states == Tracking.not_tracked] = np.nan
    return positions, states
