"""A local search that polishes a plan before (and while) the exact search runs.

A plan is two sequences, the human's picks and the robot's, in order. Placing them is
quick: the human picks back to back, each robot pick goes into the first gap after the
robot's previous pick that crosses no human pick (`Placement`). So the search moves one
pick at a time (to another place in its agent's sequence, to the other agent's, or
swaps two picks between the agents) and keeps the first move that improves f, until no
move does or the deadline passes. Moves are tried in a shuffled order from a fixed seed:
the same input gives the same plan, when the search ends before the deadline.

A plan made in time order (`cokitting.scheduling.generation`) has picks of the human
that wait for the robot's, which the two sequences cannot say: `shifted` moves such a plan
as one list of picks in time order instead.
"""

from __future__ import annotations

import bisect
import math
import random
import time
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property

from cokitting.model import Status
from cokitting.scheduling.deadline import Deadline
from cokitting.scheduling.placement import Placement
from cokitting.scheduling.problem import Problem
from cokitting.scheduling.solution import Solution

#: The seed of the order in which moves are tried.
SEED = 0
#: How many places away from where it is a pick may move.
REACH = 8


@dataclass(frozen=True)
class _Sequences:
    """A plan as the local search sees it, with its objective."""

    human: tuple[int, ...]
    robot: tuple[int, ...]
    objective: float
    starts: tuple[float, ...]


