"""The coordinator: the executor of the simulator, run on the wall clock in the live cell.

It is the asyncio shell around the clock-free `execution.Executor`. Its inputs are the
worker's presses of "done" (from the screen, or from the button wired to the robot), the
robot link's reports and the timers the executor asks for; each is stamped with the run
clock, fed to the executor, and the commands that come back are carried out: an
instruction on the worker's screen, a pick sent to the robot, a timer armed, the next kit
begun. Everything the executor decides, and what the coordinator itself does (`CellNote`),
goes to the run store as it happens, so a live run is reported like a simulated one, and
a coordinator restarted mid-kit resumes the run from the store (`resume`).

The screens are pure functions of `snapshot` (`views`, `gantt`). The robot is any
`RobotLink`: the TCP driver in the cell, `FakeRobotLink` in tests; the wall clock any
`TimeSource`.

Safety: the executor's interlock already keeps the robot from a pick that would cross
the worker's task under way; the coordinator checks again before it sends a pick
(`interlock`), and holds the pick back while it would cross. A press with nothing to
confirm, a press of an instruction already confirmed, or a second press too soon after an
instruction appeared is ignored and noted.
"""

from __future__ import annotations

import asyncio
import contextlib
import copy
import functools
import logging
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace

from cokitting.cell import views
from cokitting.cell.clock import RunClock, SystemTime, Timer, TimeSource
from cokitting.cell.gantt import kit_so_far, live_gantt_svg
from cokitting.cell.hub import Hub
from cokitting.cell.interlock import Interlock
from cokitting.cell.link import (
    ButtonPressed,
    FlangeMoved,
    LinkDown,
    LinkEvent,
    LinkUp,
    RobotAccepted,
    RobotBusyError,
    RobotFinished,
    RobotLink,
    RobotRefused,
)
from cokitting.cell.resume import MissingOnly, ReplayPlanner, ResumeError
from cokitting.cell.setup import CellSetup
from cokitting.cell.snapshot import (
    CellSnapshot,
    HumanTask,
    LearnedObject,
    LearnedWorker,
    LinkState,
    RobotActivity,
    RobotTask,
)
from cokitting.cell.views import SupervisorView, WorkerView
from cokitting.execution import (
    BOX_X,
    BoxChangeDoneNote,
    ChangeBox,
    Command,
    Event,
    ExecutedPick,
    Executor,
    FallbackNote,
    Fanout,
    HumanDone,
    KitDone,
    KitDoneNote,
    KitRecord,
    KitStart,
    KitStarted,
    KitStartedNote,
    MemoryRecorder,
    PickDoneNote,
    PlanDurations,
    Planner,
    PlanRecord,
    Record,
    Recorder,
    RobotDone,
    RobotMoved,
    SetTimer,
    StartPick,
    TimerFired,
)
from cokitting.learning import LearnedDurations, read_document
from cokitting.model import Agent
from cokitting.store import (
    CellNote,
    CoordinatorResumedNote,
    CoordinatorStartedNote,
    CoordinatorStoppedNote,
    FaultNote,
    LinkDownNote,
    LinkUpNote,
    PressIgnoredNote,
    PressResult,
    PressSource,
    RobotJobNote,
    RobotRenumberedNote,
    RobotUnexpectedNote,
    RunConfig,
    RunKind,
    RunStatus,
    RunStore,
    RunWriter,
    StoredRun,
    describe,
)

log = logging.getLogger(__name__)

#: How many recent events the supervisor sees.
EVENTS_SHOWN = 40
#: The executor's records that have a line in the supervisor's event list.
_SHOWN = (
    PlanRecord,
    KitStartedNote,
    BoxChangeDoneNote,
    PickDoneNote,
    KitDoneNote,
    FallbackNote,
)


@dataclass(frozen=True)
class _Press:
    source: PressSource
    token: int | None
    time: float
    answer: asyncio.Future[PressResult] | None


@dataclass(frozen=True)
class _Timer:
    at: float


