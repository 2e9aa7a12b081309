"""The executor and the packing order: rule (d), and what a re-plan is told of the order."""

from __future__ import annotations

import pytest

from cokitting.execution import (
    DurationModel,
    Executor,
    HumanDone,
    Kit,
    KitStarted,
    MemoryRecorder,
    Mode,
    RobotDone,
    Settings,
    StartPick,
)
from cokitting.execution.events import Command
from cokitting.execution.records import FallbackNote
from cokitting.model import Agent, Instance, KitObject, Pick, Schedule, Status

TB = 10.0
H, R = Agent.HUMAN, Agent.ROBOT


def obj(
    id: str, x: float, dh: float, dr: float | None = None, before: tuple[str, ...] = ()
) -> KitObject:
    return KitObject(
        id=id,
        x=x,
        human_duration=dh,
        robot_duration=dr,
        strain=5,
        robot_can_pick=dr is not None,
        before=before,
    )


def settings(mode: Mode) -> Settings:
    return Settings(
        mode=mode, alpha=0.8, box_change_time=TB, robot_home_x=2.0, human_durations=DurationModel()
    )


def raw_plan(instance: Instance, picks: list[tuple[str, Agent, float]]) -> Schedule:
    """A plan exactly as given, not checked: a planner that ignores the packing order."""
    durations = {o.id: o for o in instance.objects}
    return Schedule(
        status=Status.FEASIBLE,
        objective=0.5,
        makespan=40.0,
        strain=5.0,
        t_max=60.0,
        s_max=10.0,
        solver="scripted",
        solve_seconds=0.0,
        picks=tuple(
            Pick(
                object=o,
                agent=agent,
                start=start,
                end=start
                + (durations[o].human_duration if agent == H else durations[o].robot_duration or 0),
            )
            for o, agent, start in picks
        ),
    )


def starts(commands: list[Command]) -> list[tuple[Agent, str]]:
    return [(c.agent, c.object) for c in commands if isinstance(c, StartPick)]


class Asked:
    """A planner that answers with a fixed plan (as far as its objects go) and keeps what
    it was asked."""

    def __init__(self, picks: list[tuple[str, Agent, float]]) -> None:
        self.picks = picks
        self.instances: list[Instance] = []

    def __call__(self, instance: Instance, hint: Schedule | None) -> Schedule:
        self.instances.append(instance)
        ids = {o.id for o in instance.objects}
        return raw_plan(instance, [p for p in self.picks if p[0] in ids])


def test_a_pick_never_starts_before_the_picks_it_must_follow_have_ended() -> None:
    # The plan orders "base" (the human's) before "top", but leaves the robot free to start
    # "top" during the box change: the executor holds it until "base" is in the box.
    kit = Kit((obj("base", 0.2, 4.0, before=("top",)), obj("top", 1.5, 4.0, 12.0)))
    planner = Asked([("base", H, TB), ("top", R, TB + 4)])
    executor = Executor([kit], settings(Mode.OFFLINE), planner=planner)
    assert starts(executor.feed(KitStarted(0.0))) == []
    assert starts(executor.feed(HumanDone(TB))) == [(H, "base")]
    assert starts(executor.feed(HumanDone(TB + 4))) == [(R, "top")]
    executor.feed(RobotDone(TB + 16))
    assert executor.finished


def test_a_replan_is_told_which_picks_follow_the_pick_under_way() -> None:
    kit = Kit(
        (
            obj("first", 1.5, 4.0, 12.0, before=("then",)),
            obj("then", 0.2, 4.0),
            obj("other", 0.3, 4.0),
        )
    )
    planner = Asked([("first", R, 0.0), ("other", H, TB), ("then", H, TB + 4)])
    executor = Executor([kit], settings(Mode.ONLINE), planner=planner)
    assert starts(executor.feed(KitStarted(0.0))) == [(R, "first")]
    executor.feed(HumanDone(TB))  # the box change is done: a re-plan, the robot busy
    replan = planner.instances[1]
    assert [o.id for o in replan.objects] == ["then", "other"]
    assert replan.robot_task_before == ("then",)
    assert replan.human_task_before == ()
    assert replan.robot_remaining == pytest.approx(2.0)


def test_a_replan_forgets_the_order_of_picks_already_made() -> None:
    kit = Kit(
        (obj("a", 0.2, 4.0, before=("b",)), obj("b", 0.4, 4.0, before=("c",)), obj("c", 0.6, 4.0))
    )
    planner = Asked([("a", H, TB), ("b", H, TB + 4), ("c", H, TB + 8)])
    executor = Executor([kit], settings(Mode.ONLINE), planner=planner)
    executor.feed(KitStarted(0.0))
    executor.feed(HumanDone(TB))
    executor.feed(HumanDone(TB + 4))  # "a" is in the box
    replan = planner.instances[-1]
    assert {o.id: o.before for o in replan.objects} == {"b": ("c",), "c": ()}


def test_a_kit_whose_order_names_objects_outside_it_is_refused() -> None:
    with pytest.raises(ValueError, match=r"not in the kit: \['z'\]"):
        Kit((obj("a", 0.2, 4.0, before=("z",)),))


def test_a_plan_that_breaks_the_packing_order_falls_back_to_the_human_only_plan() -> None:
    kit = Kit((obj("base", 0.2, 4.0, before=("top",)), obj("top", 1.5, 4.0, 12.0)))
    planner = Asked([("top", R, 0.0), ("base", H, TB)])
    recorder = MemoryRecorder()
    executor = Executor([kit], settings(Mode.ONLINE), planner=planner, recorder=recorder)
    executor.feed(KitStarted(0.0))
    assert recorder.plans[0].fallback
    reasons = [r.reason for r in recorder.records if isinstance(r, FallbackNote)]
    assert reasons == ["the plan starts top before base is in the box"]
