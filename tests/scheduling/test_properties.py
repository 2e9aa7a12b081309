"""What must always hold, as hypothesis properties over random kits."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from cokitting.model import Agent, Instance, KitObject
from cokitting.scheduling import build_problem, check, human_only_plan, solve
from cokitting.scheduling.generate import FAMILIES, Family, family_instance, random_instance
from cokitting.scheduling.heuristic import heuristic_solution
from cokitting.scheduling.solution import to_schedule

seeds = st.integers(min_value=0, max_value=2**32 - 1)
sizes = st.integers(min_value=1, max_value=8)
alphas = st.sampled_from([k / 10 for k in range(11)])


def all_pickable(instance: Instance) -> Instance:
    objects = tuple(
        o
        if o.robot_can_pick
        else KitObject(
            id=o.id,
            x=o.x,
            human_duration=o.human_duration,
            robot_duration=round(o.human_duration * 1.5, 1),
            strain=o.strain,
        )
        for o in instance.objects
    )
    return instance.model_copy(update={"objects": objects})


@settings(max_examples=60, deadline=None)
@given(seed=seeds, n=sizes, alpha=alphas, first=st.booleans())
def test_plans_are_valid_and_never_worse_than_the_human_alone(
    seed: int, n: int, alpha: float, first: bool
) -> None:
    instance = random_instance(random.Random(seed), n, first=first, alpha=alpha)
    schedule = solve(instance)
    assert check(instance, schedule).ok
    baseline = human_only_plan(instance)
    assert schedule.objective is not None and baseline.objective is not None
    assert schedule.objective <= baseline.objective + 1e-9
    for pick in schedule.picks:
        if not instance.object(pick.object).robot_can_pick:
            assert pick.agent == Agent.HUMAN


@settings(max_examples=40, deadline=None)
@given(seed=seeds, n=sizes, first=st.booleans())
def test_alpha_zero_spares_the_human_every_pickable_object(seed: int, n: int, first: bool) -> None:
    instance = all_pickable(random_instance(random.Random(seed), n, first=first, alpha=0.0))
    schedule = solve(instance)
    assert schedule.strain == 0
    assert all(p.agent == Agent.ROBOT for p in schedule.picks)


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n=st.integers(min_value=1, max_value=7), first=st.booleans())
def test_alpha_one_minimises_the_makespan(seed: int, n: int, first: bool) -> None:
    instance = random_instance(random.Random(seed), n, first=first, alpha=1.0)
    fastest = solve(instance)
    assert fastest.makespan is not None
    for alpha in (0.0, 0.3, 0.7):
        other = solve(instance.model_copy(update={"alpha": alpha}))
        assert other.makespan is not None
        assert fastest.makespan <= other.makespan + 1e-9
    thesis = solve(instance, solver="milp")
    assert thesis.makespan is not None
    assert abs(fastest.makespan - thesis.makespan) <= 1e-6


@settings(max_examples=40, deadline=None)
@given(seed=seeds, n=sizes)
def test_the_robot_starts_during_the_box_change_only_with_long_picks(seed: int, n: int) -> None:
    instance = random_instance(random.Random(seed), n, first=True)
    for pick in solve(instance).picks:
        if pick.agent == Agent.ROBOT and pick.start < instance.box_change_time - 1e-9:
            duration = instance.object(pick.object).robot_duration
            assert duration is not None and duration >= instance.box_change_time


@settings(max_examples=40, deadline=None)
@given(seed=seeds, n=sizes, first=st.booleans())
def test_the_agents_never_cross(seed: int, n: int, first: bool) -> None:
    instance = random_instance(random.Random(seed), n, first=first)
    schedule = solve(instance)
    for robot in schedule.picks_of(Agent.ROBOT):
        for human in schedule.picks_of(Agent.HUMAN):
            overlap = robot.start < human.end - 1e-9 and human.start < robot.end - 1e-9
            if overlap:
                assert instance.object(robot.object).x > instance.object(human.object).x


families = st.sampled_from(FAMILIES)


@settings(max_examples=60, deadline=None)
@given(seed=seeds, n=sizes, family=families, first=st.booleans())
def test_every_family_gets_valid_plans_that_keep_the_order_and_the_pins(
    seed: int, n: int, family: Family, first: bool
) -> None:
    instance = family_instance(family, random.Random(seed), n, first=first)
    problem = build_problem(instance)
    plans = {
        "solve": solve(instance),
        "heuristic": to_schedule(problem, heuristic_solution(problem)),
        "human-only": human_only_plan(instance),
    }
    for name, schedule in plans.items():
        verdict = check(instance, schedule)
        assert verdict.ok, (name, verdict.violations, instance.to_json())
    assert plans["solve"].objective is not None and plans["heuristic"].objective is not None
    assert plans["solve"].objective <= plans["heuristic"].objective + 1e-9
