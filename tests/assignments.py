"""Random assignments of a kit's objects, for the tests of what plans an assignment."""

from __future__ import annotations

import random

from cokitting.scheduling.problem import Problem


def random_assignment(problem: Problem, rng: random.Random, share: float) -> frozenset[int]:
    """The objects the human takes: those the robot may not, and each other one it may
    take with probability ``share``."""
    return frozenset(
        i
        for i in problem.objects
        if not problem.may_take(i, False) or (problem.may_take(i, True) and rng.random() < share)
    )
