"""The executor, fed events by hand: rules (a)-(c), the re-plan triggers, fallbacks, errors."""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from cokitting.execution import (
    BoxChangeDoneNote,
    Cause,
    ChangeBox,
    Command,
    DurationModel,
    ExecutionError,
    Executor,
    ExecutorEvent,
    HumanDone,
    HumanRemaining,
    Kit,
    KitDone,
    KitStarted,
    Lognormal,
    MemoryRecorder,
    Mode,
    RobotDone,
    RobotMoved,
    SetTimer,
    Settings,
    StartPick,
    TimerFired,
)
from cokitting.model import Agent, Instance, KitObject, Pick, Schedule, Status
from cokitting.scheduling import build_problem
from cokitting.scheduling.solution import Solution, to_schedule

TB = 10.0


def obj(id: str, x: float, dh: float, dr: float | None = None, strain: float = 5) -> KitObject:
    return KitObject(
        id=id,
        x=x,
        human_duration=dh,
        robot_duration=dr,
        strain=strain,
        robot_can_pick=dr is not None,
    )


def settings(mode: Mode, remaining: HumanRemaining = HumanRemaining.ZERO) -> Settings:
    return Settings(
        mode=mode,
        alpha=0.8,
        box_change_time=TB,
        robot_home_x=2.0,
        human_remaining=remaining,
        human_durations=DurationModel(cv=0.3),
    )


def plan_in_order(instance: Instance, order: Sequence[tuple[str, Agent]]) -> Schedule:
    """A valid plan with the given assignment and order, each pick as early as it allows."""
    problem = build_problem(instance)
    index = {object_id: i for i, object_id in enumerate(problem.ids)}
    ranked = [(index[o], agent) for o, agent in order if o in index]
    starts = [0.0] * problem.n
    for rank, (i, _) in enumerate(ranked):
        starts[i] = float(rank)
    human = frozenset(i for i, agent in ranked if agent == Agent.HUMAN)
    solution = Solution(status=Status.FEASIBLE, human=human, starts=tuple(starts))
    return to_schedule(problem, solution, "scripted", 0.0)


class Scripted:
    """A planner that follows a fixed order and remembers what it was asked."""

    def __init__(self, *orders: Sequence[tuple[str, Agent]]) -> None:
        self.orders = list(orders)
        self.asked: list[tuple[Instance, Schedule | None]] = []

    def __call__(self, instance: Instance, hint: Schedule | None) -> Schedule:
        self.asked.append((instance, hint))
        order = self.orders[min(len(self.asked), len(self.orders)) - 1]
        return plan_in_order(instance, order)


def starts(commands: Sequence[Command]) -> list[tuple[Agent, str]]:
    return [(c.agent, c.object) for c in commands if isinstance(c, StartPick)]


H, R = Agent.HUMAN, Agent.ROBOT


def test_human_mode_changes_the_box_then_picks_everything_in_order() -> None:
    kit = Kit((obj("a", 0.2, 4.0, 6.0), obj("b", 0.9, 5.0, 7.0)))
    recorder = MemoryRecorder()
    executor = Executor([kit], settings(Mode.HUMAN), recorder=recorder)
    first = executor.feed(KitStarted(0.0))
    assert first == [ChangeBox(0.0, 0, TB)]
    assert starts(executor.feed(HumanDone(TB))) == [(H, "a")]
    assert starts(executor.feed(HumanDone(14.0))) == [(H, "b")]
    done = executor.feed(HumanDone(19.0))
    assert done == [KitDone(19.0, 0, last=True)]
    assert executor.finished
    [record] = recorder.kits
    assert (record.start, record.box_change_end, record.end) == (0.0, TB, 19.0)
    assert [(p.object, p.agent, p.start, p.end) for p in record.picks] == [
        ("a", H, 10.0, 14.0),
        ("b", H, 14.0, 19.0),
    ]
    assert recorder.plans[0].schedule.solver == "human-only"


def test_robot_starts_long_picks_during_the_box_change_but_waits_for_it_on_short_ones() -> None:
    long_pick, short_pick = obj("long", 1.5, 4.0, 12.0), obj("short", 1.2, 4.0, 6.0)
    kit = Kit((long_pick, short_pick, obj("h", 0.2, 4.0)))
    planner = Scripted([("short", R), ("long", R), ("h", H)])  # short first, against rule (b)
    executor = Executor([kit], settings(Mode.OFFLINE), planner=planner)
    assert starts(executor.feed(KitStarted(0.0))) == []  # "short" is in L: it waits
    assert starts(executor.feed(HumanDone(TB))) == [(H, "h"), (R, "short")]

    planner = Scripted([("long", R), ("short", R), ("h", H)])
    executor = Executor([kit], settings(Mode.OFFLINE), planner=planner)
    assert starts(executor.feed(KitStarted(0.0))) == [(R, "long")]


