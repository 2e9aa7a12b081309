"""What the screens show, as data: the worker's view, the supervisor's and the robot link's.

`worker_view`, `supervisor_view` and `link_view` make them from a snapshot of the
coordinator's state; the coordinator pushes them to the browsers as JSON when they change
and the pages only render them (the supervisor's Gantt chart is drawn in the page from
`chart`). The worker's view carries a ``version`` that grows with every change, and its
instruction a ``token``: a press of "done" names the token of the instruction it confirms,
so that a double press cannot confirm the next one.
"""

from __future__ import annotations

import contextlib
from enum import StrEnum

from pydantic import BaseModel, ConfigDict

from cokitting.cell.rack import marker_x
from cokitting.cell.snapshot import CellSnapshot, RobotActivity, RobotQuestion
from cokitting.execution import Cause, Mode, RunMetrics
from cokitting.model import Agent, Status


class Instruction(StrEnum):
    CONNECTING = "connecting"  # the run has not started yet
    START = "start"  # the kit begins when the worker presses START
    BOX = "box"  # change the box, then press done
    PICK = "pick"  # pick this object, then press done
    WAIT = "wait"  # nothing to do now (the robot is in the way, or the kit is the robot's)
    FINISHED = "finished"  # every kit is done
    FAULT = "fault"  # the run cannot go on; the message says why


class ObjectState(StrEnum):
    TODO = "todo"
    HUMAN = "human"  # the worker is picking it
    ROBOT = "robot"  # the robot is picking it
    DONE_HUMAN = "done_human"
    DONE_ROBOT = "done_robot"


class _View(BaseModel):
    model_config = ConfigDict(frozen=True)


class KitObjectView(_View):
    id: str
    state: ObjectState
    planned: Agent | None  # the plan's agent for an object not started


class RobotView(_View):
    connected: bool
    state: RobotActivity
    object: str | None
    x: float | None
    marker: float | None  # the robot's marker on the rack drawing (SVG units)
    held: str | None  # a pick the coordinator holds back by the last interlock check
    available: bool = True  # the plans count on the robot


class WorkerView(_View):
    """The worker's screen."""

    version: int
    run: int | None
    instruction: Instruction
    token: int | None  # what a press of "done" confirms; None: nothing to confirm
    object: str | None  # the object to pick (or, when waiting, the next one)
    label: str  # e.g. "shelf at 90 cm, 9x9x14"
    message: str
    kit: int  # 1-based; 0 before the first kit
    kits: int
    done: int  # objects of the kit already picked, by either agent
    total: int
    objects: tuple[KitObjectView, ...]
    robot: RobotView
    give: str | None = None  # the pick shown, which the robot may take ("Robot, take it")
    take: str | None = None  # the robot's next pick not started, the worker may take it


class PlannedPick(_View):
    object: str
    agent: Agent
    start: float  # seconds from the kit's start
    end: float
    x: float


class KitIndices(_View):
    kit: int
    objects: int
    duration: float
    human_picks: int
    productivity: float
    strain: float
    cost: float


class LearnedObjectView(_View):
    object: str
    nominal: float  # D^h of the station [s]
    learned: float  # what the plans use now [s]
    picks: int


class LearnedWorkerView(_View):
    """How far the worker is from nominal: the plans' learned durations so far."""

    worker: str
    picks: int
    slower_percent: float  # the worker's durations against nominal (negative: faster)
    drift_percent_per_hour: float
    objects: tuple[LearnedObjectView, ...]  # the kit's


class ChartBlock(_View):
    """A block of the live Gantt chart: a pick (or, ``object`` None, the box change)."""

    object: str | None
    agent: Agent
    start: float  # seconds from the kit's start
    end: float  # a task under way: its expected end (drawn on to now if it runs late)
    x: float | None  # its rack position (None: the box change)
    state: str  # done, under_way or planned


class ChartView(_View):
    """The data of the supervisor's live Gantt chart of the kit under way, drawn in the page."""

    title: str
    now: float  # seconds from the kit's start
    rack_length: float
    blocks: tuple[ChartBlock, ...]


class QuestionView(_View):
    """A robot pick whose end only the supervisor can tell: is its object in the box?"""

    job: int
    object: str
    reason: str
    required: bool  # the run's robot picks wait for the answer


class SupervisorView(_View):
    """The supervisor's screen: the worker's view, the plan and its chart, the indices so
    far, a question about the robot's pick if there is one. The robot link comes apart,
    on its own stream (`LinkView`)."""

    worker: WorkerView
    mode: Mode
    alpha: float
    station: str
    owner: str  # the coordinator driving the run
    plan_number: int | None
    plan_cause: Cause | None
    plan_status: Status | None
    plan_solve_ms: float | None
    plan: tuple[PlannedPick, ...]
    chart: ChartView
    now: float  # seconds from the kit's start
    kits_done: tuple[KitIndices, ...]
    productivity: float | None  # Λ, objects per second
    strain: float | None  # E
    cost: float | None  # Δ
    robot_available: bool
    question: QuestionView | None
    events: tuple[str, ...]
    learned: LearnedWorkerView | None = None  # None: the plans use nominal durations


