"""The large-neighbourhood search and the master's polished plans keep every rule: the
objects left out of a neighbourhood keep their agent and order, plans stay valid and the
packing order kept, and the search never makes the best plan worse."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from ortools.sat.python import cp_model

from cokitting.model import Instance, Status
from cokitting.scheduling import build_problem, check
from cokitting.scheduling.cpsat import DEFAULT_OPTIONS, solve_cpsat
from cokitting.scheduling.cpsat import search as search_module
from cokitting.scheduling.cpsat.model import FullModel, Layout
from cokitting.scheduling.cpsat.search import (
    _NEIGHBOURHOODS,
    MASTER_POLISH_FROM,
    NEIGHBOURHOOD_STALL,
    _read,
    _Search,
    plan_value,
)
from cokitting.scheduling.deadline import Deadline
from cokitting.scheduling.generate import FAMILIES, Family, family_instance
from cokitting.scheduling.heuristic import heuristic_solution
from cokitting.scheduling.problem import Problem
from cokitting.scheduling.solution import to_schedule


def _from_the_heuristic(
    family: Family, seed: int, n: int, seconds: float
) -> tuple[Instance, Problem, FullModel, _Search]:
    """A kit of ``family``, its full model, and a search of ``seconds`` holding the
    heuristic's plan."""
    instance = family_instance(family, random.Random(seed), n)
    problem = build_problem(instance)
    full = FullModel(problem, DEFAULT_OPTIONS, Layout.of(problem))
    search = _Search(problem, DEFAULT_OPTIONS, Deadline.after(seconds))
    search.offer(heuristic_solution(problem))
    return instance, problem, full, search


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    n=st.integers(2, 12),
    family=st.sampled_from(FAMILIES),
    kind=st.integers(0, len(_NEIGHBOURHOODS) - 1),
    size=st.integers(1, 8),
)
def test_a_neighbourhood_keeps_the_others_agents_and_order(
    seed: int, n: int, family: Family, kind: int, size: int
) -> None:
    instance, problem, full, search = _from_the_heuristic(family, seed, n, 60)
    assert search.plan is not None
    human, starts = search._ticks(search.plan)
    free = _NEIGHBOURHOODS[kind](problem, starts, size, random.Random(seed))
    assert len(free) == min(size, n) and free <= set(problem.objects)
    model = full.around(human, starts, free)
    full.add_hint(to_schedule(problem, search.plan), True, model)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_time_in_seconds = 30
    assert solver.solve(model) == cp_model.OPTIMAL  # the plan itself is in the neighbourhood
    found = _read(problem, solver, full)
    assert plan_value(problem, found) <= search.value
    assert check(instance, to_schedule(problem, found)).ok
    fixed = [i for i in problem.objects if i not in free]
    for i in fixed:
        assert (i in found.human) == (i in human)
    for by_human in (True, False):
        mine = [i for i in fixed if (i in human) == by_human]
        before = sorted(mine, key=starts.__getitem__)
        assert sorted(mine, key=found.starts.__getitem__) == before


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(10, 16), family=st.sampled_from(FAMILIES))
def test_the_neighbourhood_search_never_makes_the_plan_worse(
    seed: int, n: int, family: Family
) -> None:
    instance, problem, full, search = _from_the_heuristic(family, seed, n, 0.3)
    start = search.value
    search.neighbourhoods(full, 1.0)
    assert search.plan is not None and search.value <= start
    schedule = to_schedule(problem, search.plan)
    assert check(instance, schedule).ok


@settings(max_examples=4, deadline=None)
@given(seed=st.integers(0, 2**31), family=st.sampled_from([Family.PACKING, Family.PINNED]))
def test_large_kits_cut_short_keep_the_packing_order_and_pins(seed: int, family: Family) -> None:
    instance = family_instance(family, random.Random(seed), MASTER_POLISH_FROM + 2)
    problem = build_problem(instance)
    schedule = to_schedule(problem, solve_cpsat(problem, 0.3))
    assert schedule.status in (Status.OPTIMAL, Status.FEASIBLE)
    verdict = check(instance, schedule)
    assert verdict.ok, verdict.violations
    pins = {o.id: o.agent for o in instance.objects if o.agent is not None}
    assert all(schedule.pick(i).agent == agent for i, agent in pins.items())
    ends = {p.object: p.end for p in schedule.picks}
    for o in instance.objects:
        for later in o.before:
            assert ends[o.id] <= schedule.pick(later).start + 1e-9


def test_the_neighbourhood_search_gives_up_after_its_steps_without_a_better_plan(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    instance = family_instance(Family.PACKING, random.Random(3), 12)
    problem = build_problem(instance)
    optimum = solve_cpsat(problem, 60)
    assert optimum.status == Status.OPTIMAL
    full = FullModel(problem, DEFAULT_OPTIONS, Layout.of(problem))
    search = _Search(problem, DEFAULT_OPTIONS, Deadline.after(600))
    search.offer(optimum)  # nothing better exists, but the search does not know it
    steps = []
    solver_of = search_module._solver

    def counted(*args: object, **kwargs: object) -> cp_model.CpSolver:
        steps.append(1)
        return solver_of(*args, **kwargs)

    monkeypatch.setattr(search_module, "_solver", counted)
    monkeypatch.setattr(search_module, "NEIGHBOURHOOD_MOST", 600.0)  # only the stall stops it
    search.neighbourhoods(full, 1.0)
    assert len(steps) == NEIGHBOURHOOD_STALL
    assert search.value == plan_value(problem, optimum)
