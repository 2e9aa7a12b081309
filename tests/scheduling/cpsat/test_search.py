"""The decomposition is exact: its master bounds the optimum, and it agrees with the full search;
its bound checks say the same in time order or not, with or without the strong propagation."""

from __future__ import annotations

import random

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from ortools.sat.python import cp_model

from cokitting.model import Status
from cokitting.scheduling import build_problem, check
from cokitting.scheduling.cpsat import CpSatOptions, solve_cpsat
from cokitting.scheduling.cpsat.model import FullModel, Layout, Master
from cokitting.scheduling.cpsat.search import _Search, plan_value
from cokitting.scheduling.deadline import Deadline
from cokitting.scheduling.generate import Family, family_instance, random_instance
from cokitting.scheduling.solution import to_schedule


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(1, 12), first=st.booleans())
def test_the_master_never_cuts_off_the_optimum(seed: int, n: int, first: bool) -> None:
    problem = build_problem(random_instance(random.Random(seed), n, first=first))
    exact = solve_cpsat(problem, 30, options=CpSatOptions(decomposition=False))
    assert exact.status == Status.OPTIMAL
    master = Master(problem, CpSatOptions())
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    assert solver.solve(master.model) == cp_model.OPTIMAL
    assert solver.objective_value <= plan_value(problem, exact) + 1e-6  # a float objective


@pytest.mark.parametrize("seed", range(12))
def test_decomposition_and_full_search_agree(seed: int) -> None:
    instance = random_instance(random.Random(seed), 10 + seed % 6, first=seed % 2 == 0)
    problem = build_problem(instance)
    with_master = solve_cpsat(problem, 30)
    without = solve_cpsat(problem, 30, options=CpSatOptions(decomposition=False))
    assert with_master.status == without.status == Status.OPTIMAL
    assert plan_value(problem, with_master) == plan_value(problem, without)
    schedule = to_schedule(problem, with_master)
    assert check(instance, schedule).ok
    assert schedule.bound == pytest.approx(schedule.objective)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(4, 12), family=st.sampled_from(Family))
def test_a_bound_check_in_time_order_or_with_slack_first_is_a_true_bound(
    seed: int, n: int, family: Family
) -> None:
    """In time order first it says what the free search says; with a slack first it may
    say more (no plan within the slack), never more than the assignment's best plan."""
    problem = build_problem(family_instance(family, random.Random(seed), n))
    layout = Layout.of(problem)
    master = Master(problem, CpSatOptions(), layout)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    assert solver.solve(master.model) == cp_model.OPTIMAL
    human = frozenset(i for i in problem.objects if solver.boolean_value(master.human[i]))
    bound = round(solver.objective_value)
    full = FullModel(problem, CpSatOptions(), layout)
    # not when the master split identical objects other than the full model's order would
    assume(solver.solve(full.with_assignment(human)) == cp_model.OPTIMAL)
    best = round(solver.objective_value)
    answers = []
    for time_order, slack in ((0.0, 0.0), (0.5, 0.0), (0.5, 0.02)):
        search = _Search(problem, CpSatOptions(), Deadline.after(20))
        full = FullModel(problem, CpSatOptions(), layout)
        answer = search._meets(
            full, human, bound, search.deadline, time_order=time_order, slack=slack
        )
        answers.append(answer)
        assert bound <= answer <= best
        if answer == bound:  # it met the bound: with a plan of this assignment
            assert search.plan is not None and search.plan.human == human
            assert search.value <= bound
    assert answers[0] == answers[1]


@pytest.mark.parametrize("seed", range(4))
def test_the_strong_propagation_proves_the_same_optimum(seed: int) -> None:
    instance = family_instance(Family.PACKING, random.Random(seed), 12 + 2 * seed)
    problem = build_problem(instance)
    strong = solve_cpsat(problem, 60)
    plain = solve_cpsat(problem, 60, options=CpSatOptions(strong_propagation=False))
    assert strong.status == plain.status == Status.OPTIMAL
    assert plan_value(problem, strong) == plan_value(problem, plain)
    assert check(instance, to_schedule(problem, strong)).ok
