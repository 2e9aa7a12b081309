"""The decoder turns any assignment into a valid plan (or refuses it), keeping the packing
order, places the two agents in time order together, and stops when its time is up."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from assignments import AssignedKit, assigned_kits
from cokitting.model import Instance, KitObject, Status
from cokitting.scheduling import build_problem, check
from cokitting.scheduling.baseline import human_only_solution
from cokitting.scheduling.heuristic import _Decoder, decode, decoded
from cokitting.scheduling.solution import Solution, to_schedule


@settings(max_examples=60, deadline=None)
@given(kit=assigned_kits(), together=st.booleans())
def test_every_assignment_decodes_to_a_valid_plan_or_none(kit: AssignedKit, together: bool) -> None:
    instance, problem, human = kit
    robot = frozenset(problem.objects) - human
    for order in _Decoder(problem).orders:
        plan = decode(problem, [j for j in order if j in human], robot, together=together)
        if plan is None:
            continue
        assert plan.human == human
        schedule = to_schedule(problem, Solution(Status.FEASIBLE, plan.human, plan.starts))
        verdict = check(instance, schedule)
        assert verdict.ok, (verdict.violations, instance.to_json())
        for i, j in problem.precedence:
            end = plan.starts[i] + (
                problem.human_duration[i] if i in human else problem.robot_duration[i]
            )
            assert end <= plan.starts[j] + 1e-9


def test_the_robot_works_before_the_pick_the_human_waits_for() -> None:
    """A robot pick that must come before a late human pick does not hold back the robot's
    other work: the robot makes its picks on the right while the human starts on the left."""

    def obj(object_id: str, x: float, robot: float | None, *before: str) -> KitObject:
        return KitObject(
            id=object_id,
            x=x,
            human_duration=5.0,
            robot_duration=robot,
            strain=3,
            robot_can_pick=robot is not None,
            before=before,
        )

    objects = (
        obj("A", 0.0, 6.0, "H3"),  # at the far left: only while the human is not picking
        obj("H1", 0.2, None),
        obj("H2", 0.4, None),
        obj("H3", 0.6, None),
        obj("R1", 1.5, 6.0),
        obj("R2", 1.4, 6.0),
    )
    instance = Instance(objects=objects, alpha=1.0, box_change_time=5.0, first=True)
    problem = build_problem(instance)
    index = {object_id: i for i, object_id in enumerate(problem.ids)}
    human = frozenset(index[h] for h in ("H1", "H2", "H3"))
    robot = frozenset(problem.objects) - human
    plan = decode(problem, [index[h] for h in ("H1", "H2", "H3")], robot)
    assert plan is not None
    starts = {object_id: plan.starts[index[object_id]] for object_id in problem.ids}
    assert starts["R1"] + 6.0 <= starts["A"] and starts["R2"] + 6.0 <= starts["A"]
    assert starts["A"] + 6.0 <= starts["H3"]
    assert max(starts["H3"] + 5.0, starts["A"] + 6.0) == pytest.approx(26.0)


def test_the_decoder_stops_when_its_time_is_up() -> None:
    objects = tuple(
        KitObject(id=str(k), x=0.5, human_duration=2.0, robot_duration=3.0, strain=5)
        for k in range(60)
    )  # every pick crosses every other: the decoder's slowest case
    problem = build_problem(Instance(objects=objects, alpha=0.8, box_change_time=5.0, first=True))
    robot = frozenset(range(0, 60, 2))
    human = frozenset(problem.objects) - robot
    assert decode(problem, sorted(human), robot) is not None
    assert decode(problem, sorted(human), robot, stop=0.0) is None  # a time long gone
    assert decoded(problem, human, stop=0.0) == human_only_solution(problem)