@dataclass(frozen=True)
class _Wake:
    """Nothing happened; look whether a kit is to be started (after a start or resume)."""


_Input = _Press | _Timer | _Wake | LinkEvent


class Coordinator:
    """One live run: ``start`` it (a new run, or ``resume`` one), then `close` it."""

    def __init__(
        self,
        setup: CellSetup,
        link: RobotLink,
        store: RunStore,
        planner: Planner,
        *,
        resume: int | None = None,
        time_source: TimeSource | None = None,
    ) -> None:
        self.setup = setup
        self.link = link
        self.store = store
        self.planner = planner
        self.resume_id = resume
        self.time_source = time_source or SystemTime()
        self.executor: Executor | None = None
        self.writer: RunWriter | None = None
        self.learned: LearnedDurations | None = None  # the plans' durations, when learned
        self.clock = RunClock(self.time_source.time(), self.time_source)
        self.finished = asyncio.Event()
        self._recent = MemoryRecorder()  # the executor's records not taken in yet
        self._kit_picks: list[ExecutedPick] = []
        self._kits_done: list[KitRecord] = []
        self._inputs: asyncio.Queue[_Input] = asyncio.Queue()
        self._feeding = asyncio.Lock()
        self._tasks: list[asyncio.Task[None]] = []
        self._timers: dict[float, Timer] = {}
        self._human: HumanTask | None = None
        self._robot: RobotTask | None = None
        self._interlock = Interlock()
        self._between_kits = True
        self._kit_start = 0.0
        self._done: dict[str, Agent] = {}
        self._fault = ""
        self._activity = RobotActivity.OFFLINE
        self._robot_x: float | None = None
        self._token = int(self.time_source.time() * 1000) % 1_000_000_000  # unique on restart
        self._resumed_timers: set[float] = set()
        self._log: deque[str] = deque(maxlen=EVENTS_SHOWN)
        self._version = 0
        self.worker_views: Hub[WorkerView] = Hub(views.worker_view(self.snapshot()))

    # ---- life cycle --------------------------------------------------------------------

    @property
    def run_id(self) -> int | None:
        return None if self.writer is None else self.writer.run_id

    async def start(self) -> None:
        """Begin the run (or resume it), connect to the robot, and start the first kit."""
        if self.resume_id is None:
            await asyncio.to_thread(self._begin)
        else:
            await asyncio.to_thread(self._resume, self.resume_id)
        self.link.start()
        self._tasks.append(asyncio.create_task(self._forward_link(), name="link-events"))
        self._tasks.append(asyncio.create_task(self._consume(), name="coordinator"))
        await self._inputs.put(_Wake())
        self._publish()

    async def close(self) -> None:
        """Stop; a run not finished stays in the store, to be resumed."""
        async with self._feeding:  # let a decision under way be carried out
            for handle in self._timers.values():
                handle.cancel()
            for task in self._tasks:
                task.cancel()
        for task in self._tasks:
            with contextlib.suppress(asyncio.CancelledError):
                await task
        self._tasks.clear()
        await self.link.close()
        if self.writer is not None and not self.finished.is_set():
            self._note(CoordinatorStoppedNote(*self._stamp()))

    async def settled(self) -> None:
        """Wait until every input so far, the link's reports included, has been handled
        (for tests, and tools that drive a cell step by step)."""
        while True:
            await self.link.events.join()
            await self._inputs.join()
            if self.link.events.empty() and self._inputs.empty():
                return

    def _learned_durations(
        self, config: RunConfig, worker: str, before_run: int | None
    ) -> LearnedDurations | None:
        """The model a run's plans learn with: the exported one it started from, or one
        fitted from the worker's picks recorded before the run (all of them for a new run;
        a resumed run's own picks come again through the replay). None: nominal plans."""
        if config.durations != PlanDurations.LEARNED:
            return None
        if config.worker_model is not None:
            return read_document(config.worker_model, "the run's worker model")[1]
        model = copy.deepcopy(self.setup.learned) if self.setup.learned else LearnedDurations()
        picks = self.store.worker_picks(worker, self.setup.station, before_run=before_run)
        model.observe_recorded(*picks.columns)
        return model

    def _recorders(self, first: Recorder) -> Fanout:
        """Where the executor's records go: ``first`` (the store), the screens, the model."""
        learning = () if self.learned is None else (self.learned,)
        return Fanout((first, self._recent, *learning))

    def _begin(self) -> None:
        self.learned = self._learned_durations(self.setup.config, self.setup.worker, None)
        self.writer = self.store.begin(
            kind=RunKind.LIVE,
            mode=self.setup.settings.mode,
            station=self.setup.station,
            config=self.setup.config.model_copy(update={"epoch": self.clock.epoch}),
            label="live cell",
            worker=self.setup.worker,
        )
        self.executor = Executor(
            self.setup.kits,
            self.setup.settings,
            planner=self.planner,
            recorder=self._recorders(self.writer),
            durations=self.learned,
        )
        self._note(CoordinatorStartedNote(*self._stamp(), run=self.writer.run_id))

    def _resume(self, run_id: int) -> None:
        stored = self.store.load(run_id)
        summary = stored.summary
        if summary.kind != RunKind.LIVE or summary.status != RunStatus.RUNNING:
            raise ResumeError(f"run {run_id} is a {summary.status} {summary.kind} run")
        if summary.config.orders != tuple(kit.ids for kit in self.setup.kits):
            raise ResumeError(f"run {run_id} was made of other kits than this station's")
        if summary.mode != self.setup.settings.mode:
            raise ResumeError(f"run {run_id} ran in {summary.mode} mode")
        if summary.config.epoch is None:
            raise ResumeError(f"run {run_id} did not record when its clock started")
        self.clock = RunClock(summary.config.epoch, self.time_source)
        self.writer = self.store.writer(run_id)
        if stored.inputs_derived:  # a run of schema 1: its inputs are recorded from now on
            self.writer.record_all(stored.inputs)
        missing = MissingOnly.over(self.writer, stored)
        worker = summary.worker or self.setup.worker
        self.learned = self._learned_durations(summary.config, worker, run_id)
        self.executor = Executor(
            self.setup.kits,
            self.setup.settings,
            planner=ReplayPlanner(stored.plans, self.planner),
            recorder=self._recorders(missing),
            durations=self.learned,
        )
        pending_timers: set[float] = set()
        for record in stored.inputs:
            self._apply(record.event, self.executor.feed(record.event), pending_timers)
        if missing.unmatched_picks:
            raise ResumeError(
                f"run {run_id} does not replay: stored picks {sorted(missing.unmatched_picks)} "
                "were not made again"
            )
        self.clock.not_before(stored.inputs[-1].time if stored.inputs else 0.0)
        self._take_in(say=False)
        self._adopt_robot_pick(stored)
        self._resumed_timers = pending_timers
        self._note(CoordinatorResumedNote(*self._stamp(), picks=len(stored.picks)))

    def _adopt_robot_pick(self, stored: StoredRun) -> None:
        """Hand the link the robot's pick under way at the stop, if it had been sent."""
        robot = self._robot
        if robot is None:
            return
        for note in reversed(stored.notes):
            if isinstance(note, RobotJobNote | RobotRenumberedNote) and note.kit == robot.kit:
                if note.object == robot.object:
                    self._robot = replace(robot, job=note.job)
                    self.link.adopt(note.job, robot.object)
                return

    # ---- inputs ------------------------------------------------------------------------

    async def press(self, source: PressSource, token: int | None = None) -> PressResult:
        """The worker pressed "done"; the answer says whether it confirmed anything."""
        answer: asyncio.Future[PressResult] = asyncio.get_running_loop().create_future()
        await self._inputs.put(_Press(source, token, self.clock.now(), answer))
        return await answer

    async def _forward_link(self) -> None:
        while True:
            await self._inputs.put(await self.link.events.get())
            self.link.events.task_done()

    async def _consume(self) -> None:
        for at in self._resumed_timers:
            self._arm(at)
        while True:
            item = await self._inputs.get()
            try:
                await self._handle(item)
            except Exception as exc:  # a bug, or the store failing: stop safely, say why
                log.exception("the run cannot go on")
                self._set_fault(str(exc) or type(exc).__name__)
                if isinstance(item, _Press) and item.answer and not item.answer.done():
                    item.answer.set_result(PressResult.NOTHING_TO_CONFIRM)
            finally:
                self._publish()
                self._inputs.task_done()

    async def _handle(self, item: _Input) -> None:
        if self._fault or self.executor is None:
            if isinstance(item, _Press) and item.answer is not None:
                item.answer.set_result(PressResult.NOTHING_TO_CONFIRM)
            return
        match item:
            case _Press():
                result = self._check_press(item)
                if item.answer is not None:
                    item.answer.set_result(result)
                if result == PressResult.ACCEPTED:
                    await self._feed(HumanDone(self.clock.now()))
                else:
                    self._note(PressIgnoredNote(*self._stamp(), item.source, result))
            case _Timer(at=at):
                self._timers.pop(at, None)
                await self._feed(TimerFired(max(at, self.clock.now())))
            case ButtonPressed():
                await self._handle(_Press(PressSource.BUTTON, None, self.clock.now(), None))
                return
            case RobotFinished(job=job, object=object_id):
                robot = self._robot
                if robot is None or robot.job != job:
                    self._note(RobotUnexpectedNote(*self._stamp(), job, object_id))
                else:
                    await self._feed(RobotDone(self.clock.now()))
            case RobotAccepted(job=job, object=object_id):
                self._activity = RobotActivity.PICKING
                robot = self._robot
                if robot is not None and robot.object == object_id and robot.job != job:
                    self._robot = replace(robot, job=job)  # numbered after the controller's
                    self._note(RobotRenumberedNote(*self._stamp(), job, object_id))
            case FlangeMoved(x=x):
                self._robot_x = x
                self.executor.feed(RobotMoved(self.clock.now(), x))
            case LinkUp(controller=name):
                picking = self._robot is not None and self._robot.job is not None
                self._activity = RobotActivity.PICKING if picking else RobotActivity.IDLE
                self._note(LinkUpNote(*self._stamp(), name))
            case LinkDown(reason=reason):
                self._activity = RobotActivity.OFFLINE
                self._note(LinkDownNote(*self._stamp(), reason))
            case RobotRefused(object=object_id, reason=reason):
                self._set_fault(f"the robot refused object {object_id}: {reason}")
                return
        if self._between_kits and not self.executor.finished:
            await self._feed(KitStarted(self.clock.now()))
        self._send_robot_pick()

    def _check_press(self, press: _Press) -> PressResult:
        human = self._human
        if human is None:
            return PressResult.NOTHING_TO_CONFIRM
        if press.token is not None and press.token != human.token:
            return PressResult.ALREADY_CONFIRMED
        if press.time - human.shown_at < self.setup.press_guard:
            return PressResult.TOO_SOON
        return PressResult.ACCEPTED

    # ---- the executor ------------------------------------------------------------------

    async def _feed(self, event: Event) -> None:
        """Feed the executor (off the event loop: it may plan) and take in its commands."""
        assert self.executor is not None
        async with self._feeding:
            commands = await asyncio.to_thread(self.executor.feed, event)
            self._take_in(say=True)
            timers: set[float] = set()
            self._apply(event, commands, timers)
            for at in timers:
                self._arm(at)

    def _take_in(self, *, say: bool) -> None:
        """Keep what the screens need of the executor's new records (and, if ``say``, put
        them in the supervisor's event list)."""
        records: list[Record] = self._recent.records
        self._recent.records = []
        for record in records:
            match record:
                case KitStart():
                    self._kit_picks = []
                case ExecutedPick():
                    self._kit_picks.append(record)
                case KitRecord():
                    self._kits_done.append(record)
            if say and isinstance(record, _SHOWN):
                self._log_line(describe(record), record.time)

    def _apply(self, event: Event, commands: Sequence[Command], timers: set[float]) -> None:
        """Bring the coordinator's state up to ``event`` and its commands; the timers asked
        for are added to ``timers``. Live and in a replay alike, nothing is sent here."""
        if isinstance(event, HumanDone) and self._human is not None:
            if self._human.object is not None:
                self._done[self._human.object] = Agent.HUMAN
            self._human = None
        elif isinstance(event, RobotDone) and self._robot is not None:
            self._done[self._robot.object] = Agent.ROBOT
            self._robot = None
            if self._activity != RobotActivity.OFFLINE:
                self._activity = RobotActivity.IDLE
        elif isinstance(event, TimerFired):
            timers.difference_update({at for at in timers if at <= event.time})  # they fired
        for command in commands:
            match command:
                case ChangeBox(time=t, nominal_duration=nominal):
                    self._show_human(None, BOX_X, t, nominal)
                case StartPick(
                    agent=Agent.HUMAN, object=object_id, x=x, time=t, nominal_duration=nominal
                ):
                    self._show_human(object_id, x, t, nominal)
                case StartPick(object=object_id, x=x, time=t, kit=kit, nominal_duration=nominal):
                    self._robot = RobotTask(object_id, x, kit, t, nominal)
                case SetTimer(at=at):
                    timers.add(at)
                case KitDone(last=last):
                    self._between_kits = True
                    if last:
                        self._finish_run()
        if isinstance(event, KitStarted):
            self._between_kits = False
            self._kit_start = event.time
            self._done = {}

    def _show_human(self, object_id: str | None, x: float, t: float, nominal: float) -> None:
        self._token = (self._token + 1) % 1_000_000_000
        self._human = HumanTask(self._token, object_id, x, t, self.clock.now(), nominal)

    def _arm(self, at: float) -> None:
        if at not in self._timers:
            self._timers[at] = self.clock.at(
                at, functools.partial(self._inputs.put_nowait, _Timer(at))
            )

    # ---- the robot ---------------------------------------------------------------------

    def _send_robot_pick(self) -> None:
        """Hand the robot its pick, unless it would cross the worker's task under way.

        Only while the link is up: the crossing is checked against the worker's task at the
        moment the pick goes out, and the job number is then final (after the controller's
        last job). A pick decided while the link is down goes out when it is back.
        """
        robot = self._robot
        if robot is None or robot.job is not None or self._fault or not self.link.connected:
            return
        time, kit = self._stamp()
        clear, hold = self._interlock.clear(robot, self._human, time=time, kit=kit)
        if hold is not None:
            self._note(hold)
        if not clear:
            return
        job = self.link.next_job  # noted before the line goes out: a coordinator killed
        self._note(RobotJobNote(time, kit, job, robot.object))  # in between resumes with
        try:  # the pick taken over, not sent a second time
            sent = self.link.pick(robot.object)
        except (RobotBusyError, ValueError) as exc:
            self._set_fault(f"cannot send object {robot.object} to the robot: {exc}")
            return
        self._robot = replace(robot, job=sent)
        if sent != job:
            self._note(RobotRenumberedNote(*self._stamp(), sent, robot.object))

    # ---- recording ---------------------------------------------------------------------

    def _stamp(self) -> tuple[float, int]:
        """The time and kit a note of the coordinator's takes: now, the kit under way."""
        kit = max(self.executor.kit, 0) if self.executor is not None else 0
        return self.clock.now(), kit

    def _note(self, note: CellNote) -> None:
        """Record something the coordinator did (not an executor input) and show it."""
        self._log_line(describe(note), note.time)
        if self.writer is None or self.executor is None:
            return
        try:
            self.writer.record(note)
        except Exception:  # the store failing must not stop the cell; the log keeps it
            log.exception("could not record %s", note)

    def _log_line(self, line: str, stamp: float | None = None) -> None:
        """A line of the supervisor's event list (and of the log), at ``stamp`` or now."""
        at = self.clock.now() if stamp is None else stamp
        self._log.append(f"{at:8.1f} s  {line}")
        log.info(line)

    def _finish_run(self) -> None:
        if self.writer is not None:
            self.writer.finish()
        self._human = None
        self.finished.set()
        self._log_line("every kit is done")

    def _set_fault(self, reason: str) -> None:
        if self._fault:
            return
        self._fault = reason
        self._human = None
        log.error("fault: %s", reason)
        self._note(FaultNote(*self._stamp(), reason))
        if self.writer is not None:
            with contextlib.suppress(Exception):
                self.writer.fail(reason)
        self.finished.set()

    # ---- views -------------------------------------------------------------------------

    def snapshot(self) -> CellSnapshot:
        """The coordinator's state as of now, frozen."""
        executor = self.executor
        kit = executor.kit if executor is not None else -1
        upcoming = executor.next_pick(Agent.HUMAN) if executor is not None else None
        stats = self.link.stats
        return CellSnapshot(
            version=self._version,
            run=self.run_id,
            station=self.setup.station,
            mode=self.setup.settings.mode,
            alpha=self.setup.settings.alpha,
            rack=self.setup.rack,
            kits=len(self.setup.kits),
            started=executor is not None,
            kit=kit,
            finished=executor is not None and executor.finished,
            objects=self.setup.kits[kit].objects if kit >= 0 else (),
            plan=executor.plan if executor is not None else None,
            next_human_pick=upcoming.object if upcoming is not None else None,
            human=self._human,
            robot=self._robot,
            held=self._interlock.holding,
            done=dict(self._done),
            fault=self._fault,
            link=LinkState(
                connected=self.link.connected,
                activity=self._activity,
                x=self._robot_x,
                problem=stats.problem,
                refused=stats.refused,
                last_refused=tuple(f"{r.reason}: {r.line}" for r in stats.last_refused),
            ),
            kit_start=self._kit_start,
            now=self.clock.now(),
            picks=tuple(self._kit_picks),
            finished_kits=tuple(self._kits_done),
            events=tuple(self._log),
            learned=self._learned_worker(kit),
        )

    def _learned_worker(self, kit: int) -> LearnedWorker | None:
        model = self.learned
        if model is None:
            return None
        now = self.clock.now()
        objects = self.setup.kits[kit].objects if kit >= 0 else ()
        return LearnedWorker(
            worker=self.setup.worker,
            picks=model.human.picks,
            speed=model.human.speed,
            drift_per_hour=model.human.drift_per_hour,
            objects=tuple(
                LearnedObject(
                    o.id,
                    o.human_duration,
                    model.planning_duration(Agent.HUMAN, o.id, o.human_duration, now),
                    model.human.estimate(o.id).picks,
                )
                for o in objects
            ),
        )

    def _publish(self) -> None:
        self._version += 1
        self.worker_views.publish(views.worker_view(self.snapshot()))

    def supervisor_view(self) -> SupervisorView:
        """The supervisor's screen, as of now."""
        return views.supervisor_view(self.snapshot())

    async def gantt_svg(self) -> str:
        """The live Gantt chart of the kit under way, drawn off the event loop."""
        return await asyncio.to_thread(live_gantt_svg, kit_so_far(self.snapshot()))


def latest_live_run(store: RunStore, station: str) -> int | None:
    """The newest live run of ``station`` that is still running (to resume), if any."""
    for run in store.runs():
        if run.kind == RunKind.LIVE and run.station == station and run.status == RunStatus.RUNNING:
            return run.id
    return None


def interrupt(store: RunStore, run_id: int, note: str) -> None:
    """Mark a live run as interrupted, so that it is not resumed."""
    store.writer(run_id).fail(note, status=RunStatus.INTERRUPTED)
