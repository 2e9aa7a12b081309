"""Plans made in time order are valid plans of their assignment (or refused), keep the
packing order, and the best of many is no worse than the greedy rules' and repeatable."""

from __future__ import annotations

import math
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from assignments import AssignedKit, assigned_kits, random_assignment
from cokitting.model import Status
from cokitting.scheduling import build_problem, check
from cokitting.scheduling.generate import Family, family_instance
from cokitting.scheduling.generation import (
    GREEDY,
    SPATIAL,
    Rule,
    generated,
    planned,
    sampled,
)
from cokitting.scheduling.solution import plan_objective, to_schedule


@settings(max_examples=60, deadline=None)
@given(kit=assigned_kits(), rule=st.builds(Rule, st.booleans(), st.just(SPATIAL), st.booleans()))
def test_every_rule_makes_a_valid_plan_of_the_assignment_or_none(
    kit: AssignedKit, rule: Rule
) -> None:
    instance, problem, human = kit
    rng = random.Random(0)
    plan = generated(problem, human, rule, rng)
    if plan is None:
        return
    assert plan.human == human and plan.status == Status.FEASIBLE
    verdict = check(instance, to_schedule(problem, plan))
    assert verdict.ok, (verdict.violations, instance.to_json())


def test_the_best_of_many_plans_is_no_worse_than_the_greedy_ones_and_repeats() -> None:
    instance = family_instance(Family.PACKING, random.Random(7), 24)
    problem = build_problem(instance)
    human = random_assignment(problem, random.Random(7), 0.5)
    best = sampled(problem, human, math.inf, samples=40)
    assert best is not None and best == sampled(problem, human, math.inf, samples=40)
    greedy = [generated(problem, human, rule) for rule in GREEDY]
    assert all(
        plan_objective(problem, best) <= plan_objective(problem, plan) + 1e-12
        for plan in greedy
        if plan is not None
    )
    assert check(instance, to_schedule(problem, best)).ok


def test_plans_stop_when_their_time_is_up() -> None:
    instance = family_instance(Family.PACKING, random.Random(3), 30)
    problem = build_problem(instance)
    human = random_assignment(problem, random.Random(3), 0.5)
    assert generated(problem, human, GREEDY[0], stop=0.0) is None  # a time long gone
    assert sampled(problem, human, stop=0.0) is None
    assert planned(problem, human, stop=0.0) is None


def test_a_planned_assignment_is_the_polished_best_of_its_plans() -> None:
    instance = family_instance(Family.PACKING, random.Random(11), 30)
    problem = build_problem(instance)
    human = random_assignment(problem, random.Random(11), 0.5)
    best = sampled(problem, human, math.inf)
    plan = planned(problem, human, math.inf)
    assert best is not None and plan is not None
    assert plan_objective(problem, plan) <= plan_objective(problem, best) + 1e-12
    assert check(instance, to_schedule(problem, plan)).ok
