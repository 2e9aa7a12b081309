"""The screens and the live chart as pure functions of a snapshot of the coordinator."""

from __future__ import annotations

from dataclasses import replace

import pytest

from cokitting.cell.gantt import kit_so_far
from cokitting.cell.rack import RackLayout, RackSlot
from cokitting.cell.snapshot import (
    CellSnapshot,
    HumanTask,
    LearnedObject,
    LearnedWorker,
    LinkState,
    RobotActivity,
    RobotQuestion,
    RobotTask,
)
from cokitting.cell.views import (
    Instruction,
    ObjectState,
    link_view,
    supervisor_view,
    worker_view,
)
from cokitting.execution import Cause, ExecutedPick, Mode, PlanRecord
from cokitting.model import Agent, Instance, KitObject, Pick, Schedule, Status

OBJECTS = (
    KitObject(id="3", x=0.5, human_duration=4.0, robot_duration=6.0, strain=3),
    KitObject(id="8", x=1.5, human_duration=3.0, robot_duration=5.0, strain=9),
    KitObject(id="12", x=0.45, human_duration=4.5, robot_can_pick=False, strain=2),
)
PLAN = PlanRecord(
    kit=0,
    number=1,
    time=10.0,
    cause=Cause.BOX_CHANGE_DONE,
    instance=Instance(objects=OBJECTS, alpha=0.8, box_change_time=10.0),
    schedule=Schedule(
        status=Status.OPTIMAL,
        objective=0.5,
        makespan=8.5,
        strain=5.0,
        t_max=11.5,
        s_max=14.0,
        picks=(
            Pick(object="3", agent=Agent.HUMAN, start=0.0, end=4.0),
            Pick(object="8", agent=Agent.ROBOT, start=0.0, end=5.0),
            Pick(object="12", agent=Agent.HUMAN, start=4.0, end=8.5),
        ),
        solver="cpsat",
        solve_seconds=0.012,
    ),
)
UP = LinkState(True, RobotActivity.PICKING, 1.2, "", 0, ())


def snapshot(**changes: object) -> CellSnapshot:
    """Kit 1 of 2, ten seconds in: the worker picks 3, the robot 8, 12 is still to do."""
    base = CellSnapshot(
        version=5,
        run=7,
        station="test",
        mode=Mode.ONLINE,
        alpha=0.8,
        rack=RackLayout.of(1.6, [RackSlot(o.id, o.x, 90.0, f"bin {o.id}") for o in OBJECTS]),
        kits=2,
        started=True,
        kit=0,
        finished=False,
        objects=OBJECTS,
        plan=PLAN,
        next_human_pick="12",
        human=HumanTask(41, "3", 0.5, 10.0, 10.0, 4.0),
        robot=RobotTask("8", 1.5, 0, 10.0, 5.0, job=2, accepted=True),
        held=False,
        done={},
        fault="",
        link=UP,
        kit_start=0.0,
        now=12.0,
        picks=(),
        finished_kits=(),
        events=("   10.0 s  worker changed the box",),
    )
    return replace(base, **changes)  # type: ignore[arg-type]


def test_the_worker_is_shown_the_pick_under_way() -> None:
    view = worker_view(snapshot())
    assert (view.instruction, view.token, view.object) == (Instruction.PICK, 41, "3")
    assert view.message == "Pick object 3, then press DONE."
    assert view.label == "bin 3"
    assert (view.kit, view.kits, view.done, view.total, view.version) == (1, 2, 0, 3, 5)
    states = {o.id: (o.state, o.planned) for o in view.objects}
    assert states == {
        "3": (ObjectState.HUMAN, None),
        "8": (ObjectState.ROBOT, None),
        "12": (ObjectState.TODO, Agent.HUMAN),
    }
    assert view.robot.state == RobotActivity.PICKING and view.robot.object == "8"


@pytest.mark.parametrize(
    ("changes", "instruction", "message"),
    [
        ({"human": HumanTask(42, None, 0.0, 0.0, 0.0, 10.0)}, Instruction.BOX, "Change the box"),
        ({"human": None}, Instruction.WAIT, "Wait: the robot is picking 8; then pick 12."),
        ({"human": None, "robot": None}, Instruction.WAIT, "Wait for the robot; then pick 12."),
        (
            {"human": None, "next_human_pick": None},
            Instruction.WAIT,
            "Wait: the robot is picking 8.",
        ),
        ({"finished": True}, Instruction.FINISHED, "All 2 kits are done. Thank you!"),
        ({"fault": "the robot refused 9"}, Instruction.FAULT, "Stop: the robot refused 9."),
        ({"started": False}, Instruction.CONNECTING, "Starting…"),
        (
            {"human": None, "robot": RobotTask("8", 1.5, 0, 10.0, 5.0)},
            Instruction.WAIT,
            "Wait: the robot is to pick 8; then pick 12.",  # not "picking": not taken yet
        ),
        (
            {"human": None, "question": RobotQuestion(2, "8", "it restarted", True)},
            Instruction.WAIT,
            "Wait: the supervisor is checking the robot's pick of 8; then pick 12.",
        ),
        (
            {"awaiting_start": True, "start_token": 7, "kit": -1, "human": None},
            Instruction.START,
            "Press START when you are ready for kit 1.",
        ),
    ],
)
def test_the_worker_is_told_what_to_do(
    changes: dict[str, object], instruction: Instruction, message: str
) -> None:
    view = worker_view(snapshot(**changes))
    assert view.instruction == instruction
    assert view.message.startswith(message)
    confirmable = (Instruction.PICK, Instruction.BOX, Instruction.START)
    assert (view.token is not None) == (instruction in confirmable)