def test_interlock_holds_a_pick_that_would_cross_the_other_agents_pick_under_way() -> None:
    robot_first = obj("r", 0.5, 4.0, 12.0)  # not in L: starts during the box change
    human_later = obj("c", 0.9, 5.0)  # right of the robot: they may not overlap
    kit = Kit((robot_first, human_later))
    # The re-plan (wrongly) has the human start "c" at once, while the robot is still at x=0.5.
    planner = Scripted([("r", R), ("c", H)], [("c", H)])
    recorder = MemoryRecorder()
    executor = Executor([kit], settings(Mode.ONLINE), planner=planner, recorder=recorder)
    assert starts(executor.feed(KitStarted(0.0))) == [(R, "r")]
    assert starts(executor.feed(HumanDone(TB))) == []
    assert starts(executor.feed(RobotDone(12.0))) == [(H, "c")]
    executor.feed(HumanDone(17.0))
    assert executor.finished
    replan = recorder.plans[1]
    assert replan.cause == Cause.BOX_CHANGE_DONE
    assert replan.instance.first is False
    assert replan.instance.human_x == 0.0  # at the box end after the box change
    assert replan.instance.robot_x == 0.5
    assert replan.instance.human_remaining == 0.0
    assert replan.instance.robot_remaining == 2.0


def test_a_plan_that_is_not_a_plan_falls_back_to_the_human_only_plan() -> None:
    kit = Kit((obj("a", 0.2, 4.0, 6.0), obj("b", 0.9, 5.0, 7.0)))

    def unknown(instance: Instance, hint: Schedule | None) -> Schedule:
        return Schedule(
            status=Status.UNKNOWN,
            objective=None,
            makespan=None,
            strain=None,
            t_max=1.0,
            s_max=1.0,
            solver="x",
            solve_seconds=0.0,
        )

    def robot_only_some(instance: Instance, hint: Schedule | None) -> Schedule:
        picks = (Pick(object="a", agent=R, start=0.0, end=6.0),)  # "b" is missing
        return unknown(instance, hint).model_copy(
            update={"status": Status.FEASIBLE, "picks": picks}
        )

    for planner in (unknown, robot_only_some):
        recorder = MemoryRecorder()
        executor = Executor([kit], settings(Mode.OFFLINE), planner=planner, recorder=recorder)
        executor.feed(KitStarted(0.0))
        [plan] = recorder.plans
        assert plan.fallback
        assert plan.schedule.solver == "human-only"
        assert [e.kind for e in recorder.notes].count(ExecutorEvent.FALLBACK) == 1


def robot_blocked_kit() -> Kit:
    # The human picks "h" at x=1.0; the robot's next pick "r" at x=0.8 crosses it.
    return Kit((obj("h", 1.0, 5.0), obj("r", 0.8, 30.0, 8.0)))


@pytest.mark.parametrize("remaining", list(HumanRemaining))
def test_robot_replans_when_the_late_human_blocks_its_next_pick(
    remaining: HumanRemaining,
) -> None:
    planner = Scripted([("h", H), ("r", R)])
    recorder = MemoryRecorder()
    executor = Executor([robot_blocked_kit()], settings(Mode.ONLINE, remaining), planner, recorder)
    executor.feed(KitStarted(0.0))
    after_box = executor.feed(HumanDone(TB))
    assert starts(after_box) == [(H, "h")]
    # The robot is idle and blocked; the human is not late before t = 15: look again then.
    assert SetTimer(TB, 15.0) in after_box
    assert [p.cause for p in recorder.plans] == [Cause.KIT_START, Cause.BOX_CHANGE_DONE]
    late = executor.feed(TimerFired(15.0))
    plans = recorder.plans
    assert [p.cause for p in plans][-1] == Cause.ROBOT_BLOCKED
    replan = plans[-1].instance
    assert [o.id for o in replan.objects] == ["r"]
    assert replan.human_x == 1.0
    assert replan.robot_remaining == 0.0
    assert starts(late) == []  # the interlock still holds the robot
    if remaining == HumanRemaining.ZERO:
        assert replan.human_remaining == 0.0
        assert not any(isinstance(c, SetTimer) for c in late)
    else:
        expected = DurationModel(cv=0.3).expected_remaining(5.0, 5.0)
        assert replan.human_remaining == pytest.approx(expected, abs=1e-3)
        assert replan.human_remaining >= expected
        assert SetTimer(15.0, 15.0 + replan.human_remaining) in late
    assert starts(executor.feed(HumanDone(17.0))) == [(R, "r")]
    assert executor.feed(RobotDone(25.0)) == [KitDone(25.0, 0, last=True)]


