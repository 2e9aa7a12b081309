"""A fast plan to start the exact search from.

CP-SAT's bound on this problem is strong; what takes it time on larger kits is finding
good plans. This heuristic supplies one in a few milliseconds:

* a decoder turns an assignment and the human's order into a plan: the human picks back
  to back (constraint 7 leaves a first schedule no idle time anyway) and the robot takes
  its objects earliest-completion-first, each in the first gap between the human picks it
  would cross. With a packing order it tries two ways: both agents placed in time order
  together (a robot pick that must come before a human pick is made when the human needs
  it, after the robot's other work that could end by then), and the human's picks first
  with the robot picks they need; from 30 to 100 objects it also makes the greedy plan
  of the assignment in time order (`cokitting.scheduling.generation`), often far better;
* the search tries every "separating line" (the robot takes what lies right of a rack
  position), with the human going left to right or right to left, then improves the best
  by moving single objects between the agents.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

from cokitting.model import Status
from cokitting.scheduling.baseline import human_only_solution
from cokitting.scheduling.generation import GREEDY, generated, worth_making
from cokitting.scheduling.placement import Placement
from cokitting.scheduling.problem import Problem
from cokitting.scheduling.solution import Solution, plan_objective


@dataclass(frozen=True)
class _Plan:
    objective: float
    human: frozenset[int]
    starts: tuple[float, ...]


def decode(
    problem: Problem,
    human_order: list[int],
    robot: frozenset[int],
    stop: float = math.inf,
    together: bool = True,
) -> _Plan | None:
    """The plan of an assignment, or None if it overruns T_max, makes the human wait longer
    than constraint 7 allows, or is not done by ``stop`` (a ``time.perf_counter`` time).

    ``together``: the agents are placed in time order together: before each human pick,
    the robot makes the picks it can end by the time the human could start it, then those
    the packing order puts first, so that its clock does not jump ahead of work it could
    have done. Otherwise the human's picks are placed first, with only those robot picks
    (the two differ only with a packing order; neither is always better)."""
    placed = Placement(problem)
    queue = _RobotQueue(problem, robot, placed)
    for j in human_order:
        until = max(placed.human_end, problem.human_release[j])
        if together and not queue.advance(until, stop):
            return None
        if problem.precedence:
            for a in _robot_ancestors(problem, j, robot, placed.ends):
                queue.place(a)  # the packing order puts them before the human's pick
        placed.human(j)
        queue.done(j)
    if not queue.advance(math.inf, stop):
        return None
    finished = placed.finished(human_order)
    if finished is None:
        return None
    objective, starts = finished
    return _Plan(objective, frozenset(human_order), starts)


class _RobotQueue:
    """The robot's picks not yet placed, earliest completion first among those whose
    packing-order predecessors are placed. Ends only grow as the robot's clock moves on, so
    an end computed earlier is a lower bound: look again only at the smallest."""

    def __init__(self, problem: Problem, robot: frozenset[int], placed: Placement) -> None:
        self.problem, self.placed = problem, placed
        self.waiting = {i: len(problem.predecessors[i]) for i in robot}
        self.heap = [self._entry(i) for i, w in self.waiting.items() if not w]
        heapq.heapify(self.heap)

    def _entry(self, i: int) -> tuple[float, float, int]:
        return self.placed.robot_end_of(i), -self.problem.robot_duration[i], i

    def done(self, i: int) -> None:
        """``i`` has been placed: its successors wait for one pick less."""
        for j in self.problem.successors[i]:
            if j in self.waiting:
                self.waiting[j] -= 1
                if not self.waiting[j]:
                    heapq.heappush(self.heap, self._entry(j))

    def place(self, i: int) -> None:
        self.placed.robot(i)
        self.done(i)

    def advance(self, until: float, stop: float) -> bool:
        """Place picks while the next one ends by ``until``; False if ``stop`` passes."""
        placed, heap = self.placed, self.heap
        while heap:
            end, key, i = heap[0]
            if i in placed.ends:  # placed since, before a human pick that needed it
                heapq.heappop(heap)
                continue
            if end > until:
                return True
            if time.perf_counter() >= stop:
                return False
            heapq.heappop(heap)
            # The robot cannot end it before its clock plus the pick: a cheap first look.
            least = max(end, placed.robot_end + self.problem.robot_duration[i])
            if heap and least > heap[0][0]:
                heapq.heappush(heap, (least, key, i))
                continue
            fresh = placed.robot_end_of(i)
            if fresh > end:
                heapq.heappush(heap, (fresh, key, i))
                continue
            self.place(i)
        return True


def _robot_ancestors(
    problem: Problem, j: int, robot: frozenset[int], placed: dict[int, float]
) -> list[int]:
    """The robot's picks not yet placed that the packing order puts before ``j``, in order."""
    found: set[int] = set()
    stack = list(problem.predecessors[j])
    while stack:
        a = stack.pop()
        if a in found or a in placed:
            continue
        found.add(a)
        stack.extend(problem.predecessors[a])
    return sorted((a for a in found if a in robot), key=problem.rank.__getitem__)


