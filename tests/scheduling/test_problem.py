"""The shared problem-building step: sets, bounds and time grid of section 4.3."""

from __future__ import annotations

from cokitting.model import Instance, KitObject
from cokitting.scheduling.problem import TimeGrid, build_problem


def kit(**state: object) -> Instance:
    objects = (
        KitObject(id="a", x=0.2, human_duration=4.0, robot_duration=6.0, strain=5),
        KitObject(id="b", x=0.8, human_duration=5.0, robot_duration=12.0, strain=3),
        KitObject(id="c", x=0.8, human_duration=3.5, strain=7, robot_can_pick=False),
    )
    return Instance(objects=objects, alpha=0.5, box_change_time=10.0, **state)  # type: ignore[arg-type]


def test_first_schedule_sets_and_bounds() -> None:
    p = build_problem(kit())
    assert {0} == p.L  # only a is pickable with D^r < T_b
    assert set(p.R) == {(0, 1), (0, 2), (1, 2)}  # robot-pickable i with x_i <= x_j
    assert p.I_h == p.I_r == frozenset()
    # E4: T_max includes the box change for a first schedule.
    assert p.t_max == 6.0 + 12.0 + 3.5 + 10.0
    assert p.s_max == 15.0
    assert p.human_release == (10.0, 10.0, 10.0)
    assert p.robot_release == (10.0, 0.0, 0.0)


def test_rescheduling_sets_follow_positions_and_remaining_times() -> None:
    p = build_problem(
        kit(first=False, human_remaining=0.0, robot_remaining=4.0, human_x=0.5, robot_x=0.8)
    )
    assert p.I_h == {1, 2}  # at or right of the robot, and the human finishes first
    assert p.I_r == frozenset()  # the robot finishes last
    assert p.t_max == 6.0 + 12.0 + 3.5 + 4.0
    assert p.human_release == (0.0, 4.0, 4.0)
    assert p.robot_release == (4.0, 4.0, 4.0)
    q = build_problem(
        kit(first=False, human_remaining=3.0, robot_remaining=1.0, human_x=0.5, robot_x=0.1)
    )
    assert q.I_h == frozenset() and q.I_r == {0}
    assert q.robot_release[0] == 3.0  # waits for the human to leave its area


def test_continuity_bound() -> None:
    p = build_problem(
        kit(first=False, human_remaining=1.0, robot_remaining=4.0, human_x=0.5, robot_x=0.8)
    )
    assert p.continuity_bound(frozenset({0})) == 4.0 + 1.0  # m only
    assert p.continuity_bound(frozenset({1})) == 5.0 + 4.0  # n only
    assert p.continuity_bound(frozenset({0, 1})) == 9.0 + 1.0 + 4.0


def test_time_grid_is_exact_and_coarse() -> None:
    assert TimeGrid.for_values([4.2, 7.5, 10.0]).seconds_per_tick == 0.1
    grid = TimeGrid.for_values([4.0, 6.0, 10.0])
    assert grid.seconds_per_tick == 2.0 and grid.exact
    fine = TimeGrid.for_values([3.14159265])
    assert not fine.exact and fine.seconds_per_tick == 1e-6


def test_weights_order_plans_like_the_objective() -> None:
    p = build_problem(kit())
    w = p.weights
    plans = [(30.0, 8.0), (25.0, 15.0), (40.0, 0.0), (28.5, 3.0)]
    by_f = sorted(plans, key=lambda ts: p.objective(*ts))
    by_w = sorted(
        plans, key=lambda ts: w.time * p.grid.ticks(ts[0]) + w.strain * w.strain_units(ts[1])
    )
    assert by_f == by_w


def test_the_work_after_a_pick_is_its_longest_chain_of_shortest_picks() -> None:
    def obj(object_id: str, human: float, robot: float | None, *before: str) -> KitObject:
        return KitObject(
            id=object_id,
            x=0.5,
            human_duration=human,
            robot_duration=robot,
            strain=3,
            robot_can_pick=robot is not None,
            before=before,
        )

    objects = (
        obj("A", 5.0, 9.0, "B", "C"),
        obj("B", 4.0, 2.0, "D"),  # the robot's 2 s is its shortest
        obj("C", 6.0, None),  # only the human may take it
        obj("D", 3.0, 7.0),
    )
    problem = build_problem(Instance(objects=objects, alpha=0.5, box_change_time=5.0, first=True))
    assert problem.work_after == (6.0, 3.0, 0.0, 0.0)  # A: C (6) beats B then D (2 + 3)