def test_no_replan_loop_at_the_same_instant() -> None:
    planner = Scripted([("h", H), ("r", R)])
    recorder = MemoryRecorder()
    executor = Executor([robot_blocked_kit()], settings(Mode.ONLINE), planner, recorder)
    executor.feed(KitStarted(0.0))
    executor.feed(HumanDone(TB))
    executor.feed(TimerFired(16.0))
    executor.feed(TimerFired(16.0))
    causes = [p.cause for p in recorder.plans]
    assert causes.count(Cause.ROBOT_BLOCKED) == 1


def test_offline_mode_never_replans() -> None:
    planner = Scripted([("h", H), ("r", R)])
    recorder = MemoryRecorder()
    executor = Executor([robot_blocked_kit()], settings(Mode.OFFLINE), planner, recorder)
    executor.feed(KitStarted(0.0))
    commands = executor.feed(HumanDone(TB))
    assert not any(isinstance(c, SetTimer) for c in commands)
    executor.feed(HumanDone(20.0))
    executor.feed(RobotDone(28.0))
    assert executor.finished
    assert len(recorder.plans) == 1


def test_replans_get_the_previous_plan_as_a_hint_on_their_own_clock() -> None:
    kit = Kit((obj("a", 0.2, 4.0, 9.0), obj("b", 0.6, 4.0), obj("c", 1.4, 4.0, 11.0)))
    planner = Scripted([("c", R), ("a", H), ("b", H)])
    executor = Executor([kit], settings(Mode.ONLINE), planner)
    executor.feed(KitStarted(0.0))
    executor.feed(HumanDone(TB))
    instance, hint = planner.asked[1]
    assert {o.id for o in instance.objects} == {"a", "b"}
    assert hint is not None
    assert {p.object for p in hint.picks} == {"a", "b"}
    assert hint.pick("a").start == pytest.approx(0.0)  # planned at 10 s, now 10 s
    assert hint.pick("b").start == pytest.approx(4.0)


def test_a_reported_robot_position_is_used_at_the_next_replan() -> None:
    kit = Kit((obj("a", 0.2, 4.0), obj("b", 0.6, 4.0)))
    planner = Scripted([("a", H), ("b", H)])
    executor = Executor([kit], settings(Mode.ONLINE), planner)
    executor.feed(KitStarted(0.0))
    executor.feed(RobotMoved(3.0, 1.75))
    executor.feed(HumanDone(TB))
    instance, _ = planner.asked[1]
    assert instance.robot_x == 1.75


def test_a_replan_during_a_robot_pick_takes_the_robot_at_its_object() -> None:
    """The flange on its way out is right of the object it goes to: the re-plan must keep
    the worker off the objects the pick under way will cross, as the interlock does."""
    kit = Kit((obj("a", 0.2, 4.0), obj("r", 0.7, 4.0, 12.0), obj("b", 1.0, 4.0)))
    planner = Scripted([("r", R), ("a", H), ("b", H)])
    executor = Executor([kit], settings(Mode.ONLINE), planner)
    executor.feed(KitStarted(0.0))  # the robot starts r at once (r is not in L)
    executor.feed(RobotMoved(3.0, 1.4))
    executor.feed(HumanDone(TB))
    instance, _ = planner.asked[1]
    assert instance.robot_remaining == pytest.approx(2.0)
    assert instance.robot_x == 0.7
    executor.feed(RobotMoved(10.5, 0.4))  # a flange left of its object counts where it is
    executor.feed(HumanDone(14.0))
    instance, _ = planner.asked[2]
    assert instance.robot_x == 0.4


def test_kits_follow_one_another_and_carry_the_robot_position() -> None:
    kit = Kit((obj("a", 0.2, 4.0), obj("r", 1.5, 4.0, 12.0)))
    planner = Scripted([("r", R), ("a", H)])
    recorder = MemoryRecorder()
    executor = Executor([kit, kit], settings(Mode.ONLINE), planner, recorder)
    executor.feed(KitStarted(0.0))
    executor.feed(HumanDone(TB))
    executor.feed(RobotDone(12.0))
    assert executor.feed(HumanDone(14.0)) == [KitDone(14.0, 0, last=False)]
    assert not executor.finished
    executor.feed(KitStarted(14.0))
    assert executor.kit == 1
    executor.feed(HumanDone(24.0))
    second_kit_replan = recorder.plans[-1].instance
    assert second_kit_replan.robot_x == 1.5
    assert second_kit_replan.human_x == 0.0


