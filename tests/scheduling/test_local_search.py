"""The local search keeps every rule, never makes a plan worse, and is reproducible."""

from __future__ import annotations

import math
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from assignments import AssignedKit, assigned_kits
from cokitting.scheduling import build_problem, check
from cokitting.scheduling.baseline import human_only_solution
from cokitting.scheduling.deadline import Deadline
from cokitting.scheduling.generate import FAMILIES, Family, family_instance
from cokitting.scheduling.generation import GREEDY, generated
from cokitting.scheduling.heuristic import decoded
from cokitting.scheduling.local_search import improved, shifted
from cokitting.scheduling.solution import plan_objective, to_schedule


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 12),
    family=st.sampled_from(FAMILIES),
    first=st.booleans(),
)
def test_a_polished_plan_is_valid_and_no_worse(
    seed: int, n: int, family: Family, first: bool
) -> None:
    instance = family_instance(family, random.Random(seed), n, first=first)
    problem = build_problem(instance)
    start = human_only_solution(problem)
    polished = improved(problem, start, Deadline.after(60)).plan
    verdict = check(instance, to_schedule(problem, polished))
    assert verdict.ok, (verdict.violations, instance.to_json())
    assert plan_objective(problem, polished) <= plan_objective(problem, start) + 1e-12


def test_the_same_plan_polishes_the_same_way() -> None:
    problem = build_problem(family_instance(Family.MIXED, random.Random(1), 14))
    start = human_only_solution(problem)
    first, again = (improved(problem, start, Deadline.after(60)).plan for _ in range(2))
    assert first == again
    assert plan_objective(problem, first) < plan_objective(problem, start)


def test_no_time_no_change() -> None:
    problem = build_problem(family_instance(Family.THESIS, random.Random(2), 10))
    start = human_only_solution(problem)
    same = improved(problem, start, Deadline.after(0)).plan
    assert plan_objective(problem, same) == plan_objective(problem, start)


@settings(max_examples=40, deadline=None)
@given(kit=assigned_kits(most=14), in_time_order=st.booleans())
def test_a_plan_shifted_as_one_list_is_valid_and_no_worse(
    kit: AssignedKit, in_time_order: bool
) -> None:
    """Placed in the order of its starts, any valid plan comes out no later anywhere: the
    polish starts from where the plan is, whoever made it."""
    instance, problem, human = kit
    plan = generated(problem, human, GREEDY[0]) if in_time_order else decoded(problem, human)
    if plan is None:
        return
    polished = shifted(problem, plan, math.inf)
    assert plan_objective(problem, polished) <= plan_objective(problem, plan) + 1e-9
    verdict = check(instance, to_schedule(problem, polished))
    assert verdict.ok, (verdict.violations, instance.to_json())
