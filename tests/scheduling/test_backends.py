"""Both backends reach the same optimum, and every schedule passes the validator."""

from __future__ import annotations

import random
import subprocess
import sys

import pytest

from cokitting.model import Agent, Instance, Status
from cokitting.scheduling import BACKENDS, SolverName, check, human_only_plan, solve
from cokitting.scheduling.generate import FAMILIES, Family, family_instance, random_instance

#: Long enough for the MILP to prove a small kit optimal on a loaded machine.
PROOF_LIMIT = 240.0
#: A few hundred random kits of 2-9 objects; fewer of the sizes the thesis's MILP is slow on.
SIZES = {2: 60, 3: 60, 4: 50, 5: 45, 6: 35, 7: 20, 8: 10, 9: 4}


def cross_check_instances(n: int) -> list[Instance]:
    rng = random.Random(2026 + n)
    count = SIZES[n]
    return [random_instance(rng, n, first=k % 2 == 0, alpha=(k % 11) / 10) for k in range(count)]


def test_the_cross_check_covers_the_cases() -> None:
    instances = [i for n in SIZES for i in cross_check_instances(n)]
    assert len(instances) >= 280
    assert {i.first for i in instances} == {True, False}
    assert {i.alpha for i in instances} == {k / 10 for k in range(11)}
    assert any(not o.robot_can_pick for i in instances for o in i.objects)


@pytest.mark.slow
@pytest.mark.timeout(1200)
@pytest.mark.parametrize("n", sorted(SIZES))
def test_backends_agree_on_the_optimum(n: int) -> None:
    assert_backends_agree(cross_check_instances(n), milp_limit=600)


def assert_backends_agree(instances: list[Instance], milp_limit: float) -> None:
    """Both backends prove the same optimum, each with a valid schedule."""
    for instance in instances:
        exact = solve(instance, solver="cpsat", time_limit=30)
        thesis = solve(instance, solver="milp", time_limit=milp_limit)
        for schedule in (exact, thesis):
            assert schedule.status == Status.OPTIMAL, instance.to_json()
            verdict = check(instance, schedule)
            assert verdict.ok, (verdict.violations, instance.to_json())
        assert exact.objective == pytest.approx(thesis.objective, abs=1e-6), instance.to_json()


def test_each_backend_solves_a_kit_exactly(solver: str) -> None:
    instance = random_instance(random.Random(3), 6, first=True, alpha=0.8)
    schedule = solve(instance, solver=solver, time_limit=PROOF_LIMIT)
    assert schedule.status == Status.OPTIMAL
    assert schedule.solver == solver
    assert schedule.bound == pytest.approx(schedule.objective)
    assert check(instance, schedule).ok
    assert schedule.solve_seconds > 0


def test_deterministic_for_the_same_input(solver: str) -> None:
    instance = random_instance(random.Random(4), 7, first=False, alpha=0.6)
    first = solve(instance, solver=solver, time_limit=PROOF_LIMIT)
    again = solve(instance, solver=solver, time_limit=PROOF_LIMIT)
    assert first.picks == again.picks


def test_a_tiny_time_limit_still_answers_honestly(solver: str) -> None:
    instance = random_instance(random.Random(5), 9, first=True, alpha=0.7)
    schedule = solve(instance, solver=solver, time_limit=0.001)
    assert schedule.status in (Status.OPTIMAL, Status.FEASIBLE, Status.UNKNOWN)
    if schedule.solved:
        assert check(instance, schedule).ok
        assert schedule.bound is None or schedule.bound <= schedule.objective + 1e-9


def test_unknown_solver_and_bad_time_limit() -> None:
    instance = random_instance(random.Random(6), 3)
    with pytest.raises(ValueError, match="unknown solver"):
        solve(instance, solver="gurobi")
    with pytest.raises(ValueError, match="time_limit"):
        solve(instance, time_limit=0)


def test_human_only_plan_is_the_baseline() -> None:
    instance = random_instance(random.Random(7), 6, first=True)
    plan = human_only_plan(instance)
    assert check(instance, plan).ok
    assert plan.makespan == pytest.approx(
        instance.box_change_time + sum(o.human_duration for o in instance.objects)
    )
    assert plan.strain == sum(o.strain for o in instance.objects)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_identical_objects_keep_the_optimum(seed: int) -> None:
    """Symmetry breaking among identical objects loses no plan."""
    base = random_instance(random.Random(seed), 4, first=seed % 2 == 0, alpha=seed / 5)
    twins = tuple(o.model_copy(update={"id": o.id + "b"}) for o in base.objects[:3])
    instance = base.model_copy(update={"objects": base.objects + twins})
    exact = solve(instance, solver="cpsat")
    thesis = solve(instance, solver="milp", time_limit=120)
    assert check(instance, exact).ok
    assert exact.objective == pytest.approx(thesis.objective, abs=1e-6)


