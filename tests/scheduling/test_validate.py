"""The validator catches a break of every constraint, and recomputes the figures."""

from __future__ import annotations

import json
from collections.abc import Callable

import pytest

from cokitting.examples import example_instance
from cokitting.model import Agent, Instance, Pick, Schedule, Status, parse_instance
from cokitting.scheduling import check, solve

FIRST = example_instance("kit8.json")
REPLAN = example_instance("kit8-replan.json")


def mutate(schedule: Schedule, change: Callable[[list[Pick]], list[Pick]]) -> Schedule:
    return schedule.model_copy(update={"picks": tuple(change(list(schedule.picks)))})


def shift(picks: list[Pick], object_id: str, by: float) -> list[Pick]:
    return [
        p.model_copy(update={"start": p.start + by, "end": p.end + by})
        if p.object == object_id
        else p
        for p in picks
    ]


def reassign(picks: list[Pick], object_id: str, agent: Agent) -> list[Pick]:
    return [p.model_copy(update={"agent": agent}) if p.object == object_id else p for p in picks]


@pytest.fixture(scope="module")
def plan() -> Schedule:
    return solve(FIRST)


def test_an_optimal_plan_is_valid(plan: Schedule) -> None:
    verdict = check(FIRST, plan)
    assert verdict.ok
    assert verdict.makespan == pytest.approx(plan.makespan)
    assert verdict.strain == plan.strain
    assert verdict.objective == pytest.approx(plan.objective)


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda ps: reassign(ps, "31", Agent.ROBOT), "constraint 1"),
        (lambda ps: ps[:-1], "never picked"),
        (lambda ps: [*ps, ps[0]], "more than once"),
        (lambda ps: [*ps, ps[0].model_copy(update={"object": "99"})], "unknown object"),
        (lambda ps: [p.model_copy(update={"end": p.end + 1}) for p in ps], "lasts"),
        (lambda ps: shift(ps, "3", -10.0), "constraint 4"),
    ],
)
def test_broken_plans_are_caught(
    plan: Schedule, change: Callable[[list[Pick]], list[Pick]], expected: str
) -> None:
    verdict = check(FIRST, mutate(plan, change))
    assert not verdict.ok
    assert any(expected in v for v in verdict.violations), verdict.violations


def test_overlap_crossing_and_continuity_are_caught(plan: Schedule) -> None:
    human = plan.picks_of(Agent.HUMAN)
    robot = plan.picks_of(Agent.ROBOT)
    # The human's second pick moved onto the first: constraint 3.
    overlapping = mutate(
        plan, lambda ps: shift(ps, human[1].object, human[0].start - human[1].start)
    )
    assert any("constraint 3" in v for v in check(FIRST, overlapping).violations)
    # A robot pick moved onto a human pick to its right: constraint 2.
    r = min(robot, key=lambda p: FIRST.object(p.object).x)
    h = max(human, key=lambda p: FIRST.object(p.object).x)
    crossing = mutate(plan, lambda ps: shift(ps, r.object, h.start - r.start))
    assert any("constraint 2" in v for v in check(FIRST, crossing).violations)
    # The human's last pick delayed: constraint 7 (and the figures no longer match).
    late = mutate(plan, lambda ps: shift(ps, human[-1].object, 30.0))
    violations = check(FIRST, late).violations
    assert any("constraint 7" in v for v in violations)
    assert any("reported makespan" in v for v in violations)


def test_reported_figures_must_match(plan: Schedule) -> None:
    wrong = plan.model_copy(update={"objective": 0.1, "t_max": 1.0})
    violations = check(FIRST, wrong).violations
    assert any("reported objective" in v for v in violations)
    assert any("t_max" in v for v in violations)


def test_rescheduling_constraints_5_and_6() -> None:
    plan = solve(REPLAN)
    assert check(REPLAN, plan).ok
    assert REPLAN.robot_x is not None
    waiting = next(
        p for p in plan.picks_of(Agent.HUMAN) if REPLAN.object(p.object).x >= REPLAN.robot_x
    )
    early = mutate(plan, lambda ps: shift(ps, waiting.object, -waiting.start))
    assert any("constraint 5" in v for v in check(REPLAN, early).violations)


def test_infeasible_is_never_true() -> None:
    claim = Schedule(
        status=Status.INFEASIBLE,
        objective=None,
        makespan=None,
        strain=None,
        t_max=83.0,
        s_max=53.0,
        solver="x",
        solve_seconds=0.0,
    )
    assert any("always feasible" in v for v in check(FIRST, claim).violations)


def with_objects(instance: Instance, **changes: dict[str, object]) -> Instance:
    """The instance with some objects changed (by id), validated again."""
    data = json.loads(instance.to_json())
    for o in data["objects"]:
        o.update(changes.get(o["id"], {}))
    return parse_instance(data)


def test_a_broken_packing_order_is_caught(plan: Schedule) -> None:
    first, second = plan.picks_of(Agent.HUMAN)[:2]
    ordered = with_objects(FIRST, **{second.object: {"before": [first.object]}})
    violations = check(ordered, plan).violations
    assert any(
        f"packing order: {first.object!r} starts" in v and f"before {second.object!r}" in v
        for v in violations
    ), violations
    assert check(ordered, solve(ordered)).ok


def test_a_broken_pin_is_caught(plan: Schedule) -> None:
    robot = plan.picks_of(Agent.ROBOT)[0].object
    pinned = with_objects(FIRST, **{robot: {"agent": "human"}})
    assert any(
        f"pin: {robot!r} is pinned to the human" in v for v in check(pinned, plan).violations
    )
    answer = solve(pinned)
    assert check(pinned, answer).ok and answer.pick(robot).agent == Agent.HUMAN


def test_a_pick_that_follows_the_pick_under_way_waits_for_it() -> None:
    plan = solve(REPLAN)
    early = min(plan.picks, key=lambda p: p.start)
    assert REPLAN.robot_remaining is not None and early.start < REPLAN.robot_remaining
    after_robot = REPLAN.model_copy(update={"robot_task_before": (early.object,)})
    assert any(
        "before the robot's pick under way ends" in v for v in check(after_robot, plan).violations
    )
    answer = solve(after_robot)
    assert check(after_robot, answer).ok
    assert answer.pick(early.object).start >= REPLAN.robot_remaining - 1e-9


def test_the_human_may_wait_for_the_robot_picks_that_must_come_first() -> None:
    instance = parse_instance(
        {
            "objects": [
                {
                    "id": "r",
                    "x": 1.5,
                    "human_duration": 9,
                    "robot_duration": 3,
                    "strain": 9,
                    "agent": "robot",
                    "before": ["h"],
                },
                {"id": "h", "x": 0.2, "human_duration": 4, "strain": 1, "robot_can_pick": False},
            ],
            "alpha": 0.5,
            "box_change_time": 2,
            "first": False,
            "human_remaining": 0,
            "robot_remaining": 0,
            "human_x": 0,
            "robot_x": 1.6,
        }
    )
    plan = solve(instance)
    assert plan.status == Status.OPTIMAL and check(instance, plan).ok
    assert [(p.object, p.start) for p in plan.picks] == [("r", 0.0), ("h", 3.0)]
    late = mutate(plan, lambda ps: shift(ps, "h", 1.0))
    assert any("constraint 7" in v for v in check(instance, late).violations)
