"""The decomposition is exact: its master bounds the optimum, and it agrees with the full search."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ortools.sat.python import cp_model

from cokitting.model import Status
from cokitting.scheduling import build_problem, check
from cokitting.scheduling.cpsat import CpSatOptions, solve_cpsat
from cokitting.scheduling.cpsat.model import Master
from cokitting.scheduling.cpsat.search import plan_value
from cokitting.scheduling.generate import random_instance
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
