"""The executor: a clock-free state machine that makes kits by their plans (thesis 4.4).

It is fed timestamped events (`events.Event`) and answers with commands
(`events.Command`); it never sleeps, reads a clock or does I/O, so the simulator's event
loop and the live cell's wall-clock loop drive the same logic. It asks an injected planner
for plans and reports everything it decides to an injected recorder. What its plans assume
of each pick's duration comes from injected `DurationEstimates`: the station's nominal
durations, or durations learned from recorded picks (`cokitting.learning`), which then see
the executor's records to learn from.

Executing a plan: each agent follows its own sequence. Its next pick starts when the agent
is idle and (a) every pick that the plan puts before it and that conflicts with it (same
agent, or a crossing pair: robot at ``X_i <=`` human at ``X_j``) has ended; (b) in a first
schedule, a robot pick of an object in ``L`` waits for the end of the box change; (c) the
safety interlock: whatever the plan says, no agent starts a pick that would cross the
other agent's task under way; (d) the packing order: whatever the plan says, a pick never
starts before the picks it must follow (``before``) have ended.

Modes: ``human`` (the human changes the box, then picks everything), ``offline`` (one plan
per kit, ``F = 1``), ``online`` (as offline, plus a re-plan of the objects not yet started,
``F = 0``, when the human ends a pick or the box change, and when the idle robot's next
pick would cross the pick of a human who is late).

What the live cell tells it besides (offline and online modes re-plan on each, as what can
be done has changed): the robot's controller took its pick (`RobotStarted`: the pick's
start), the robot cannot be reached or is back (`RobotUnavailable`, `RobotAvailable`: the
rest of the kit is planned without it, or with it again; a pick it was given and never
took goes back to be planned), its pick under way did not reach the box (`RobotPickLost`),
and the worker's say (`WorkerChose`: an object pinned to an agent for the kit's plans).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from cokitting.execution.choices import HumanRemaining, Mode
from cokitting.execution.durations import (
    DurationEstimates,
    DurationModel,
    Lognormal,
    NominalDurations,
    ceil_ms,
)
from cokitting.execution.events import (
    ChangeBox,
    Command,
    Event,
    HumanDone,
    KitDone,
    KitStarted,
    RobotAvailable,
    RobotDone,
    RobotMoved,
    RobotPickLost,
    RobotStarted,
    RobotUnavailable,
    SetTimer,
    StartPick,
    TimerFired,
    WorkerChose,
)
from cokitting.execution.records import (
    BoxChangeDoneNote,
    Cause,
    ExecutedPick,
    FallbackNote,
    InputRecord,
    KitDoneNote,
    KitRecord,
    KitStart,
    KitStartedNote,
    MemoryRecorder,
    PickDoneNote,
    PlanRecord,
    Recorder,
    ReplanNote,
    TimerNote,
)
from cokitting.model import Agent, Instance, KitObject, Pick, Schedule, remaining_objects
from cokitting.scheduling import DEFAULT_TIME_LIMIT, build_problem, human_only_plan, solve

#: Decides a plan for an instance; the second argument is the previous plan, as a hint.
Planner = Callable[[Instance, Schedule | None], Schedule]

#: Where the human stands during the box change: the box end of the rack.
BOX_X = 0.0
#: Slack on time comparisons (seconds).
EPSILON = 1e-9


@dataclass(frozen=True)
class SolverPlanner:
    """`scheduling.solve` with a chosen backend and time limit, started from the hint."""

    solver: str = "cpsat"
    time_limit: float = DEFAULT_TIME_LIMIT

    def __call__(self, instance: Instance, hint: Schedule | None) -> Schedule:
        return solve(instance, solver=self.solver, time_limit=self.time_limit, hint=hint)


#: The scheduler's default backend, started from the previous plan.
default_planner: Planner = SolverPlanner()


class ExecutionError(RuntimeError):
    """An event that does not fit the run's state (a driver bug, or a wrong button press)."""


