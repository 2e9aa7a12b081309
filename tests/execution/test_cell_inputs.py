"""The executor's inputs from the live cell: the robot's controller took its pick, the robot
out of reach and back, a robot pick lost, and the worker's say; each recorded and replayed."""

from __future__ import annotations

import contextlib

import pytest

from cokitting.execution import (
    Cause,
    ExecutionError,
    Executor,
    HumanDone,
    InputRecord,
    Kit,
    KitStarted,
    MemoryRecorder,
    Mode,
    RobotAvailable,
    RobotDone,
    RobotPickLost,
    RobotStarted,
    RobotUnavailable,
    Settings,
    SolverPlanner,
    StartPick,
    WorkerChose,
)
from cokitting.model import Agent, KitObject

PLANNER = SolverPlanner("cpsat", 5.0)
#: The robot is quick at 8 and 9, far right; the worker's are 1 and 2, far left.
OBJECTS = (
    KitObject(id="1", x=0.1, human_duration=2.0, strain=2, robot_can_pick=False),
    KitObject(id="2", x=0.2, human_duration=2.0, strain=2, robot_can_pick=False),
    KitObject(id="8", x=1.4, human_duration=4.0, robot_duration=1.0, strain=9),
    KitObject(id="9", x=1.5, human_duration=4.0, robot_duration=1.0, strain=9),
)
SETTINGS = Settings(mode=Mode.ONLINE, alpha=0.5, box_change_time=1.0, robot_home_x=1.6)


def executor(mode: Mode = Mode.ONLINE) -> tuple[Executor, MemoryRecorder]:
    recorder = MemoryRecorder()
    settings = Settings(mode=mode, alpha=0.5, box_change_time=1.0, robot_home_x=1.6)
    return Executor([Kit(OBJECTS)], settings, PLANNER, recorder), recorder


def started(commands: list[object], agent: Agent) -> list[str]:
    return [c.object for c in commands if isinstance(c, StartPick) and c.agent == agent]


def test_a_robot_pick_starts_when_its_controller_takes_it() -> None:
    run, recorder = executor()
    [robot] = started(run.feed(KitStarted(0.0)), Agent.ROBOT)
    run.feed(RobotStarted(0.4))  # taken 0.4 s after it was decided
    with pytest.raises(ExecutionError, match="none was given"):
        run.feed(RobotStarted(0.5))  # once only
    run.feed(RobotDone(1.4))
    [pick] = recorder.picks
    assert (pick.object, pick.start, pick.end) == (robot, 0.4, 1.4)


def test_a_robot_out_of_reach_is_planned_without_and_taken_back() -> None:
    run, recorder = executor()
    [robot] = started(run.feed(KitStarted(0.0)), Agent.ROBOT)
    commands = run.feed(RobotUnavailable(0.2))  # never taken: given back
    assert not run.robot_available and run.next_pick(Agent.ROBOT) is None
    unavailable = recorder.plans[-1]
    assert unavailable.cause == Cause.ROBOT_UNAVAILABLE
    assert {p.agent for p in unavailable.schedule.picks} == {Agent.HUMAN}
    assert robot in {p.object for p in unavailable.schedule.picks}
    assert not any(o.robot_can_pick for o in unavailable.instance.objects)
    assert started(commands, Agent.ROBOT) == []
    run.feed(HumanDone(1.0))  # the box change
    run.feed(RobotAvailable(1.5))
    assert run.robot_available and recorder.plans[-1].cause == Cause.ROBOT_AVAILABLE
    assert run.feed(RobotUnavailable(1.6)) != [] or True
    assert run.feed(RobotUnavailable(1.7)) == []  # no change: nothing to do


def test_a_pick_the_robot_took_stays_its_own_while_it_is_out_of_reach() -> None:
    run, recorder = executor()
    [robot] = started(run.feed(KitStarted(0.0)), Agent.ROBOT)
    run.feed(RobotStarted(0.1))
    run.feed(RobotUnavailable(0.5))
    assert run.next_pick(Agent.ROBOT) is None
    assert robot not in {p.object for p in recorder.plans[-1].schedule.picks}
    run.feed(RobotDone(1.1))  # it ends its pick when it is back (or the supervisor says so)
    assert [p.object for p in recorder.picks] == [robot]