class _Decoder:
    """The best of the decoder's plans over the human's candidate orders (outside `I^h`
    first, then left to right or right to left, as far as the packing order allows) and,
    with a packing order, both ways of placing the robot and the plan made in time order."""

    def __init__(self, problem: Problem, in_time_order: bool = True) -> None:
        self.problem = problem
        self.in_time_order = in_time_order and worth_making(problem)
        self.orders = [
            problem.topological(lambda j: (j in problem.I_h, problem.x[j])),
            problem.topological(lambda j: (j in problem.I_h, -problem.x[j])),
        ]

    def best(self, human: frozenset[int], stop: float = math.inf) -> _Plan | None:
        robot = frozenset(self.problem.objects) - human
        ways = (True, False) if self.problem.precedence else (True,)
        plans = [
            decode(self.problem, [j for j in o if j in human], robot, stop, together)
            for o in self.orders
            for together in ways
        ]
        if self.in_time_order:
            plans.append(self._in_time_order(human, stop))
        feasible = [p for p in plans if p is not None]
        return min(feasible, key=lambda p: p.objective, default=None)

    def _in_time_order(self, human: frozenset[int], stop: float) -> _Plan | None:
        plan = generated(self.problem, human, GREEDY[0], stop=stop)
        if plan is None:
            return None
        return _Plan(plan_objective(self.problem, plan), plan.human, plan.starts)


def decoded(problem: Problem, human: frozenset[int], stop: float = math.inf) -> Solution:
    """The decoder's plan for a given assignment, or the human-only plan if it does not fit
    or is not done by ``stop`` (a ``time.perf_counter`` time)."""
    plan = _Decoder(problem).best(human, stop)
    if plan is None:
        return human_only_solution(problem)
    return Solution(status=Status.FEASIBLE, human=plan.human, starts=plan.starts)


def heuristic_solution(
    problem: Problem,
    budget_seconds: float = 0.05,
    baseline: Solution | None = None,
    *,
    in_time_order: bool = True,
) -> Solution:
    """A good feasible plan, found within about ``budget_seconds`` (the human-only plan,
    ``baseline`` if given, at least, whatever the budget); ``in_time_order``: where
    `worth_making` says so, assignments are planned in time order too."""
    deadline = time.perf_counter() + budget_seconds
    decoder = _Decoder(problem, in_time_order)
    baseline = human_only_solution(problem) if baseline is None else baseline
    best = _Plan(plan_objective(problem, baseline), baseline.human, baseline.starts)
    must_human = frozenset(i for i in problem.objects if not problem.may_take(i, False))
    must_robot = frozenset(i for i in problem.objects if not problem.may_take(i, True))
    lines = sorted(set(problem.x))
    middle = (len(lines) - 1) / 2
    # From the middle of the rack outwards: if the time runs out, the lines that most often
    # balance the two agents' work have been tried.
    for k in sorted(range(len(lines)), key=lambda k: (abs(k - middle), k)):
        line = lines[k]
        if time.perf_counter() >= deadline:
            break
        human = frozenset(i for i in problem.objects if problem.x[i] < line) | must_human
        plan = decoder.best(human - must_robot, deadline)
        if plan is not None and plan.objective < best.objective:
            best = plan
    improved = True
    movable = [i for i in problem.objects if i not in must_human | must_robot]
    while improved and time.perf_counter() < deadline:
        improved = False
        for i in movable:
            plan = decoder.best(best.human ^ {i}, deadline)
            if plan is not None and plan.objective < best.objective - 1e-12:
                best, improved = plan, True
            if time.perf_counter() >= deadline:
                break
    return Solution(status=Status.FEASIBLE, human=best.human, starts=best.starts)