@dataclass(frozen=True)
class Kit:
    """One kit order: the objects to put in the box, as the scheduler sees them."""

    objects: tuple[KitObject, ...]

    def __post_init__(self) -> None:
        if not self.objects:
            raise ValueError("a kit needs at least one object")
        ids = [o.id for o in self.objects]
        if len(set(ids)) != len(ids):
            raise ValueError(f"a kit holds each object once, got {ids}")
        outside = sorted({i for o in self.objects for i in o.before} - set(ids))
        if outside:
            raise ValueError(f"the packing order names objects not in the kit: {outside}")

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(o.id for o in self.objects)


@dataclass(frozen=True)
class Settings:
    """How the executor runs: the mode, the instance parameters and the human's model."""

    mode: Mode
    alpha: float
    box_change_time: float
    robot_home_x: float
    human_remaining: HumanRemaining = HumanRemaining.ZERO
    human_durations: DurationModel = field(default_factory=DurationModel)


@dataclass
class _Task:
    """What an agent is doing: a pick of ``object``, or (``object`` None) the box change.

    ``expected`` is its duration as estimated when it started; ``from_x`` is where the agent
    was when it was given the task; ``confirmed`` is true once the robot's controller took
    the pick (`RobotStarted`).
    """

    object: str | None
    start: float
    nominal: float
    x: float
    expected: Lognormal
    from_x: float = BOX_X
    confirmed: bool = False


@dataclass(frozen=True)
class _ActivePlan:
    record: PlanRecord
    rank: dict[str, int]  # the plan's order of its picks
    sequence: dict[Agent, tuple[Pick, ...]]
    robot_waits_for_box: frozenset[str]  # rule (b): objects in L of a first schedule
    human_task_end: float | None  # planned end of the human's task under way at planning

    @classmethod
    def of(cls, record: PlanRecord, human_task_end: float | None) -> _ActivePlan:
        schedule = record.schedule
        ordered = sorted(schedule.picks, key=lambda p: (p.start, p.agent != Agent.HUMAN))
        waits: frozenset[str] = frozenset()
        if record.instance.first:
            problem = build_problem(record.instance)
            waits = frozenset(problem.ids[i] for i in problem.L)
        return cls(
            record=record,
            rank={p.object: k for k, p in enumerate(ordered)},
            sequence={agent: schedule.picks_of(agent) for agent in Agent},
            robot_waits_for_box=waits,
            human_task_end=human_task_end,
        )


def _unusable(instance: Instance, schedule: Schedule) -> str:
    """Why a plan cannot be followed (empty when it can): no plan, or not one of these objects."""
    if not schedule.solved:
        return f"the planner returned {schedule.status}"
    planned = sorted(p.object for p in schedule.picks)
    if planned != sorted(o.id for o in instance.objects):
        return f"the plan picks {planned}, not the objects to pick"
    for pick in schedule.picks:
        if pick.agent == Agent.ROBOT and not instance.object(pick.object).robot_can_pick:
            return f"the plan gives {pick.object} to the robot, which cannot pick it"
    for obj in instance.objects:  # rule (d) would hold a pick the plan puts first for ever
        for later in obj.before:
            if schedule.pick(later).start < schedule.pick(obj.id).end - EPSILON:
                return f"the plan starts {later} before {obj.id} is in the box"
    return ""


def _other(agent: Agent) -> Agent:
    return Agent.ROBOT if agent == Agent.HUMAN else Agent.HUMAN


def crosses(robot_x: float, human_x: float) -> bool:
    """A robot pick at ``robot_x`` and a human task at ``human_x`` may not overlap in time."""
    return robot_x <= human_x


