"""Picks placed one by one, each agent's in its order, each as early as the releases, the
packing order and the other agent's picks it would cross allow: what the decoder, the
plans made in time order and the local search build their plans with."""

from __future__ import annotations

import bisect
from collections.abc import Collection

from cokitting.scheduling.problem import Problem


class _Busy:
    """One agent's picks placed so far, in time order (they never overlap)."""

    def __init__(self) -> None:
        self.begins: list[float] = []
        self.ends: list[float] = []
        self.xs: list[float] = []

    def add(self, begin: float, end: float, x: float) -> None:
        self.begins.append(begin)
        self.ends.append(end)
        self.xs.append(x)

    def earliest_gap(self, earliest: float, length: float, x: float, robot_side: bool) -> float:
        """The earliest start >= ``earliest`` of a pick at ``x`` that overlaps none of these
        picks it would cross (they are the human's when ``robot_side``, else the robot's)."""
        start = earliest
        k = bisect.bisect_right(self.ends, start)
        while k < len(self.ends) and self.begins[k] < start + length:
            crosses = self.xs[k] >= x if robot_side else self.xs[k] <= x
            if crosses:
                start = self.ends[k]
            k += 1
        return start


class Placement:
    """Picks placed one by one, each agent's in its order, each as early as the releases,
    the packing order and the other agent's picks it would cross allow."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.starts: dict[int, float] = {}
        self.ends: dict[int, float] = {}
        self.human_busy = _Busy()
        self.robot_busy = _Busy()
        self.human_end = 0.0
        self.robot_end = 0.0

    def _ready(self, i: int, agent_free: float, release: float) -> float:
        ready = max(agent_free, release)
        for a in self.problem.predecessors[i]:
            ready = max(ready, self.ends[a])
        return ready

    def human_start_of(self, j: int) -> float:
        """When the human would start the pick of ``j`` if it made it next."""
        p = self.problem
        start = self._ready(j, self.human_end, p.human_release[j])
        return self.robot_busy.earliest_gap(start, p.human_duration[j], p.x[j], robot_side=False)

    def human(self, j: int) -> None:
        self._put(j, self.human_start_of(j), self.problem.human_duration[j], self.human_busy)
        self.human_end = self.ends[j]

    def robot_start_of(self, i: int) -> float:
        """When the robot would start the pick of ``i`` if it made it next."""
        return self.robot_end_of(i) - self.problem.robot_duration[i]

    def robot_end_of(self, i: int) -> float:
        """When the robot would end the pick of ``i`` if it made it next."""
        p = self.problem
        start = self._ready(i, self.robot_end, p.robot_release[i])
        start = self.human_busy.earliest_gap(start, p.robot_duration[i], p.x[i], robot_side=True)
        return start + p.robot_duration[i]

    def robot(self, i: int) -> None:
        self._put(i, self.robot_start_of(i), self.problem.robot_duration[i], self.robot_busy)
        self.robot_end = self.ends[i]

    def finished(self, human: Collection[int]) -> tuple[float, tuple[float, ...]] | None:
        """The plan placed, ``human`` being the human's picks: its objective f and each
        object's start, or None if it overruns T_max or makes the human wait longer than
        constraint 7 allows."""
        p = self.problem
        makespan = max(self.ends.values(), default=0.0)
        if makespan > p.t_max + 1e-9:
            return None
        if self.human_end > p.continuity_bound(frozenset(human)) + 1e-9:
            return None
        strain = sum(p.strain[j] for j in human)
        return p.objective(makespan, strain), tuple(self.starts.get(i, 0.0) for i in p.objects)

    def _put(self, i: int, start: float, length: float, busy: _Busy) -> None:
        self.starts[i], self.ends[i] = start, start + length
        busy.add(start, start + length, self.problem.x[i])