class _Sequencer:
    """Places two sequences of picks; knows which picks the packing order puts first."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem

    @cached_property
    def ancestors(self) -> tuple[frozenset[int], ...]:
        """Every object the packing order puts before each object, directly or not."""
        p = self.problem
        result: list[frozenset[int]] = [frozenset()] * p.n
        for i in sorted(p.objects, key=p.rank.__getitem__):
            result[i] = frozenset(p.predecessors[i]).union(*(result[a] for a in p.predecessors[i]))
        return tuple(result)

    def place(self, human: tuple[int, ...], robot: tuple[int, ...]) -> _Sequences | None:
        """The plan of the two sequences, or None if it breaks a rule (the packing order,
        T_max, or the human's waiting that constraint 7 allows)."""
        p = self.problem
        placed = Placement(p)
        ordered = bool(p.precedence)
        next_robot = 0

        def robot_pick() -> bool:
            nonlocal next_robot
            i = robot[next_robot]
            if ordered and any(a not in placed.ends for a in p.predecessors[i]):
                return False
            placed.robot(i)
            next_robot += 1
            return True

        for j in human:
            if ordered:
                for a in self.ancestors[j]:
                    while a not in placed.ends:
                        if next_robot == len(robot) or not robot_pick():
                            return None
                if any(a not in placed.ends for a in p.predecessors[j]):
                    return None
            placed.human(j)
        while next_robot < len(robot):
            if not robot_pick():
                return None
        finished = placed.finished(human)
        if finished is None:
            return None
        objective, starts = finished
        return _Sequences(human, robot, objective, starts)


class _Moves:
    """The moves of one pick of a plan: to another place in its agent's sequence, to the
    other agent's, or a swap with one of the other agent's picks, each within `REACH`
    places of where it is (or of its time, in the other sequence): far moves rarely help,
    and a kit of 200 objects would have some 200 000 of them. They are numbered, so that
    they can be walked in a shuffled order without listing them."""

    def __init__(self, problem: Problem, plan: _Sequences) -> None:
        self.plan = plan
        h, r = len(plan.human), len(plan.robot)
        self.to_robot = [a for a in range(h) if problem.may_take(plan.human[a], False)]
        self.to_human = [a for a in range(r) if problem.may_take(plan.robot[a], True)]
        human_starts = [plan.starts[j] for j in plan.human]
        robot_starts = [plan.starts[i] for i in plan.robot]
        # Where each pick's time falls in the other agent's sequence.
        self.in_robot = [bisect.bisect(robot_starts, plan.starts[j]) for j in plan.human]
        self.in_human = [bisect.bisect(human_starts, plan.starts[i]) for i in plan.robot]
        span = 2 * REACH + 1
        self.kinds = [
            ("human", h * span),
            ("robot", r * span),
            ("to_robot", len(self.to_robot) * span),
            ("to_human", len(self.to_human) * span),
            ("swap", len(self.to_human) * span),
        ]
        self.count = sum(size for _, size in self.kinds)

    def shuffled(self, rng: random.Random) -> Iterator[tuple[tuple[int, ...], tuple[int, ...]]]:
        """The sequences after each move, in an order drawn from ``rng``: an affine walk
        ``start + k * step`` modulo the number of moves, ``step`` prime to it."""
        if not self.count:
            return
        start, step = rng.randrange(self.count), rng.randrange(1, self.count + 1)
        while math.gcd(step, self.count) != 1:
            step += 1
        for k in range(self.count):
            moved = self._apply((start + k * step) % self.count)
            if moved is not None:
                yield moved

    def _apply(self, number: int) -> tuple[tuple[int, ...], tuple[int, ...]] | None:
        """The sequences after move ``number``; None where it leads nowhere."""
        human, robot = list(self.plan.human), list(self.plan.robot)
        h, r = len(human), len(robot)
        span = 2 * REACH + 1
        for kind, size in self.kinds:
            if number >= size:
                number -= size
                continue
            a, offset = divmod(number, span)
            offset -= REACH
            if kind in ("human", "robot"):
                sequence = human if kind == "human" else robot
                b = a + offset
                if offset == 0 or not 0 <= b < len(sequence):
                    return None
                sequence.insert(b, sequence.pop(a))
            elif kind == "to_robot":
                a = self.to_robot[a]
                b = self.in_robot[a] + offset
                if not 0 <= b <= r:
                    return None
                robot.insert(b, human.pop(a))
            elif kind == "to_human":
                a = self.to_human[a]
                b = self.in_human[a] + offset
                if not 0 <= b <= h:
                    return None
                human.insert(b, robot.pop(a))
            else:  # swap a robot pick with a human pick near its time
                a = self.to_human[a]
                b = self.in_human[a] + offset
                if not 0 <= b < h or b not in self.swappable:
                    return None
                robot[a], human[b] = human[b], robot[a]
            return tuple(human), tuple(robot)
        return None

    @cached_property
    def swappable(self) -> frozenset[int]:
        return frozenset(self.to_robot)


@dataclass(frozen=True)
class Polished:
    """The local search's plan, and whether no single move improves it (a local optimum)."""

    plan: Solution
    local_optimum: bool


def improved(problem: Problem, plan: Solution, deadline: Deadline) -> Polished:
    """``plan`` made better by single moves until none helps or the deadline passes."""
    sequencer = _Sequencer(problem)
    order = sorted(problem.objects, key=lambda i: plan.starts[i])
    best = sequencer.place(
        tuple(i for i in order if i in plan.human), tuple(i for i in order if i not in plan.human)
    )
    if best is None:
        return Polished(plan, local_optimum=True)  # not a plan the search can move
    rng = random.Random(SEED)
    local_optimum = False
    while not deadline.passed and not local_optimum:
        local_optimum = True
        for human, robot in _Moves(problem, best).shuffled(rng):
            if deadline.passed:
                local_optimum = False
                break
            candidate = sequencer.place(human, robot)
            if candidate is not None and candidate.objective < best.objective - 1e-12:
                best, local_optimum = candidate, False
                break
    return Polished(Solution(Status.FEASIBLE, frozenset(best.human), best.starts), local_optimum)


def shifted(problem: Problem, plan: Solution, stop: float) -> Solution:
    """``plan`` improved by single moves until none helps or ``stop`` passes: the plan is
    one list of picks in time order, placed in that order, and a move takes a pick up to
    `REACH` places up or down the list, or gives it to the other agent. Placed so, a plan
    made in time order stays as it is (or moves earlier), where the local search's two
    sequences (`improved`) would place it otherwise."""
    order = sorted(problem.objects, key=lambda i: (plan.starts[i], i))
    human = frozenset(plan.human)
    best = _in_list_order(problem, order, human)
    if best is None:
        return plan
    value, starts = best
    moves = [(k, d) for k in range(problem.n) for d in range(-REACH, REACH + 1)]
    random.Random(SEED).shuffle(moves)
    improved = True
    while improved and time.perf_counter() < stop:
        improved = False
        for k, d in moves:
            if time.perf_counter() >= stop:
                break
            moved, agents = list(order), human
            if d == 0:  # to the other agent
                if not problem.may_take(order[k], order[k] not in human):
                    continue
                agents = human ^ {order[k]}
            elif 0 <= k + d < problem.n:
                moved.insert(k + d, moved.pop(k))
            else:
                continue
            found = _in_list_order(problem, moved, agents)
            if found is not None and found[0] < value - 1e-12:
                (value, starts), order, human, improved = found, moved, agents, True
                break
    return Solution(Status.FEASIBLE, human, starts)


def _in_list_order(
    problem: Problem, order: list[int], human: frozenset[int]
) -> tuple[float, tuple[float, ...]] | None:
    """The objective and starts of the picks placed in list order, or None if the list
    breaks the packing order, T_max or constraint 7."""
    placed = Placement(problem)
    for i in order:
        if any(a not in placed.ends for a in problem.predecessors[i]):
            return None
        if i in human:
            placed.human(i)
        else:
            placed.robot(i)
    return placed.finished(human)