class LinkView(_View):
    """The robot link as the supervisor sees it."""

    connected: bool
    state: RobotActivity
    object: str | None
    x: float | None
    version: int  # the protocol version spoken, 0 while down
    problem: str  # why it is not up ("" when it is)
    refused_lines: int
    last_refused: tuple[str, ...]
    held: str | None  # a pick held back by the interlock
    holding: bool  # the robot waits above the box
    declined_picks: int = 0  # the controller's refusals of picks for now, retries included
    declining: str = ""  # the pick it refuses now and why, e.g. "job 3 (12): NOT_READY"


_DONE = {Agent.HUMAN: ObjectState.DONE_HUMAN, Agent.ROBOT: ObjectState.DONE_ROBOT}


def kit_objects(cell: CellSnapshot) -> tuple[KitObjectView, ...]:
    """The objects of the kit under way: picked (by whom), under way, or to do (by whom)."""
    planned = {p.object: p.agent for p in cell.plan.schedule.picks} if cell.plan else {}
    views = []
    for obj in cell.objects:
        if obj.id in cell.done:
            state = _DONE[cell.done[obj.id]]
        elif cell.human is not None and cell.human.object == obj.id:
            state = ObjectState.HUMAN
        elif cell.robot is not None and cell.robot.object == obj.id:
            state = ObjectState.ROBOT
        else:
            state = ObjectState.TODO
        agent = planned.get(obj.id) if state == ObjectState.TODO else None
        views.append(KitObjectView(id=obj.id, state=state, planned=agent))
    return tuple(views)


def _wait_message(cell: CellSnapshot, next_object: str | None) -> str:
    """What the worker waits for: said as it is (a pick is "picking" only once the robot's
    controller took it)."""
    then = f"; then pick {next_object}." if next_object else "."
    robot = cell.robot
    if cell.question is not None and (robot is None or robot.object == cell.question.object):
        return f"Wait: the supervisor is checking the robot's pick of {cell.question.object}{then}"
    if robot is not None and robot.accepted:
        return f"Wait: the robot is picking {robot.object}{then}"
    if robot is not None:
        return f"Wait: the robot is to pick {robot.object}{then}"
    if next_object:
        return f"Wait for the robot{then}"
    return "Wait: the robot is finishing the kit."


def worker_view(cell: CellSnapshot) -> WorkerView:
    """The worker's screen."""
    objects = kit_objects(cell)
    human = cell.human
    object_id: str | None = None
    token: int | None = None
    if cell.fault:
        instruction, message = Instruction.FAULT, f"Stop: {cell.fault}. Call the supervisor."
    elif not cell.started:
        instruction, message = Instruction.CONNECTING, "Starting…"
    elif cell.awaiting_start:
        instruction, token = Instruction.START, cell.start_token
        message = f"Press START when you are ready for kit {cell.kit + 2}."
    elif cell.finished:
        instruction, message = Instruction.FINISHED, f"All {cell.kits} kits are done. Thank you!"
    elif human is not None and human.object is None:
        instruction, token = Instruction.BOX, human.token
        message = "Change the box, then press DONE."
    elif human is not None:
        instruction, token, object_id = Instruction.PICK, human.token, human.object
        message = f"Pick object {human.object}, then press DONE."
    else:
        instruction, object_id = Instruction.WAIT, cell.next_human_pick
        message = _wait_message(cell, object_id)
    link = cell.link
    if not link.connected and instruction not in (Instruction.FINISHED, Instruction.FAULT):
        message += " The robot is offline; reconnecting."
        if not cell.robot_available:
            message += " Its picks are planned for you meanwhile."
    if cell.store_delayed and instruction not in (Instruction.FINISHED, Instruction.FAULT):
        message += " Recording is delayed (the run store is busy): carry on, nothing is lost."
    label = ""
    if object_id is not None:
        with contextlib.suppress(KeyError):
            slot = cell.rack.slot(object_id)
            label = slot.label or f"shelf at {slot.height:g} cm"
    robot = cell.robot
    return WorkerView(
        version=cell.version,
        run=cell.run,
        instruction=instruction,
        token=token,
        object=object_id,
        label=label,
        message=message,
        kit=cell.kit + 1 if cell.started and not cell.awaiting_start else 0,
        kits=cell.kits,
        done=sum(1 for o in objects if o.state in _DONE.values()),
        total=len(objects),
        objects=objects,
        robot=RobotView(
            connected=link.connected,
            state=link.activity if link.connected else RobotActivity.OFFLINE,
            object=robot.object if robot is not None else None,
            x=link.x,
            marker=None if link.x is None else marker_x(cell.rack, link.x),
            held=robot.object if robot is not None and cell.held else None,
            available=cell.robot_available,
        ),
        give=cell.may_give if instruction == Instruction.PICK else None,
        take=cell.may_take if instruction in (Instruction.PICK, Instruction.WAIT) else None,
    )