class Executor:
    """Runs ``kits`` one after the other; feed it events, carry out the commands it returns."""

    def __init__(
        self,
        kits: Sequence[Kit],
        settings: Settings,
        planner: Planner = default_planner,
        recorder: Recorder | None = None,
        durations: DurationEstimates | None = None,
    ) -> None:
        """``durations``: what the plans assume of each pick (by default the station's
        nominal durations, varying by ``settings.human_durations``)."""
        if not kits:
            raise ValueError("a run needs at least one kit")
        if settings.box_change_time < 0:
            raise ValueError("box_change_time must be >= 0")
        self.kits = tuple(kits)
        self.settings = settings
        self.planner = planner
        self.recorder: Recorder = recorder if recorder is not None else MemoryRecorder()
        self.durations: DurationEstimates = durations or NominalDurations(settings.human_durations)
        self._now = float("-inf")
        self._kit = -1
        self._active = False
        self._human: _Task | None = None
        self._robot: _Task | None = None
        self._human_x = BOX_X
        self._robot_x = settings.robot_home_x
        self._timers: set[float] = set()
        self._position: RobotMoved | None = None  # the last position report not recorded
        self._robot_available = True
        self._reset_kit_state()

    def _reset_kit_state(self) -> None:
        self._objects: dict[str, KitObject] = {}
        self._pending: set[str] = set()
        self._ended: set[str] = set()
        self._picks: list[ExecutedPick] = []
        self._kit_start = 0.0
        self._box_change_end: float | None = None
        self._plans: list[PlanRecord] = []
        self._plan: _ActivePlan | None = None
        self._pins: dict[str, Agent] = {}  # the worker's say, for this kit

    # ---- state the drivers may look at -------------------------------------------------

    @property
    def finished(self) -> bool:
        """Every kit is done."""
        return not self._active and self._kit == len(self.kits) - 1

    @property
    def kit(self) -> int:
        """The index of the kit under way (or of the last one done); -1 before the first."""
        return self._kit

    @property
    def plan(self) -> PlanRecord | None:
        """The plan being followed."""
        return None if self._plan is None else self._plan.record

    @property
    def robot_x(self) -> float:
        return self._robot_x

    @property
    def robot_available(self) -> bool:
        """Whether the plans count on the robot (`RobotUnavailable`, `RobotAvailable`)."""
        return self._robot_available

    @property
    def box_change_end(self) -> float | None:
        """When the box of the kit under way was changed (None: not yet, or no kit under
        way); until then no object may go in."""
        return self._box_change_end if self._active else None

    @property
    def pins(self) -> dict[str, Agent]:
        """The worker's say for the kit under way: object to agent."""
        return dict(self._pins)

    @property
    def human_x(self) -> float:
        return self._human_x

    # ---- the one entry point -----------------------------------------------------------

    def feed(self, event: Event) -> list[Command]:
        """React to ``event``; the commands returned are to be carried out at its time."""
        if event.time < self._now - EPSILON:
            raise ExecutionError(f"event at {event.time} s is older than the last ({self._now} s)")
        self._now = max(self._now, event.time)
        t = event.time
        if isinstance(event, RobotMoved):
            self._robot_x = event.x
            self._position = event
            return []
        if isinstance(event, WorkerChose):  # refused before it is recorded: a person's say
            problem = self.choice_problem(event.object, event.agent)  # may come too late
            if problem:
                raise ExecutionError(f"the worker's say at {t} s: {problem}")
        self._record_input(event)
        match event:
            case KitStarted():
                return self._start_kit(t)
            case HumanDone():
                return self._human_done(t)
            case RobotDone():
                return self._robot_done(t)
            case TimerFired():
                self._timers.discard(t)
                if not self._active:
                    return []
                self.recorder.record(TimerNote(t, self._kit))
                return self._advance(t)
            case RobotStarted():
                return self._robot_started(t)
            case RobotPickLost():
                return self._robot_pick_lost(t)
            case RobotUnavailable():
                return self._robot_availability(t, available=False)
            case RobotAvailable():
                return self._robot_availability(t, available=True)
            case WorkerChose(object=object_id, agent=agent):
                return self._worker_chose(t, object_id, agent)
        raise ExecutionError(f"unknown event {event!r}")

    def _record_input(self, event: Event) -> None:
        """Record ``event`` as fed, after the last position report before it (the one the
        decisions on ``event`` will see)."""
        kit = self._kit + 1 if isinstance(event, KitStarted) else self._kit
        if self._position is not None:
            self.recorder.record(InputRecord(max(self._kit, 0), self._position))
            self._position = None
        self.recorder.record(InputRecord(max(kit, 0), event))

    # ---- events ------------------------------------------------------------------------

    def _start_kit(self, t: float) -> list[Command]:
        if self._active:
            raise ExecutionError(f"kit {self._kit} is still under way at {t} s")
        if self.finished:
            raise ExecutionError("every kit of the run is done")
        self._kit += 1
        self._reset_kit_state()
        kit = self.kits[self._kit]
        self._active = True
        self._kit_start = t
        self._objects = {o.id: o for o in kit.objects}
        self._pending = set(kit.ids)
        tb = self.settings.box_change_time
        self._human = _Task(None, t, tb, BOX_X, self.settings.human_durations.around(tb))
        self._human_x = BOX_X
        self.recorder.record(KitStart(self._kit, kit.ids, t))
        self.recorder.record(KitStartedNote(t, self._kit, kit.ids))
        instance = Instance(
            objects=self._planned(kit.objects, t),
            alpha=self.settings.alpha,
            box_change_time=tb,
            first=True,
        )
        self._make_plan(t, Cause.KIT_START, instance, hint=None, human_task_end=t + tb)
        return [ChangeBox(t, self._kit, tb), *self._advance(t)]

    def _human_done(self, t: float) -> list[Command]:
        task = self._human
        if task is None:
            raise ExecutionError(f"the human reported done at {t} s but had no task")
        self._human = None
        if task.object is None:
            self._box_change_end = t
            self.recorder.record(BoxChangeDoneNote(t, self._kit))
            cause = Cause.BOX_CHANGE_DONE
        else:
            self._finish_pick(Agent.HUMAN, task, t)
            cause = Cause.HUMAN_DONE
        if self.settings.mode == Mode.ONLINE and self._pending:
            self._replan(t, cause)
        return self._advance(t)

    def _robot_done(self, t: float) -> list[Command]:
        task = self._robot
        if task is None or task.object is None:
            raise ExecutionError(f"the robot reported done at {t} s but had no pick")
        self._robot = None
        self._finish_pick(Agent.ROBOT, task, t)
        return self._advance(t)

    def _robot_started(self, t: float) -> list[Command]:
        task = self._robot
        if task is None or task.object is None or task.confirmed:
            raise ExecutionError(f"the robot's controller took a pick at {t} s, none was given")
        task.start, task.confirmed = t, True
        return []

    def _robot_pick_lost(self, t: float) -> list[Command]:
        if self._robot is None:
            raise ExecutionError(f"the robot's pick was lost at {t} s, but it had none")
        self._withdraw(Agent.ROBOT, back=False)  # the flange is where it was reported
        self._replan_now(t, Cause.ROBOT_PICK_LOST)
        return self._advance(t)

    def _robot_availability(self, t: float, *, available: bool) -> list[Command]:
        if available == self._robot_available:
            return []
        self._robot_available = available
        if not self._active:
            return []
        robot = self._robot
        if not available and robot is not None and not robot.confirmed:
            self._withdraw(Agent.ROBOT)
        self._replan_now(t, Cause.ROBOT_AVAILABLE if available else Cause.ROBOT_UNAVAILABLE)
        return self._advance(t)

    def choice_problem(self, object_id: str, agent: Agent) -> str:
        """Why the worker cannot give ``object_id`` to ``agent`` now (empty when they can)."""
        if not self._active:
            return "no kit is under way"
        obj = self._objects.get(object_id)
        if obj is None:
            return f"{object_id} is not in kit {self._kit + 1}"
        if object_id in self._ended:
            return f"{object_id} is in the box already"
        if self.settings.mode == Mode.HUMAN:
            return "in human mode the worker picks everything"
        task, other = self._task(agent), self._task(_other(agent))
        if task is not None and task.object == object_id:
            return f"{object_id} is being picked by the {agent.value} already"
        if agent == Agent.ROBOT and not obj.robot_can_pick:
            return f"the robot cannot pick {object_id}"
        if agent == Agent.ROBOT and not self._robot_available:
            return "the robot is unavailable"
        if other is not None and other.object == object_id:
            if other.confirmed:
                return f"the robot has started {object_id}"
            return ""
        plan = self._plan
        planned = [] if plan is None else plan.sequence[agent]
        if any(p.object == object_id for p in planned):
            return f"the plan gives {object_id} to the {agent.value} already"
        return ""

    def _worker_chose(self, t: float, object_id: str, agent: Agent) -> list[Command]:
        other = self._task(_other(agent))
        if other is not None and other.object == object_id:
            self._withdraw(_other(agent))
        self._pins[object_id] = agent
        self._replan_now(t, Cause.WORKER_CHOICE)
        return self._advance(t)

    def _withdraw(self, agent: Agent, *, back: bool = True) -> None:
        """Take back the pick given to ``agent`` and not made: its object is to plan again;
        ``back``: the agent is where it was when given it."""
        task = self._task(agent)
        assert task is not None and task.object is not None
        self._pending.add(task.object)
        if agent == Agent.HUMAN:
            self._human = None
            self._human_x = task.from_x
        else:
            self._robot = None
            if back:
                self._robot_x = task.from_x

    def _replan_now(self, t: float, cause: Cause) -> None:
        """A re-plan for a change of what can be done, in either mode that plans."""
        if self.settings.mode != Mode.HUMAN and self._pending:
            self._replan(t, cause)

    def _finish_pick(self, agent: Agent, task: _Task, t: float) -> None:
        assert task.object is not None
        obj = self._objects[task.object]
        pick = ExecutedPick(
            kit=self._kit,
            object=obj.id,
            agent=agent,
            start=task.start,
            end=t,
            x=obj.x,
            strain=obj.strain,
            nominal_duration=task.nominal,
        )
        self._ended.add(obj.id)
        self._picks.append(pick)
        self.recorder.record(pick)
        self.recorder.record(PickDoneNote(t, self._kit, agent, obj.id))

    # ---- deciding what happens next ----------------------------------------------------

    def _advance(self, t: float) -> list[Command]:
        commands = self._dispatch(t)
        if self.settings.mode == Mode.ONLINE:
            end = self._late_human_end()
            if end is not None and self._replan_for_robot(t, end):
                self._replan(t, Cause.ROBOT_BLOCKED)
                commands += self._dispatch(t)
                end = self._late_human_end()
            if end is not None and t < end - EPSILON and end not in self._timers:
                self._timers.add(end)  # the human is not late yet: look again then
                commands.append(SetTimer(t, end))
        commands += self._finish_kit_if_done(t)
        return commands

    def _replan_for_robot(self, t: float, human_end: float) -> bool:
        """The human is late, and time has moved since the last plan (no re-plan loop while
        the human's remaining time is taken as 0)."""
        assert self._plan is not None
        return t >= human_end - EPSILON and t > self._plan.record.time + EPSILON

    def _dispatch(self, t: float) -> list[Command]:
        """Start every next pick that may start now."""
        commands: list[Command] = []
        for agent in (Agent.HUMAN, Agent.ROBOT):
            if self._task(agent) is not None:
                continue
            pick = self.next_pick(agent)
            if pick is None or not self._may_start(pick):
                continue
            obj = self._objects[pick.object]
            nominal = self._nominal(agent, obj)
            expected = self.durations.distribution(agent, obj.id, nominal, t)
            at = self._human_x if agent == Agent.HUMAN else self._robot_x
            task = _Task(obj.id, t, nominal, obj.x, expected, from_x=at)
            self._pending.discard(obj.id)
            if agent == Agent.HUMAN:
                self._human, self._human_x = task, obj.x
            else:
                self._robot, self._robot_x = task, obj.x
            commands.append(StartPick(t, self._kit, agent, obj.id, obj.x, nominal))
        return commands

    def _task(self, agent: Agent) -> _Task | None:
        return self._human if agent == Agent.HUMAN else self._robot

    def _nominal(self, agent: Agent, obj: KitObject) -> float:
        if agent == Agent.HUMAN:
            return obj.human_duration
        assert obj.robot_duration is not None
        return obj.robot_duration

    def next_pick(self, agent: Agent) -> Pick | None:
        """The agent's next pick by the plan being followed, among those not started."""
        if self._plan is None:
            return None
        for pick in self._plan.sequence[agent]:
            if pick.object in self._pending:
                return pick
        return None

    def _conflict(self, a: Pick, b: Pick) -> bool:
        if a.agent == b.agent:
            return True
        robot, human = (a, b) if a.agent == Agent.ROBOT else (b, a)
        return crosses(self._objects[robot.object].x, self._objects[human.object].x)

    def _may_start(self, pick: Pick) -> bool:
        plan = self._plan
        assert plan is not None
        rank = plan.rank[pick.object]
        for other in plan.record.schedule.picks:
            if (
                plan.rank[other.object] < rank
                and other.object not in self._ended
                and self._conflict(pick, other)
            ):
                return False  # rule (a)
        if (
            pick.agent == Agent.ROBOT
            and pick.object in plan.robot_waits_for_box
            and self._box_change_end is None
        ):
            return False  # rule (b)
        if any(pick.object in o.before and o.id not in self._ended for o in self._objects.values()):
            return False  # rule (d)
        x = self._objects[pick.object].x
        if pick.agent == Agent.ROBOT:
            other_task = self._human
            return other_task is None or not crosses(x, other_task.x)  # rule (c)
        other_task = self._robot
        return other_task is None or not crosses(other_task.x, x)  # rule (c)

    def _late_human_end(self) -> float | None:
        """When the idle robot's next pick would cross the human's pick under way: the end
        the plan expects of that human pick. None when the robot is not held up so."""
        human, plan = self._human, self._plan
        if self._robot is not None or human is None or human.object is None or plan is None:
            return None
        pick = self.next_pick(Agent.ROBOT)
        if pick is None or not crosses(self._objects[pick.object].x, human.x):
            return None
        if human.object in plan.rank:
            return plan.record.time + plan.record.schedule.pick(human.object).end
        return plan.human_task_end

    def _finish_kit_if_done(self, t: float) -> list[Command]:
        if not self._active or self._pending or self._human or self._robot:
            return []
        first = self._plans[0]
        assert self._box_change_end is not None
        kit = KitRecord(
            kit=self._kit,
            objects=self.kits[self._kit].ids,
            start=self._kit_start,
            end=t,
            box_change_end=self._box_change_end,
            picks=tuple(self._picks),
            alpha=self.settings.alpha,
            t_max=first.schedule.t_max,
            s_max=first.schedule.s_max,
            plans=len(self._plans),
        )
        self._active = False
        self.recorder.record(KitDoneNote(t, self._kit))
        self.recorder.record(kit)
        return [KitDone(t, self._kit, last=self._kit == len(self.kits) - 1)]

    # ---- plans -------------------------------------------------------------------------

    def _replan(self, t: float, cause: Cause) -> None:
        """Plan the objects not yet started, from the agents' current state (F = 0)."""
        kit = self.kits[self._kit]
        pending = [o.id for o in kit.objects if o.id in self._pending]
        objects = self._planned(remaining_objects(kit.objects, pending), t)
        t_rem_h = self._human_remaining(t)
        robot = self._robot
        t_rem_r = 0.0
        if robot is not None:
            t_rem_r = ceil_ms(max(robot.start + robot.expected.mean - t, 0.0))
        # X_ris^r: the flange's reported position, but never right of the object of the pick
        # under way: a flange on its way out will still reach it, and the interlock keeps
        # the human clear of it until the pick ends.
        robot_x = self._robot_x if robot is None else min(self._robot_x, robot.x)
        instance = Instance(
            objects=objects,
            alpha=self.settings.alpha,
            box_change_time=self.settings.box_change_time,
            first=False,
            human_remaining=t_rem_h,
            robot_remaining=t_rem_r,
            human_x=self._human_x,
            robot_x=robot_x,
            human_task_before=self._task_before(self._human, kit, pending),
            robot_task_before=self._task_before(robot, kit, pending),
        )
        human_task_end = None if self._human is None else t + t_rem_h
        self._make_plan(t, cause, instance, self._hint(t), human_task_end)

    @staticmethod
    def _task_before(task: _Task | None, kit: Kit, pending: list[str]) -> tuple[str, ...]:
        """The objects not started that the packing order puts after the pick under way."""
        if task is None or task.object is None:
            return ()
        return remaining_objects(kit.objects, [task.object, *pending])[0].before

    def _human_remaining(self, t: float) -> float:
        task = self._human
        if task is None or self.settings.human_remaining == HumanRemaining.ZERO:
            return 0.0
        return ceil_ms(task.expected.expected_remaining(t - task.start))

    def _planned(self, objects: Sequence[KitObject], t: float) -> tuple[KitObject, ...]:
        """The objects as a plan made at ``t`` sees them: with the durations it assumes,
        pinned by the worker's say, and none the robot's while it is unavailable."""
        planned = []
        for obj in objects:
            update: dict[str, object] = {}
            human = self.durations.planning_duration(Agent.HUMAN, obj.id, obj.human_duration, t)
            robot = obj.robot_duration
            if robot is not None:
                robot = self.durations.planning_duration(Agent.ROBOT, obj.id, robot, t)
            if (human, robot) != (obj.human_duration, obj.robot_duration):
                update |= {"human_duration": human, "robot_duration": robot}
            pin = self._pins.get(obj.id, obj.agent)
            if not self._robot_available and obj.robot_can_pick:
                update["robot_can_pick"] = False
                pin = None if pin == Agent.ROBOT else pin
            if pin != obj.agent:
                update["agent"] = pin
            planned.append(obj.model_copy(update=update) if update else obj)
        return tuple(planned)

    def _hint(self, t: float) -> Schedule | None:
        """The plan being followed, restricted to the objects not started, as of ``t``."""
        if self._plan is None:
            return None
        record = self._plan.record
        shift = record.time - t
        picks = tuple(
            Pick(
                object=p.object,
                agent=p.agent,
                start=max(p.start + shift, 0.0),
                end=max(p.start + shift, 0.0) + (p.end - p.start),
            )
            for p in record.schedule.picks
            if p.object in self._pending
        )
        return record.schedule.model_copy(update={"picks": picks})

    def _make_plan(
        self,
        t: float,
        cause: Cause,
        instance: Instance,
        hint: Schedule | None,
        human_task_end: float | None,
    ) -> None:
        fallback = False
        if self.settings.mode == Mode.HUMAN or not self._robot_available:
            schedule = human_only_plan(instance)
        else:
            schedule = self.planner(instance, hint)
            problem = _unusable(instance, schedule)
            if problem:
                fallback = True
                self.recorder.record(FallbackNote(t, self._kit, problem))
                schedule = human_only_plan(instance)
        record = PlanRecord(
            kit=self._kit,
            number=len(self._plans),
            time=t,
            cause=cause,
            instance=instance,
            schedule=schedule,
            fallback=fallback,
        )
        self._plans.append(record)
        self._plan = _ActivePlan.of(record, human_task_end)
        self.recorder.record(record)
        if cause != Cause.KIT_START:
            self.recorder.record(ReplanNote(t, self._kit, cause))