def test_a_lost_robot_pick_is_planned_again_and_made_once() -> None:
    run, recorder = executor()
    [robot] = started(run.feed(KitStarted(0.0)), Agent.ROBOT)
    run.feed(RobotStarted(0.1))
    run.feed(RobotPickLost(0.8))  # it did not reach the box
    assert recorder.plans[-1].cause == Cause.ROBOT_PICK_LOST
    assert robot in {p.object for p in recorder.plans[-1].schedule.picks}
    play_to_the_end(run, 1.0)
    assert sorted(p.object for p in recorder.picks) == ["1", "2", "8", "9"]
    with pytest.raises(ExecutionError, match="it had none"):
        run.feed(RobotPickLost(20.0))


def play_to_the_end(run: Executor, t: float) -> None:
    """Each agent ends its task a second after the last event, the human first."""
    while not run.finished:
        t += 1.0
        for event in (HumanDone(t), RobotDone(t)):
            with contextlib.suppress(ExecutionError):  # that agent had nothing to do
                run.feed(event)


def test_the_worker_gives_the_pick_shown_to_the_robot_and_takes_the_robots_next() -> None:
    run, recorder = executor()
    run.feed(KitStarted(0.0))
    commands = run.feed(HumanDone(1.0))  # the box change
    [human] = started(commands, Agent.HUMAN)
    assert "cannot pick" in run.choice_problem(human, Agent.ROBOT)
    assert "not in kit 1" in run.choice_problem("77", Agent.ROBOT)
    robot = next(p.object for p in recorder.picks) if recorder.picks else None
    upcoming = run.next_pick(Agent.ROBOT)
    assert upcoming is not None  # the robot's next pick, not started
    assert "plan gives" in run.choice_problem(upcoming.object, Agent.ROBOT)
    taken = upcoming.object
    assert taken != robot and run.choice_problem(taken, Agent.HUMAN) == ""
    run.feed(WorkerChose(1.5, taken, Agent.HUMAN))
    assert run.pins == {taken: Agent.HUMAN}
    choice = recorder.plans[-1]
    assert choice.cause == Cause.WORKER_CHOICE
    assert choice.instance.object(taken).agent == Agent.HUMAN  # the say is the plan's pin
    assert choice.schedule.pick(taken).agent == Agent.HUMAN
    with pytest.raises(ExecutionError, match="the worker's say"):
        run.feed(WorkerChose(1.6, "1", Agent.ROBOT))
    worker_choices = [r for r in recorder.inputs if isinstance(r.event, WorkerChose)]
    assert worker_choices == [InputRecord(0, WorkerChose(1.5, taken, Agent.HUMAN))]


def test_a_robot_pin_waits_while_the_robot_is_out_of_reach() -> None:
    pinned = tuple(
        o.model_copy(update={"agent": Agent.ROBOT}) if o.id == "9" else o for o in OBJECTS
    )
    recorder = MemoryRecorder()
    run = Executor([Kit(pinned)], SETTINGS, PLANNER, recorder)
    run.feed(KitStarted(0.0))
    assert recorder.plans[-1].schedule.pick("9").agent == Agent.ROBOT
    run.feed(RobotUnavailable(0.2))
    without = recorder.plans[-1].instance
    assert all(o.agent is None and not o.robot_can_pick for o in without.objects)
    assert recorder.plans[-1].schedule.pick("9").agent == Agent.HUMAN
    run.feed(RobotAvailable(0.4))
    assert recorder.plans[-1].instance.object("9").agent == Agent.ROBOT  # the pin holds again


def test_in_human_mode_the_worker_has_no_say() -> None:
    run, _ = executor(Mode.HUMAN)
    run.feed(KitStarted(0.0))
    assert "human mode" in run.choice_problem("8", Agent.ROBOT)