def planned_picks(cell: CellSnapshot) -> tuple[PlannedPick, ...]:
    """The picks the plan still has to start, timed from the kit's start."""
    plan = cell.plan
    if plan is None:
        return ()
    started = set(cell.done) | {
        t.object for t in (cell.human, cell.robot) if t is not None and t.object
    }
    x_of = {o.id: o.x for o in cell.objects}
    offset = plan.time - cell.kit_start
    return tuple(
        PlannedPick(
            object=pick.object,
            agent=pick.agent,
            start=offset + pick.start,
            end=offset + pick.end,
            x=x_of.get(pick.object, 0.0),
        )
        for pick in plan.schedule.picks
        if pick.object not in started
    )


def chart(cell: CellSnapshot) -> ChartView:
    """The live Gantt chart of the kit under way: its box change and picks done, its tasks
    under way, the plan's rest; times from the kit's start."""
    origin = cell.kit_start
    now = cell.now - origin
    x_of = {o.id: o.x for o in cell.objects}
    blocks: list[ChartBlock] = []
    if cell.box_change_end is not None:
        end = cell.box_change_end - origin
        blocks.append(
            ChartBlock(object=None, agent=Agent.HUMAN, start=0.0, end=end, x=None, state="done")
        )
    blocks += [
        ChartBlock(
            object=p.object,
            agent=p.agent,
            start=p.start - origin,
            end=p.end - origin,
            x=p.x,
            state="done",
        )
        for p in cell.picks
    ]
    for agent, task in ((Agent.HUMAN, cell.human), (Agent.ROBOT, cell.robot)):
        if task is None:
            continue
        start = task.start - origin
        blocks.append(
            ChartBlock(
                object=task.object,
                agent=agent,
                start=start,
                end=start + task.nominal,
                x=None if task.object is None else x_of.get(task.object, task.x),
                state="under_way",
            )
        )
    blocks += [
        ChartBlock(object=p.object, agent=p.agent, start=p.start, end=p.end, x=p.x, state="planned")
        for p in planned_picks(cell)
    ]
    title = f"kit {cell.kit + 1} of {cell.kits}"
    if cell.plan is not None:
        plan = cell.plan
        title += f" — plan {plan.number} ({plan.cause.value}, {plan.schedule.status.value})"
    return ChartView(title=title, now=now, rack_length=cell.rack.length, blocks=tuple(blocks))


def _question(question: RobotQuestion | None) -> QuestionView | None:
    if question is None:
        return None
    return QuestionView(
        job=question.job,
        object=question.object,
        reason=question.reason,
        required=question.required,
    )


def supervisor_view(cell: CellSnapshot) -> SupervisorView:
    """The supervisor's screen."""
    plan = cell.plan
    metrics = RunMetrics.of(cell.finished_kits)
    kits = tuple(
        KitIndices(
            kit=k.kit + 1,
            objects=k.objects,
            duration=k.duration,
            human_picks=k.human_picks,
            productivity=k.productivity,
            strain=k.strain,
            cost=k.cost,
        )
        for k in metrics.kits
    )
    some = bool(metrics.kits)
    return SupervisorView(
        worker=worker_view(cell),
        mode=cell.mode,
        alpha=cell.alpha,
        station=cell.station,
        owner=cell.owner,
        plan_number=plan.number if plan is not None else None,
        plan_cause=plan.cause if plan is not None else None,
        plan_status=plan.schedule.status if plan is not None else None,
        plan_solve_ms=plan.schedule.solve_seconds * 1000 if plan is not None else None,
        plan=planned_picks(cell),
        chart=chart(cell),
        now=cell.now - cell.kit_start,
        kits_done=kits,
        productivity=metrics.productivity if some else None,
        strain=metrics.strain if some else None,
        cost=metrics.cost if some else None,
        robot_available=cell.robot_available,
        question=_question(cell.question),
        events=cell.events,
        learned=learned_worker(cell),
    )


def learned_worker(cell: CellSnapshot) -> LearnedWorkerView | None:
    """The worker against nominal, as the plans' learned durations see them."""
    learned = cell.learned
    if learned is None:
        return None
    return LearnedWorkerView(
        worker=learned.worker,
        picks=learned.picks,
        slower_percent=100 * (learned.speed - 1),
        drift_percent_per_hour=100 * learned.drift_per_hour,
        objects=tuple(
            LearnedObjectView(object=o.object, nominal=o.nominal, learned=o.learned, picks=o.picks)
            for o in learned.objects
        ),
    )


def link_view(cell: CellSnapshot) -> LinkView:
    """The robot link, for the supervisor."""
    link, robot = cell.link, cell.robot
    return LinkView(
        connected=link.connected,
        state=link.activity if link.connected else RobotActivity.OFFLINE,
        object=robot.object if robot is not None else None,
        x=link.x,
        version=link.version,
        problem=link.problem,
        refused_lines=link.refused,
        last_refused=link.last_refused,
        held=robot.object if robot is not None and cell.held else None,
        holding=link.holding,
        declined_picks=link.declined,
        declining=link.declining,
    )