def test_a_warm_start_keeps_the_optimum(solver: str) -> None:
    """A re-plan started from the plan it replaces reaches the same optimum."""
    rng = random.Random(8)
    for _ in range(3):
        instance = random_instance(rng, 7, first=False)
        cold = solve(instance, solver=solver)
        stale = solve(instance.model_copy(update={"alpha": 1 - instance.alpha}), solver=solver)
        warm = solve(instance, solver=solver, hint=stale)
        assert warm.status == Status.OPTIMAL and check(instance, warm).ok
        assert warm.objective == pytest.approx(cold.objective, abs=1e-9)


#: Kits of every family for the cross-check with the packing order and pins.
FAMILY_KITS = 10


def family_instances(family: Family) -> list[Instance]:
    rng = random.Random(f"cross-check {family}")
    return [
        family_instance(family, rng, 2 + k % 6, first=k % 2 == 0, alpha=(k % 11) / 10)
        for k in range(FAMILY_KITS)
    ]


def test_the_family_cross_check_has_orders_pins_and_task_orders() -> None:
    kits = [i for f in (Family.PACKING, Family.PINNED) for i in family_instances(f)]
    assert sum(bool(o.before) for i in kits for o in i.objects) >= 5
    assert {o.agent for i in kits for o in i.objects} >= {Agent.HUMAN, Agent.ROBOT}
    assert any(i.robot_task_before or i.human_task_before for i in kits)


@pytest.mark.slow
@pytest.mark.timeout(1200)
@pytest.mark.parametrize("family", FAMILIES)
def test_backends_agree_on_every_family(family: Family) -> None:
    assert_backends_agree(family_instances(family), milp_limit=300)


def test_a_warm_start_that_breaks_the_packing_order_is_put_in_order(solver: str) -> None:
    """The plan being replaced knew no order: it is reordered, and the optimum is kept."""
    rng = random.Random(9)
    for _ in range(3):
        ordered = family_instance(Family.PACKING, rng, 6, first=False)
        free = ordered.model_copy(
            update={"objects": tuple(o.model_copy(update={"before": ()}) for o in ordered.objects)}
        )
        stale = solve(free, solver=solver)
        warm = solve(ordered, solver=solver, hint=stale)
        assert warm.status == Status.OPTIMAL and check(ordered, warm).ok
        assert warm.objective == pytest.approx(solve(ordered, solver=solver).objective, abs=1e-9)


def test_a_warm_start_that_breaks_a_pin_is_not_used(solver: str) -> None:
    """The worker pinned an object after the plan was made: the plan is not kept."""
    rng = random.Random(10)
    for _ in range(3):
        free = random_instance(rng, 6, first=False)
        stale = solve(free, solver=solver)
        moved = stale.picks[0]
        other = Agent.HUMAN if moved.agent == Agent.ROBOT else Agent.ROBOT
        if other == Agent.ROBOT and not free.object(moved.object).robot_can_pick:
            continue
        pinned = free.model_copy(
            update={
                "objects": tuple(
                    o.model_copy(update={"agent": other}) if o.id == moved.object else o
                    for o in free.objects
                )
            }
        )
        warm = solve(pinned, solver=solver, hint=stale)
        assert warm.status == Status.OPTIMAL and check(pinned, warm).ok
        assert warm.pick(moved.object).agent == other
        assert warm.objective == pytest.approx(solve(pinned, solver=solver).objective, abs=1e-9)


def test_the_solver_is_named_by_the_enum_or_its_name() -> None:
    instance = random_instance(random.Random(11), 4)
    assert solve(instance, solver=SolverName.CPSAT).solver == "cpsat"
    assert solve(instance, solver="cpsat").solver == "cpsat"
    assert [str(name) for name in BACKENDS] == ["cpsat", "milp"]


def test_highs_is_imported_only_for_the_milp() -> None:
    code = (
        "import sys, cokitting, cokitting.scheduling; print('highspy' in sys.modules); "
        "cokitting.scheduling.backend('milp'); print('highspy' in sys.modules)"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.split() == ["False", "True"]