def test_an_offline_robot_is_said_but_not_over_a_fault() -> None:
    down = LinkState(False, RobotActivity.PICKING, None, "link down: cable", 2, ("x: bad",))
    view = worker_view(snapshot(link=down))
    assert view.message.endswith("The robot is offline; reconnecting.")
    assert view.robot.state == RobotActivity.OFFLINE and view.robot.marker is None
    assert "offline" not in worker_view(snapshot(link=down, fault="stop")).message
    alone = worker_view(snapshot(link=down, robot_available=False)).message
    assert alone.endswith("Its picks are planned for you meanwhile.")


def test_the_worker_has_a_say_over_the_pick_shown_and_the_robots_next() -> None:
    view = worker_view(snapshot(may_give="3", may_take="12"))
    assert (view.give, view.take) == ("3", "12")
    waiting = worker_view(snapshot(human=None, may_give="3", may_take="12"))
    assert (waiting.give, waiting.take) == (None, "12")  # nothing shown to give away
    box = worker_view(snapshot(human=HumanTask(42, None, 0.0, 0.0, 0.0, 10.0), may_take="12"))
    assert box.take is None  # not during the box change


def test_the_supervisor_sees_the_plan_still_to_start() -> None:
    view = supervisor_view(snapshot(done={"3": Agent.HUMAN}, human=None))
    assert [(p.object, p.agent, p.start, p.end) for p in view.plan] == [
        ("12", Agent.HUMAN, 14.0, 18.5)  # 3 is done and 8 under way; times from the kit start
    ]
    assert (view.plan_number, view.plan_cause, view.plan_status) == (
        1,
        Cause.BOX_CHANGE_DONE,
        Status.OPTIMAL,
    )
    assert view.plan_solve_ms == pytest.approx(12.0)
    assert view.now == 12.0 and view.mode == Mode.ONLINE
    assert view.productivity is None and view.kits_done == ()
    assert view.worker.done == 1
    assert view.events == ("   10.0 s  worker changed the box",)
    assert view.question is None and view.robot_available
    empty = supervisor_view(snapshot(plan=None))
    assert (empty.plan, empty.plan_cause, empty.plan_status) == ((), None, None)
    asked = supervisor_view(snapshot(question=RobotQuestion(2, "8", "it restarted", True)))
    assert asked.question is not None and (asked.question.job, asked.question.object) == (2, "8")


def test_the_supervisor_gets_the_chart_as_data() -> None:
    cell = snapshot(
        human=None,
        done={"3": Agent.HUMAN},
        box_change_end=10.0,
        picks=(ExecutedPick(0, "3", Agent.HUMAN, 10.0, 11.5, 0.5, 3, 4.0),),
    )
    chart = supervisor_view(cell).chart
    assert chart.now == 12.0 and chart.rack_length == 1.6
    assert chart.title == "kit 1 of 2 — plan 1 (box_change_done, optimal)"
    assert [(b.object, b.agent, b.state, b.start, b.end, b.x) for b in chart.blocks] == [
        (None, Agent.HUMAN, "done", 0.0, 10.0, None),  # the box change
        ("3", Agent.HUMAN, "done", 10.0, 11.5, 0.5),
        ("8", Agent.ROBOT, "under_way", 10.0, 15.0, 1.5),  # to its expected end
        ("12", Agent.HUMAN, "planned", 14.0, 18.5, 0.45),
    ]


def test_the_link_is_a_view_of_its_own() -> None:
    down = LinkState(False, RobotActivity.PICKING, 1.2, "link down: cable", 2, ("x: bad",), 0)
    view = link_view(snapshot(link=down, held=True))
    assert (view.connected, view.state, view.problem, view.refused_lines) == (
        False,
        RobotActivity.OFFLINE,
        "link down: cable",
        2,
    )
    assert view.held == "8" and view.x == 1.2 and view.version == 0


def test_the_supervisor_sees_how_far_the_worker_is_from_nominal() -> None:
    assert supervisor_view(snapshot()).learned is None  # nominal plans
    learned = LearnedWorker(
        worker="anna",
        picks=42,
        speed=1.125,
        drift_per_hour=0.031,
        objects=(LearnedObject("3", 4.0, 4.6, 7), LearnedObject("12", 4.5, 5.1, 0)),
    )
    view = supervisor_view(snapshot(learned=learned)).learned
    assert view is not None
    assert (view.worker, view.picks) == ("anna", 42)
    assert view.slower_percent == pytest.approx(12.5)
    assert view.drift_percent_per_hour == pytest.approx(3.1)
    assert [(o.object, o.nominal, o.learned, o.picks) for o in view.objects] == [
        ("3", 4.0, 4.6, 7),
        ("12", 4.5, 5.1, 0),
    ]


def test_the_live_chart_shows_the_kit_so_far() -> None:
    done = snapshot(human=None, done={"3": Agent.HUMAN})
    chart = kit_so_far(done)
    assert chart.title == "kit 1 of 2 — plan 1 (box_change_done, optimal)"
    assert [p.object for p in chart.planned] == ["12"]
    assert [b.label for b in chart.under_way] == ["8 …"]
    assert chart.now == 12.0 and chart.x_of["12"] == 0.45