@pytest.mark.parametrize(
    ("events", "message"),
    [
        ([HumanDone(1.0)], "no task"),
        ([KitStarted(0.0), RobotDone(1.0)], "no pick"),
        ([KitStarted(5.0), HumanDone(4.0)], "older"),
        ([KitStarted(0.0), KitStarted(1.0)], "still under way"),
    ],
)
def test_events_that_do_not_fit_the_state_are_refused(
    events: list[KitStarted | HumanDone | RobotDone], message: str
) -> None:
    kit = Kit((obj("a", 0.2, 4.0),))
    executor = Executor([kit], settings(Mode.HUMAN))
    with pytest.raises(ExecutionError, match=message):
        for event in events:
            executor.feed(event)


def test_a_finished_run_takes_no_more_kits() -> None:
    kit = Kit((obj("a", 0.2, 4.0),))
    executor = Executor([kit], settings(Mode.HUMAN))
    executor.feed(KitStarted(0.0))
    executor.feed(HumanDone(TB))
    executor.feed(HumanDone(14.0))
    assert executor.finished
    assert executor.feed(TimerFired(20.0)) == []
    with pytest.raises(ExecutionError, match="done"):
        executor.feed(KitStarted(20.0))


def test_a_kit_holds_each_object_once() -> None:
    with pytest.raises(ValueError, match="once"):
        Kit((obj("a", 0.2, 4.0), obj("a", 0.4, 4.0)))
    with pytest.raises(ValueError, match="at least one"):
        Kit(())


def test_inputs_are_recorded_as_fed_before_what_they_lead_to() -> None:
    """The run log's replay rests on this: each input is recorded before its consequences,
    and of the robot's position reports only the last one before another input."""
    kit = Kit((obj("a", 0.2, 4.0), obj("b", 1.2, 5.0, 7.0)))
    recorder = MemoryRecorder()
    planner = Scripted([("b", R), ("a", H)])
    executor = Executor([kit], settings(Mode.ONLINE), planner=planner, recorder=recorder)
    executor.feed(KitStarted(0.0))
    for step in range(50):  # the live robot reports its flange ten times a second
        executor.feed(RobotMoved(0.1 * step, 2.0 - 0.01 * step))
    executor.feed(HumanDone(TB))
    assert [(r.kit, r.event) for r in recorder.inputs] == [
        (0, KitStarted(0.0)),
        (0, RobotMoved(4.9, 2.0 - 0.49)),
        (0, HumanDone(TB)),
    ]
    fed = recorder.records.index(recorder.inputs[-1])
    assert isinstance(recorder.records[fed + 1], BoxChangeDoneNote)  # what followed it


class Doubled:
    """Estimates that plan every pick at twice its nominal duration, lognormal cv 0.5."""

    def planning_duration(self, agent: Agent, object_id: str, nominal: float, time: float) -> float:
        return 2 * nominal

    def distribution(self, agent: Agent, object_id: str, nominal: float, time: float) -> Lognormal:
        return Lognormal.with_cv(2 * nominal, 0.5)


def test_plans_use_the_injected_durations_and_picks_keep_the_stations() -> None:
    kit = Kit((obj("a", 0.2, 4.0), obj("r", 1.5, 4.0, 12.0)))
    planner = Scripted([("r", R), ("a", H)])
    recorder = MemoryRecorder()
    executor = Executor([kit], settings(Mode.ONLINE), planner, recorder, durations=Doubled())
    commands = executor.feed(KitStarted(0.0))
    first, _ = planner.asked[0]
    assert {o.id: (o.human_duration, o.robot_duration) for o in first.objects} == {
        "a": (8.0, None),
        "r": (8.0, 24.0),
    }
    assert StartPick(0.0, 0, R, "r", 1.5, 12.0) in commands  # the robot is told the station's
    executor.feed(HumanDone(TB))  # the re-plan: the robot's pick under way is 24 s long now
    replan, _ = planner.asked[1]
    assert replan.robot_remaining == pytest.approx(24.0 - TB)
    executor.feed(HumanDone(20.0))
    executor.feed(RobotDone(25.0))
    assert {p.object: p.nominal_duration for p in recorder.picks} == {"a": 4.0, "r": 12.0}


def test_the_expected_remaining_time_comes_from_the_injected_distribution() -> None:
    planner = Scripted([("h", H), ("r", R)])
    recorder = MemoryRecorder()
    executor = Executor(
        [robot_blocked_kit()],
        settings(Mode.ONLINE, HumanRemaining.EXPECTED),
        planner,
        recorder,
        durations=Doubled(),
    )
    executor.feed(KitStarted(0.0))
    executor.feed(HumanDone(TB))  # the human starts h (5 s nominal, 10 s as planned)
    executor.feed(TimerFired(20.0))  # the plan's end of h: the human is late
    replan = recorder.plans[-1]
    assert replan.cause == Cause.ROBOT_BLOCKED
    expected = Lognormal.with_cv(10.0, 0.5).expected_remaining(20.0 - TB)
    assert replan.instance.human_remaining == pytest.approx(expected, abs=1e-3)
