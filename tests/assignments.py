"""Kits with random assignments of their objects, for the tests of what plans an assignment."""

from __future__ import annotations

import random

from hypothesis import strategies as st

from cokitting.model import Instance
from cokitting.scheduling import build_problem
from cokitting.scheduling.generate import FAMILIES, Family, family_instance
from cokitting.scheduling.problem import Problem

AssignedKit = tuple[Instance, Problem, frozenset[int]]


def random_assignment(problem: Problem, rng: random.Random, share: float) -> frozenset[int]:
    """The objects the human takes: those the robot may not, and each other one it may
    take with probability ``share``."""
    return frozenset(
        i
        for i in problem.objects
        if not problem.may_take(i, False) or (problem.may_take(i, True) and rng.random() < share)
    )


@st.composite
def assigned_kits(draw: st.DrawFn, most: int = 16) -> AssignedKit:
    """A kit of up to ``most`` objects of any family (a packing order three times as often
    as each other family), its problem, and the objects a random assignment gives the human."""
    seed = draw(st.integers(0, 2**31))
    n = draw(st.integers(1, most))
    family = draw(st.sampled_from([*FAMILIES, Family.PACKING, Family.PACKING]))
    share = draw(st.floats(0.0, 1.0))
    instance = family_instance(family, random.Random(seed), n)
    problem = build_problem(instance)
    return instance, problem, random_assignment(problem, random.Random(seed), share)
