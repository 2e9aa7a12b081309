"""The human-only plan: the worker picks every object, as in a cell without a robot.

It is always feasible (it is what `T_max` is built to admit), it is the baseline the
thesis compares against, and it is the plan an executor falls back on when a solver
returns nothing. Objects the worker has pinned to the robot stay the robot's: it makes
them one at a time, when the human has nothing to pick that the packing order allows, or
after the human's last pick.
"""

from __future__ import annotations

import heapq

from cokitting.model import Schedule, Status
from cokitting.scheduling.problem import Problem
from cokitting.scheduling.solution import Solution, duration, to_schedule


def human_only_solution(problem: Problem) -> Solution:
    """Objects outside `I^h` first, then those the robot still occupies, in the kit's order
    (and the packing order); the human picks back to back, the robot's picks in between."""
    human = frozenset(i for i in problem.objects if problem.may_take(i, True))
    feeds_human = _feeds(problem, human)
    starts = [0.0] * problem.n
    ends = [0.0] * problem.n
    waiting = [len(p) for p in problem.predecessors] if problem.precedence else [0] * problem.n

    def key(i: int) -> tuple[bool, bool, bool, int]:
        # the human's next pick; else a robot pick the human waits for; else any.
        return (i not in human, i not in feeds_human, i in problem.I_h, i)

    ready = [key(i) for i in problem.objects if not waiting[i]]
    heapq.heapify(ready)
    clock = 0.0
    while ready:
        i = heapq.heappop(ready)[-1]
        release = problem.human_release[i] if i in human else problem.robot_release[i]
        start = max(clock, release, *(ends[a] for a in problem.predecessors[i]))
        starts[i], ends[i] = start, start + duration(problem, i, i in human)
        clock = ends[i]
        for j in problem.successors[i]:
            waiting[j] -= 1
            if not waiting[j]:
                heapq.heappush(ready, key(j))
    return Solution(status=Status.FEASIBLE, human=human, starts=tuple(starts))


def _feeds(problem: Problem, human: frozenset[int]) -> frozenset[int]:
    """The objects from which the packing order leads to one of the human's."""
    found: set[int] = set()
    stack = [a for j in human for a in problem.predecessors[j]]
    while stack:
        i = stack.pop()
        if i not in found:
            found.add(i)
            stack.extend(problem.predecessors[i])
    return frozenset(found)


def human_only(problem: Problem) -> Schedule:
    """The human-only plan as a schedule."""
    return to_schedule(problem, human_only_solution(problem), "human-only", 0.0)
