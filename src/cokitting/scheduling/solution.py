"""What a backend returns, and the one step that turns it into a `Schedule`.

Every backend reports an assignment and start times. `to_schedule` keeps the order of
the picks that the solver chose, moves every pick as early as that order allows (a
solver is free to leave idle time that its objective does not price, for example the
makespan when alpha is 0), and recomputes makespan, strain and objective from the picks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from cokitting.model import Agent, Pick, Schedule, Status
from cokitting.scheduling.problem import Problem


@dataclass(frozen=True)
class Solution:
    """A backend's raw answer: who picks what and when (seconds), and the proven bound."""

    status: Status
    human: frozenset[int] = frozenset()
    starts: tuple[float, ...] = ()
    bound: float | None = None

    @property
    def has_plan(self) -> bool:
        return self.status in (Status.OPTIMAL, Status.FEASIBLE)


def duration(problem: Problem, i: int, human: bool) -> float:
    return problem.human_duration[i] if human else problem.robot_duration[i]


class _PrefixMax:
    """The largest value put at any of the first k places (a Fenwick tree): O(log n)."""

    def __init__(self, size: int) -> None:
        self.tree = [0.0] * (size + 1)

    def put(self, place: int, value: float) -> None:
        k = place + 1
        while k < len(self.tree):
            self.tree[k] = max(self.tree[k], value)
            k += k & -k

    def most(self, places: int) -> float:
        """The largest value at places 0 .. places - 1 (0 if none)."""
        best, k = 0.0, places
        while k > 0:
            best = max(best, self.tree[k])
            k -= k & -k
        return best


def left_shift(problem: Problem, human: frozenset[int], starts: Sequence[float]) -> list[float]:
    """The earliest start times that keep the solver's order of every conflicting pair (same
    agent, or a robot pick at ``x_i <=`` a human pick's ``x_j``) and the packing order (a
    plan that breaks it is first reordered, earliest start first)."""
    order = problem.topological(lambda i: (starts[i],))
    positions = sorted(set(problem.x))
    place = {x: k for k, x in enumerate(positions)}
    # The robot's ends by position, and the human's by position from the right.
    robot_ends, human_ends = _PrefixMax(len(positions)), _PrefixMax(len(positions))
    last_end = {True: 0.0, False: 0.0}  # each agent's latest end so far
    shifted = [0.0] * problem.n
    ends = [0.0] * problem.n
    for b in order:
        is_human = b in human
        k = place[problem.x[b]]
        if is_human:  # after the robot's earlier picks at x <= x_b
            crossing = robot_ends.most(k + 1)
            earliest = problem.human_release[b]
        else:  # after the human's earlier picks at x >= x_b
            crossing = human_ends.most(len(positions) - k)
            earliest = problem.robot_release[b]
        earliest = max(earliest, crossing, last_end[is_human])
        for a in problem.predecessors[b]:
            earliest = max(earliest, ends[a])
        shifted[b] = earliest
        ends[b] = earliest + duration(problem, b, is_human)
        last_end[is_human] = max(last_end[is_human], ends[b])
        if is_human:
            human_ends.put(len(positions) - 1 - k, ends[b])
        else:
            robot_ends.put(k, ends[b])
    return shifted


def repaired(problem: Problem, schedule: Schedule) -> Solution | None:
    """``schedule``'s assignment and order of picks, moved as early as this problem allows.

    It turns the plan being replaced into a first plan for the re-plan. None when it cannot
    be kept: it misses an object, gives an agent one it may not take (constraint 1, a pin),
    or the human would have to wait (constraint 7) or the kit would overrun T_max.
    """
    index = {object_id: i for i, object_id in enumerate(problem.ids)}
    picks = [p for p in schedule.picks if p.object in index]
    if len(picks) != problem.n:
        return None
    human = frozenset(index[p.object] for p in picks if p.agent == Agent.HUMAN)
    if any(not problem.may_take(i, i in human) for i in problem.objects):
        return None
    starts = [0.0] * problem.n
    for p in picks:
        starts[index[p.object]] = p.start
    shifted = left_shift(problem, human, tuple(starts))
    ends = [shifted[i] + duration(problem, i, i in human) for i in problem.objects]
    latest = problem.continuity_bound(human)
    if any(ends[i] > latest + 1e-9 for i in human) or max(ends) > problem.t_max + 1e-9:
        return None
    return Solution(Status.FEASIBLE, human, tuple(shifted))


def plan_objective(problem: Problem, solution: Solution) -> float:
    """The objective f of a plan, from its assignment and start times."""
    ends = [solution.starts[i] + duration(problem, i, i in solution.human) for i in problem.objects]
    strain = sum(problem.strain[i] for i in solution.human)
    return problem.objective(max(ends, default=0.0), strain)


def plan_metrics(problem: Problem, picks: tuple[Pick, ...]) -> tuple[float, float, float]:
    """Makespan, strain and objective of a plan."""
    index = {object_id: i for i, object_id in enumerate(problem.ids)}
    makespan = max((p.end for p in picks), default=0.0)
    strain = float(sum(problem.strain[index[p.object]] for p in picks if p.agent == Agent.HUMAN))
    return makespan, strain, problem.objective(makespan, strain)


def to_schedule(
    problem: Problem, solution: Solution, solver: str = "", solve_seconds: float = 0.0
) -> Schedule:
    """The schedule of a backend's solution, with times in seconds from the moment of planning."""
    if not solution.has_plan:
        return Schedule(
            status=solution.status,
            objective=None,
            makespan=None,
            strain=None,
            t_max=problem.t_max,
            s_max=problem.s_max,
            solver=solver,
            solve_seconds=solve_seconds,
            bound=solution.bound,
        )
    starts = left_shift(problem, solution.human, solution.starts)
    picks = tuple(
        sorted(
            (
                Pick(
                    object=problem.ids[i],
                    agent=Agent.HUMAN if i in solution.human else Agent.ROBOT,
                    start=starts[i],
                    end=starts[i] + duration(problem, i, i in solution.human),
                )
                for i in problem.objects
            ),
            key=lambda p: (p.start, p.agent),
        )
    )
    makespan, strain, objective = plan_metrics(problem, picks)
    bound = solution.bound
    if solution.status == Status.OPTIMAL:
        bound = objective
    elif bound is not None:
        bound = min(bound, objective)
    return Schedule(
        status=solution.status,
        objective=objective,
        makespan=makespan,
        strain=strain,
        t_max=problem.t_max,
        s_max=problem.s_max,
        solver=solver,
        solve_seconds=solve_seconds,
        bound=bound,
        picks=picks,
    )
