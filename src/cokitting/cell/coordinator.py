"""The coordinator: the executor of the simulator, run on the wall clock in the live cell.

It is the asyncio shell around the clock-free `execution.Executor`. Its inputs are the
worker's presses of "done" (from the screen, or from the button wired to the robot) and
their say over a pick, the supervisor's answer about a robot pick, the robot link's
reports and the timers; each is stamped with the run clock, fed to the executor, and the
commands that come back are carried out: an instruction on the worker's screen, a pick
sent to the robot, a timer armed, the next kit begun. Everything the executor decides, and
what the coordinator itself does (`CellNote`), goes to the run store as it happens, so a
live run is reported like a simulated one, and a coordinator restarted mid-kit resumes the
run from the store (`resume`).

One coordinator drives a run at a time: it holds the run's lease in the store and renews
it (`store.lease`); a second one refuses to resume a run whose lease is alive.

The robot: a pick goes out only while the link is up, and is "picking" only once its
controller took it (`RobotStarted`: the pick starts then). The robot out of reach for
``robot_timeout`` seconds is planned without (`RobotUnavailable`), and taken back when the
link is up (`RobotAvailable`). A pick the controller forgot (it restarted mid-pick) is the
supervisor's to resolve: in the box (`RobotDone`) or not (`RobotPickLost`), never a second
pick. Before the box is changed, a robot pick waits above the box for it (protocol
version 2), or is not sent (version 1).

The screens are pure functions of `snapshot` (`views`), pushed when they change. The robot
is any `RobotLink`: the TCP driver in the cell, `FakeRobotLink` in tests; the wall clock
any `TimeSource`.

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
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace

from sqlalchemy.exc import SQLAlchemyError

from cokitting.cell import views
from cokitting.cell.clock import RunClock, SystemTime, Timer, TimeSource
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
    RobotDeclined,
    RobotFinished,
    RobotForgot,
    RobotHolding,
    RobotLink,
    RobotRefused,
)
from cokitting.cell.recording import LOCK_WAIT, PatientWriter, StoreState
from cokitting.cell.resume import MissingOnly, ReplayPlanner, ResumeError
from cokitting.cell.setup import CellSetup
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
from cokitting.cell.views import LinkView, SupervisorView, WorkerView
from cokitting.execution import (
    BOX_X,
    BoxChangeDoneNote,
    ChangeBox,
    Command,
    Event,
    ExecutedPick,
    ExecutionError,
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
from cokitting.learning import LearnedDurations, read_document
from cokitting.model import Agent
from cokitting.store import (
    LEASE_SECONDS,
    RENEW_SECONDS,
    BoxHoldNote,
    CellNote,
    CoordinatorResumedNote,
    CoordinatorStartedNote,
    CoordinatorStoppedNote,
    FaultNote,
    LeaseLostError,
    LinkDownNote,
    LinkUpNote,
    Owner,
    PressIgnoredNote,
    PressResult,
    PressSource,
    RobotDeclinedNote,
    RobotHoldingNote,
    RobotJobNote,
    RobotPickResolvedNote,
    RobotPickUnknownNote,
    RobotRenumberedNote,
    RobotUnexpectedNote,
    RunConfig,
    RunKind,
    RunStatus,
    RunStore,
    StoredRun,
    StoreError,
    describe,
    what_happened,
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
#: The executor's inputs that have one too (the others show through their effects).
_SAID = (WorkerChose, RobotUnavailable, RobotAvailable, RobotPickLost)


@dataclass(frozen=True)
class _Press:
    source: PressSource
    token: int | None
    time: float
    answer: asyncio.Future[PressResult] | None


@dataclass(frozen=True)
class _Choice:
    """The worker's say: ``object`` to ``agent``."""

    object: str
    agent: Agent
    answer: asyncio.Future[str]


@dataclass(frozen=True)
class _Resolve:
    """The supervisor's answer: the robot's pick of ``job`` is in the box, or not."""

    job: int
    placed: bool
    answer: asyncio.Future[str]


@dataclass(frozen=True)
class _Timer:
    at: float


@dataclass(frozen=True)
class _RobotTimeout:
    """The robot has been out of reach for the robot timeout."""


@dataclass(frozen=True)
class _LeaseDue:
    """Time to renew the run's lease."""


@dataclass(frozen=True)
class _Wake:
    """Nothing happened; look whether a kit is to be started (after a start or resume)."""


@dataclass(frozen=True)
class _StoreReport:
    """How the run's recording is doing changed (from the writer's thread)."""

    state: StoreState


_Input = (
    _Press
    | _Choice
    | _Resolve
    | _Timer
    | _RobotTimeout
    | _LeaseDue
    | _Wake
    | _StoreReport
    | LinkEvent
)


@dataclass
class _Batch:
    """The executor's records of one input, written to the store in one transaction once
    the input is taken in: a press costs one commit, not one per record, and an input and
    what it led to are in the store together or not at all."""

    writer: PatientWriter
    records: list[Record] = field(default_factory=list)

    def record(self, record: Record, /) -> None:
        self.records.append(record)

    def flush(self) -> None:
        if self.records:
            records, self.records = self.records, []
            self.writer.record_all(records)


def plain_words(error: BaseException) -> str:
    """What a worker reads of an error: a sentence, never a database's message."""
    if isinstance(error, StoreError | SQLAlchemyError):
        return "the run store could not record what happened"
    if isinstance(error, ExecutionError):
        return "the cell got an input it cannot take"
    return "an internal error stopped the cell"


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
        owner: Owner | None = None,
        lease_seconds: float = LEASE_SECONDS,
    ) -> None:
        self.setup = setup
        self.link = link
        self.store = store
        self.planner = planner
        self.resume_id = resume
        self.time_source = time_source or SystemTime()
        self.owner = owner or Owner.this_process()
        self.lease_seconds = lease_seconds
        self.executor: Executor | None = None
        self.writer: PatientWriter | None = None
        self.learned: LearnedDurations | None = None  # the plans' durations, when learned
        self._batch: _Batch | None = None
        self.clock = RunClock(self.time_source.time(), self.time_source)
        self.finished = asyncio.Event()
        self._recent = MemoryRecorder()  # the executor's records not taken in yet
        self._kit_picks: list[ExecutedPick] = []
        self._kits_done: list[KitRecord] = []
        self._inputs: asyncio.Queue[_Input] = asyncio.Queue()
        self._feeding = asyncio.Lock()
        # The executor runs on a thread of its own: nothing else (a chart, a request, the
        # store) waits in line with it.
        self._executor_thread = ThreadPoolExecutor(1, thread_name_prefix="executor")
        self._loop: asyncio.AbstractEventLoop | None = None
        self._store = StoreState()
        self._over = False  # the run finished or failed
        self._renewing: asyncio.Task[None] | None = None
        self._job_noted: tuple[int, str] | None = None  # the robot's job being noted
        self._job_stored: tuple[int, str] | None = None  # and once it is stored
        self._tasks: list[asyncio.Task[None]] = []
        self._timers: dict[float, Timer] = {}
        self._robot_timer: Timer | None = None
        self._lease_timer: Timer | None = None
        self._leased = False  # the lease is this coordinator's
        self._human: HumanTask | None = None
        self._robot: RobotTask | None = None
        self._question: RobotQuestion | None = None
        self._interlock = Interlock()
        self._box_hold = False  # a pick is held back until the box is changed
        self._holding = False  # the robot waits above the box
        self._between_kits = True
        self._awaiting_start = not setup.autostart
        self._kit_start = 0.0
        self._done: dict[str, Agent] = {}
        self._fault = ""
        self._activity = RobotActivity.OFFLINE
        self._robot_x: float | None = None
        self._token = int(self.time_source.time() * 1000) % 1_000_000_000  # unique on restart
        self._start_token = self._next_token()
        self._resumed_timers: set[float] = set()
        self._log: deque[str] = deque(maxlen=EVENTS_SHOWN)
        self._version = 0
        snapshot = self.snapshot()
        self.worker_views: Hub[WorkerView] = Hub(views.worker_view(snapshot))
        self.supervisor_views: Hub[SupervisorView] = Hub(views.supervisor_view(snapshot))
        self.link_views: Hub[LinkView] = Hub(views.link_view(snapshot))

    # ---- life cycle --------------------------------------------------------------------

    @property
    def run_id(self) -> int | None:
        return None if self.writer is None else self.writer.run_id

    async def start(self) -> None:
        """Begin the run (or resume it: `LeaseHeldError` if another coordinator drives it, or
        `ResumeError` if it does not replay), and start the first kit (on START)."""
        self._loop = asyncio.get_running_loop()
        if self.resume_id is None:
            await asyncio.to_thread(self._begin)
        else:
            await asyncio.to_thread(self._resume, self.resume_id)
        self.link.start()
        self._tasks.append(asyncio.create_task(self._forward_link(), name="link-events"))
        self._tasks.append(asyncio.create_task(self._consume(), name="coordinator"))
        self._tasks.append(asyncio.create_task(self._watch_link(), name="link-stats"))
        if not self.link.connected:
            self._arm_robot_timeout()
        self._arm_lease()
        await self._inputs.put(_Wake())
        self._publish()

    async def close(self, stopped_by: str = "") -> None:
        """Stop; a run not finished stays in the store, to be resumed, its note naming the
        signal ``stopped_by`` (SIGINT, SIGTERM) if one stopped it."""
        async with self._feeding:  # let a decision under way be carried out
            for handle in (*self._timers.values(), self._robot_timer, self._lease_timer):
                if handle is not None:
                    handle.cancel()
            for task in (*self._tasks, self._renewing):
                if task is not None:
                    task.cancel()
        for task in (*self._tasks, self._renewing):
            if task is not None:
                with contextlib.suppress(asyncio.CancelledError):
                    await task
        self._tasks.clear()
        await self.link.close()
        if self.writer is not None and not self._over:
            self._note(CoordinatorStoppedNote(*self._stamp(), signal=stopped_by))
        if self.writer is not None:
            await asyncio.to_thread(self.writer.close, self.setup.store_patience)
        await asyncio.to_thread(self._release_lease)
        self._executor_thread.shutdown(wait=False)

    async def settled(self, *, stored: bool = True) -> None:
        """Wait until every input so far, the link's reports included, has been handled
        and, if ``stored``, what it led to is in the store (or the store failed) (for tests,
        and tools that drive a cell step by step)."""
        while True:
            await self.link.events.join()
            await self._inputs.join()
            if stored and self._renewing is not None:
                await self._renewing
            if stored and self.writer is not None:
                await asyncio.to_thread(self.writer.flush)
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
        self.writer = self._patient(
            self.store.begin(
                kind=RunKind.LIVE,
                mode=self.setup.settings.mode,
                station=self.setup.station,
                config=self.setup.config.model_copy(update={"epoch": self.clock.epoch}),
                seed=self.setup.config.seed,
                label="live cell",
                worker=self.setup.worker,
                lease=(self.owner, self.time_source.time()),
                lock_wait=self.setup.store_patience,
            ).run_id
        )
        self._leased = True
        self._batch = _Batch(self.writer)
        self.executor = Executor(
            self.setup.kits,
            self.setup.settings,
            planner=self.planner,
            recorder=self._recorders(self._batch),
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
        taken = self.store.acquire_lease(
            run_id,
            self.owner,
            self.time_source.time(),
            self.lease_seconds,
            lock_wait=self.setup.store_patience,
        )
        self._leased = True
        try:
            self._replay(run_id, stored, taken_from="" if taken is None else taken.owner.name)
        except BaseException:
            if self.writer is not None:  # what the replay found missing is stored still
                self.writer.close(self.setup.store_patience)
            self._release_lease()
            raise

    def _replay(self, run_id: int, stored: StoredRun, taken_from: str) -> None:
        assert stored.summary.config.epoch is not None
        self.clock = RunClock(stored.summary.config.epoch, self.time_source)
        self.writer = self._patient(run_id)
        if stored.inputs_derived:  # a run of schema 1: its inputs are recorded from now on
            self.writer.record_all(stored.inputs)
        self._batch = _Batch(self.writer)
        missing = MissingOnly.over(self._batch, stored)
        worker = stored.summary.worker or self.setup.worker
        self.learned = self._learned_durations(stored.summary.config, worker, run_id)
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
        self._batch.flush()  # what the store lacked (a coordinator killed between writes)
        if missing.unmatched_picks:
            raise ResumeError(
                f"run {run_id} does not replay: stored picks {sorted(missing.unmatched_picks)} "
                "were not made again"
            )
        self.clock.not_before(stored.inputs[-1].time if stored.inputs else 0.0)
        self._take_in(say=False)
        self._awaiting_start = self._between_kits and not self.setup.autostart
        self._adopt_robot_pick(stored)
        self._resumed_timers = pending_timers
        note = CoordinatorResumedNote(
            *self._stamp(), picks=len(stored.picks), taken_from=taken_from
        )
        self._note(note)

    def _adopt_robot_pick(self, stored: StoredRun) -> None:
        """Hand the link the robot's pick under way at the stop, if it had been sent; or
        ask the supervisor again about a pick the robot forgot, if they had not answered."""
        robot = self._robot
        if robot is None:
            return
        for note in reversed(stored.notes):
            if isinstance(note, RobotPickResolvedNote) and note.object == robot.object:
                return  # the robot was given the object again, and the pick not sent yet
            if isinstance(note, RobotPickUnknownNote) and note.object == robot.object:
                self._robot = replace(robot, job=note.job)
                self._question = RobotQuestion(note.job, note.object, note.reason, True)
                return
            if isinstance(note, RobotJobNote | RobotRenumberedNote) and note.kit == robot.kit:
                if note.object == robot.object:
                    self._robot = replace(robot, job=note.job)
                    box_ready = self._box_ready()
                    self.link.adopt(
                        note.job, robot.object, accepted=robot.accepted, place=box_ready
                    )
                return

    # ---- the lease ---------------------------------------------------------------------

    def _arm_lease(self) -> None:
        self._lease_timer = self.time_source.call_later(
            RENEW_SECONDS * self.lease_seconds / LEASE_SECONDS,
            functools.partial(self._inputs.put_nowait, _LeaseDue()),
        )

    def _keep_lease(self) -> None:
        """Renew the lease beside the inputs, not in their line: a store that stalls
        delays the renewal, never a press."""
        if self._renewing is None or self._renewing.done():
            self._renewing = asyncio.create_task(self._renew_lease(), name="lease")

    async def _renew_lease(self) -> None:
        if not self._leased or self.writer is None:
            return
        try:
            await asyncio.to_thread(
                functools.partial(
                    self.store.renew_lease,
                    self.writer.run_id,
                    self.owner,
                    self.time_source.time(),
                    self.lease_seconds,
                    lock_wait=LOCK_WAIT,
                )
            )
        except LeaseLostError as exc:
            self._leased = False
            log.error("%s", exc)
            self._set_fault("another coordinator took this run over", detail=str(exc))
            self._publish()
            return
        except StoreError as exc:  # the store is down or locked for now: try again
            log.warning("could not renew the lease of run %s: %s", self.writer.run_id, exc)
        self._arm_lease()

    def _release_lease(self) -> None:
        if not self._leased or self.writer is None:
            return
        self._leased = False
        try:
            self.store.release_lease(self.writer.run_id, self.owner, lock_wait=LOCK_WAIT)
        except StoreError as exc:  # it runs out, or goes with this process
            log.warning("could not give up the lease of run %s: %s", self.writer.run_id, exc)

    # ---- inputs ------------------------------------------------------------------------

    async def press(self, source: PressSource, token: int | None = None) -> PressResult:
        """The worker pressed "done" (or START); the answer says whether it confirmed
        anything."""
        answer: asyncio.Future[PressResult] = asyncio.get_running_loop().create_future()
        await self._inputs.put(_Press(source, token, self.clock.now(), answer))
        return await answer

    async def choose(self, object_id: str, agent: Agent) -> str:
        """The worker's say: ``object_id`` to ``agent``; why it cannot be ("" when done)."""
        answer: asyncio.Future[str] = asyncio.get_running_loop().create_future()
        await self._inputs.put(_Choice(object_id, agent, answer))
        return await answer

    async def resolve(self, job: int, placed: bool) -> str:
        """The supervisor says whether the robot's pick of ``job`` is in the box; why the
        answer is not taken ("" when it is)."""
        answer: asyncio.Future[str] = asyncio.get_running_loop().create_future()
        await self._inputs.put(_Resolve(job, placed, answer))
        return await answer

    async def _forward_link(self) -> None:
        while True:
            await self._inputs.put(await self.link.events.get())
            self.link.events.task_done()

    async def _watch_link(self) -> None:
        """The link's figures (why it is down, lines refused) change between its events."""
        changed = self.link.stats.changed
        while True:
            await changed.wait()
            changed.clear()
            self._publish()

    async def _consume(self) -> None:
        for at in self._resumed_timers:
            self._arm(at)
        while True:
            item = await self._inputs.get()
            try:
                await self._handle(item)
            except Exception as exc:  # a bug, or the store failing: stop safely, say why
                log.exception("the run cannot go on")
                self._set_fault(plain_words(exc), detail=f"{type(exc).__name__}: {exc}")
                _answer(item, refused="the cell stopped")
            finally:
                self._publish()
                self._inputs.task_done()

    async def _handle(self, item: _Input) -> None:
        if isinstance(item, _LeaseDue):
            self._keep_lease()
            return
        if isinstance(item, _StoreReport):
            self._on_store(item.state)
            return
        if self._fault or self.executor is None:
            _answer(item, refused=f"the cell stopped: {self._fault}")
            return
        match item:
            case _Press():
                await self._on_press(item)
            case _Choice(object=object_id, agent=agent, answer=answer):
                problem = self._choice_problem(object_id, agent)
                if not problem:
                    await self._feed(WorkerChose(self.clock.now(), object_id, agent))
                answer.set_result(problem)
            case _Resolve():
                await self._on_resolve(item)
            case _Timer(at=at):
                self._timers.pop(at, None)
                await self._feed(TimerFired(max(at, self.clock.now())))
            case _RobotTimeout():
                await self._on_robot_timeout()
            case ButtonPressed():
                await self._on_press(_Press(PressSource.BUTTON, None, self.clock.now(), None))
            case RobotFinished(job=job, object=object_id):
                robot = self._robot
                if robot is None or robot.job != job:
                    self._note(RobotUnexpectedNote(*self._stamp(), job, object_id))
                else:
                    self._question = None
                    await self._feed(RobotDone(self.clock.now()))
            case RobotAccepted(job=job, object=object_id):
                await self._on_accepted(job, object_id)
            case RobotHolding(job=job, object=object_id):
                self._holding = True
                self._note(RobotHoldingNote(*self._stamp(), job, object_id))
            case RobotForgot(job=job, object=object_id, reason=reason):
                self._activity = RobotActivity.IDLE
                self._question = RobotQuestion(job, object_id, reason, required=True)
                self._note(RobotPickUnknownNote(*self._stamp(), job, object_id, reason))
            case FlangeMoved(x=x):
                self._robot_x = x
                self.executor.feed(RobotMoved(self.clock.now(), x))
            case LinkUp(controller=name, version=version):
                await self._on_link_up(name, version)
            case LinkDown(reason=reason):
                self._activity = RobotActivity.OFFLINE
                self._note(LinkDownNote(*self._stamp(), reason))
                self._arm_robot_timeout()
            case RobotDeclined(job=job, object=object_id, reason=reason):
                self._note(RobotDeclinedNote(*self._stamp(), job, object_id, reason))
            case RobotRefused(object=object_id, reason=reason):
                self._set_fault(f"the robot refused object {object_id}: {reason}")
                return
        if self._fault:
            return
        if self._between_kits and not self.executor.finished and not self._awaiting_start:
            await self._feed(KitStarted(self.clock.now()))
        self._send_robot_pick()

    async def _on_press(self, press: _Press) -> None:
        result = self._check_press(press)
        if press.answer is not None:
            press.answer.set_result(result)
        if result != PressResult.ACCEPTED:
            self._note(PressIgnoredNote(*self._stamp(), press.source, result))
        elif self._awaiting_start:
            self._awaiting_start = False
            self._log_line("the worker pressed START")
        else:
            await self._feed(HumanDone(self.clock.now()))

    def _check_press(self, press: _Press) -> PressResult:
        token: int | None = None
        shown_at: float | None = None
        if self._awaiting_start and self._between_kits:
            token = self._start_token
        elif self._human is not None:
            token, shown_at = self._human.token, self._human.shown_at
        if press.token is not None and press.token != token:
            return PressResult.ALREADY_CONFIRMED  # an instruction no longer shown
        if token is None:
            return PressResult.NOTHING_TO_CONFIRM
        if shown_at is not None and press.time - shown_at < self.setup.press_guard:
            return PressResult.TOO_SOON
        return PressResult.ACCEPTED

    def _choice_problem(self, object_id: str, agent: Agent) -> str:
        """Why the worker cannot give ``object_id`` to ``agent`` now ("" when they can)."""
        assert self.executor is not None
        problem = self.executor.choice_problem(object_id, agent)
        if problem:
            return problem
        robot = self._robot
        sent = robot is not None and robot.object == object_id and robot.job is not None
        if agent == Agent.HUMAN and sent:
            return f"the robot has been sent to pick {object_id}"
        if agent == Agent.ROBOT and (not self.link.connected or self._question is not None):
            return "the robot cannot take a pick now"
        return ""

    async def _on_resolve(self, resolve: _Resolve) -> None:
        question, robot = self._question, self._robot
        if question is None or question.job != resolve.job or robot is None:
            resolve.answer.set_result(f"no robot pick of job {resolve.job} is in question")
            return
        self._question = None
        self.link.forget()
        self._note(
            RobotPickResolvedNote(*self._stamp(), question.job, question.object, resolve.placed)
        )
        now = self.clock.now()
        if not robot.accepted:  # sent, and whether it was taken is what is in question
            await self._feed(RobotStarted(now))
        await self._feed(RobotDone(now) if resolve.placed else RobotPickLost(now))
        resolve.answer.set_result("")

    async def _on_accepted(self, job: int, object_id: str) -> None:
        self._activity = RobotActivity.PICKING
        robot = self._robot
        if robot is None or robot.object != object_id:
            return
        if robot.job != job:
            self._robot = replace(robot, job=job)  # numbered after the controller's
            self._note(RobotRenumberedNote(*self._stamp(), job, object_id))
        if not robot.accepted:
            await self._feed(RobotStarted(self.clock.now()))

    async def _on_link_up(self, name: str, version: int) -> None:
        picking = self._robot is not None and self._robot.job is not None
        self._activity = RobotActivity.PICKING if picking else RobotActivity.IDLE
        if self._robot_timer is not None:
            self._robot_timer.cancel()
            self._robot_timer = None
        self._note(LinkUpNote(*self._stamp(), name))
        if self._question is not None and not self._question.required:
            self._question = None  # the controller will tell how the pick ended
        assert self.executor is not None
        if not self.executor.robot_available:
            await self._feed(RobotAvailable(self.clock.now()))

    def _arm_robot_timeout(self) -> None:
        if self._robot_timer is None:
            self._robot_timer = self.time_source.call_later(
                self.setup.robot_timeout,
                functools.partial(self._inputs.put_nowait, _RobotTimeout()),
            )

    async def _on_robot_timeout(self) -> None:
        """The robot has been out of reach too long: the rest of the kit is planned without
        it. A pick it had been sent stays its own (it may be making it): the supervisor may
        say how it ended."""
        self._robot_timer = None
        assert self.executor is not None
        if self.link.connected or not self.executor.robot_available:
            return
        robot = self._robot
        if robot is not None and robot.job is not None:
            if not robot.accepted:  # it may have been taken: it stays the robot's
                await self._feed(RobotStarted(self.clock.now()))
            reason = f"the robot has been offline for more than {self.setup.robot_timeout:g} s"
            self._question = RobotQuestion(robot.job, robot.object, reason, required=False)
        await self._feed(RobotUnavailable(self.clock.now()))

    # ---- the executor ------------------------------------------------------------------

    async def _feed(self, event: Event) -> None:
        """Feed the executor (off the event loop: it may plan) and take in its commands."""
        assert self.executor is not None
        async with self._feeding:
            loop = asyncio.get_running_loop()
            commands = await loop.run_in_executor(
                self._executor_thread, self._feed_and_record, event
            )
            self._take_in(say=True)
            timers: set[float] = set()
            self._apply(event, commands, timers)
            for at in timers:
                self._arm(at)
            if isinstance(event, _SAID):
                self._log_line(what_happened(event), event.time)
            self._publish()  # the screens at once; a robot pick goes out after, noted first

    def _feed_and_record(self, event: Event) -> list[Command]:
        assert self.executor is not None and self._batch is not None
        commands = self.executor.feed(event)
        self._batch.flush()
        return commands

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
        human, robot = self._human, self._robot
        match event:
            case HumanDone() if human is not None:
                if human.object is not None:
                    self._done[human.object] = Agent.HUMAN
                self._human = None
            case RobotDone() if robot is not None:
                self._done[robot.object] = Agent.ROBOT
                self._robot_done()
            case RobotPickLost():
                self._robot_done()
            case RobotStarted() if robot is not None:
                self._robot = replace(robot, start=event.time, accepted=True)
            case RobotUnavailable() if robot is not None and not robot.accepted:
                self._robot = None  # given back: it was never sent
            case WorkerChose(object=object_id):
                if human is not None and human.object == object_id:
                    self._human = None
                if robot is not None and robot.object == object_id:
                    self._robot = None
            case TimerFired():
                timers.difference_update({at for at in timers if at <= event.time})  # fired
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

    def _robot_done(self) -> None:
        self._robot = None
        self._holding = False
        if self._activity != RobotActivity.OFFLINE:
            self._activity = RobotActivity.IDLE

    def _next_token(self) -> int:
        self._token = (self._token + 1) % 1_000_000_000
        return self._token

    def _show_human(self, object_id: str | None, x: float, t: float, nominal: float) -> None:
        self._human = HumanTask(self._next_token(), object_id, x, t, self.clock.now(), nominal)

    def _arm(self, at: float) -> None:
        if at not in self._timers:
            self._timers[at] = self.clock.at(
                at, functools.partial(self._inputs.put_nowait, _Timer(at))
            )

    def _box_ready(self) -> bool:
        return self.executor is not None and self.executor.box_change_end is not None

    # ---- the robot ---------------------------------------------------------------------

    def _send_robot_pick(self) -> None:
        """Hand the robot its pick, unless it would cross the worker's task under way, or
        the box is not changed yet and the controller cannot wait above it.

        Only while the link is up: the crossing is checked against the worker's task at the
        moment the pick goes out, and the job number is then final (after the controller's
        last job). A pick decided while the link is down goes out when it is back.

        The job is noted in the store before its line goes out (a coordinator killed in
        between resumes with the pick taken over, never sent twice): the pick waits for the
        note to be stored, and is looked at again (all of the above) once it is.
        """
        robot = self._robot
        box_ready = self._box_ready()
        if robot is not None and robot.job is not None and box_ready:
            self.link.place()  # the box is changed: the object may go in
        if robot is None or robot.job is not None or self._question is not None:
            return
        if self._fault or not self.link.connected:
            return
        time, kit = self._stamp()
        if not box_ready and not self.link.holds:
            if not self._box_hold:
                self._box_hold = True
                self._note(BoxHoldNote(time, kit, robot.object))
            return
        self._box_hold = False
        clear, hold = self._interlock.clear(robot, self._human, time=time, kit=kit)
        if hold is not None:
            self._note(hold)
        if not clear:
            return
        job = self.link.next_job
        if self._job_stored != (job, robot.object) and self.writer is not None:
            if self._job_noted != (job, robot.object):
                self._job_noted = (job, robot.object)
                self._note(RobotJobNote(time, kit, job, robot.object), then=self._stored_job)
            return
        try:
            sent = self.link.pick(robot.object, place=box_ready)
        except (RobotBusyError, ValueError) as exc:
            self._set_fault(f"cannot send object {robot.object} to the robot", detail=str(exc))
            return
        self._robot = replace(robot, job=sent)
        if sent != job:
            self._note(RobotRenumberedNote(*self._stamp(), sent, robot.object))

    # ---- recording ---------------------------------------------------------------------

    def _patient(self, run_id: int) -> PatientWriter:
        """The run's writer, on a thread of its own (each write waiting briefly for the
        database's lock, then tried again); it reports to the inputs' queue."""
        loop = self._loop

        def report(state: StoreState) -> None:
            if loop is not None and not loop.is_closed():
                loop.call_soon_threadsafe(self._inputs.put_nowait, _StoreReport(state))

        writer = self.store.writer(run_id, lock_wait=LOCK_WAIT)
        return PatientWriter(writer, self.setup.store_patience, report)

    def _on_store(self, state: StoreState) -> None:
        """The store refuses to record for now (said, the run goes on), records again, or
        has refused for longer than the patience (the run stops)."""
        before, self._store = self._store, state
        if state.failed:
            lasting = f" (for more than {self.setup.store_patience:g} s)" if state.delayed else ""
            self._set_fault(
                "the run store could not record what happened", detail=state.problem + lasting
            )
        elif state.delayed and not before.delayed:
            self._log_line(
                f"the run store refuses to record for now ({state.problem}): trying again, "
                "the entries held in order"
            )
        elif before.delayed and not state.delayed:
            self._log_line(f"the run store records again ({before.delayed:.1f} s delayed)")

    def _stamp(self) -> tuple[float, int]:
        """The time and kit a note of the coordinator's takes: now, the kit under way."""
        kit = max(self.executor.kit, 0) if self.executor is not None else 0
        return self.clock.now(), kit

    def _note(self, note: CellNote, then: Callable[[CellNote], None] | None = None) -> None:
        """Record something the coordinator did (not an executor input) and show it;
        ``then`` is called with it (on the event loop) once it is stored."""
        self._log_line(describe(note), note.time)
        if self.writer is None or self.executor is None or not self._leased:
            return
        loop = self._loop
        if then is None or loop is None:
            self.writer.record(note)
            return
        done = then

        def stored() -> None:
            loop.call_soon_threadsafe(done, note)

        self.writer.record_all((note,), done=stored)

    def _stored_job(self, note: CellNote) -> None:
        """The robot's job is noted in the store: its pick may go out."""
        assert isinstance(note, RobotJobNote)
        self._job_stored = (note.job, note.object)
        self._inputs.put_nowait(_Wake())

    def _log_line(self, line: str, stamp: float | None = None) -> None:
        """A line of the supervisor's event list (and of the log), at ``stamp`` or now."""
        at = self.clock.now() if stamp is None else stamp
        self._log.append(f"{at:8.1f} s  {line}")
        log.info(line)

    def _finish_run(self) -> None:
        """Every kit is done: `finished` is set once that is stored."""
        self._over = True
        self._human = None
        self._log_line("every kit is done")
        loop = self._loop
        if self.writer is None or loop is None:
            self.finished.set()
            return

        def stored() -> None:
            loop.call_soon_threadsafe(self.finished.set)

        self.writer.finish(done=stored)

    def _set_fault(self, reason: str, *, detail: str = "") -> None:
        """Stop the run: ``reason`` in plain words for the worker, ``detail`` (the error
        behind it) for the log, the store and the supervisor."""
        if self._fault:
            return
        self._fault = reason
        self._over = True
        self._human = None
        log.error("fault: %s%s", reason, f" ({detail})" if detail else "")
        self._note(FaultNote(*self._stamp(), reason, detail))
        if self.writer is not None and self._leased:
            self.writer.fail(f"{reason}: {detail}" if detail else reason)
        self.finished.set()

    # ---- views -------------------------------------------------------------------------

    def snapshot(self) -> CellSnapshot:
        """The coordinator's state as of now, frozen."""
        executor = self.executor
        kit = executor.kit if executor is not None else -1
        upcoming = executor.next_pick(Agent.HUMAN) if executor is not None else None
        stats = self.link.stats
        running = executor is not None and not self._fault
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
            held=self._interlock.holding or self._box_hold,
            done=dict(self._done),
            fault=self._fault,
            link=LinkState(
                connected=self.link.connected,
                activity=self._activity,
                x=self._robot_x,
                problem=stats.problem,
                refused=stats.refused,
                last_refused=tuple(f"{r.reason}: {r.line}" for r in stats.last_refused),
                version=self.link.version if self.link.connected else 0,
                holding=self._holding,
                declined=stats.declined,
                declining=stats.declining,
            ),
            kit_start=self._kit_start,
            now=self.clock.now(),
            picks=tuple(self._kit_picks),
            finished_kits=tuple(self._kits_done),
            events=tuple(self._log),
            learned=self._learned_worker(kit),
            awaiting_start=self._awaiting_start and self._between_kits and running,
            start_token=self._start_token,
            box_change_end=executor.box_change_end if executor is not None else None,
            robot_available=executor is None or executor.robot_available,
            question=self._question,
            may_give=self._may_give() if running else None,
            may_take=self._may_take() if running else None,
            owner=self.owner.name,
            store_delayed=self._store.delayed,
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

    def _may_give(self) -> str | None:
        human = self._human
        if human is None or human.object is None:
            return None
        return human.object if not self._choice_problem(human.object, Agent.ROBOT) else None

    def _may_take(self) -> str | None:
        """The robot's next pick not started: its pick not sent yet, else its next one."""
        assert self.executor is not None
        robot = self._robot
        if robot is not None and robot.job is None:
            candidate: str | None = robot.object
        else:
            upcoming = self.executor.next_pick(Agent.ROBOT)
            candidate = upcoming.object if upcoming is not None else None
        if candidate is None or self._choice_problem(candidate, Agent.HUMAN):
            return None
        return candidate

    def _publish(self) -> None:
        """Push the screens that changed (the worker's version grows with each change)."""
        snapshot = self.snapshot()
        worker = views.worker_view(snapshot)
        if _unversioned(worker) != _unversioned(self.worker_views.value):
            self._version += 1
            worker = worker.model_copy(update={"version": self._version})
            self.worker_views.publish(worker)
        supervisor = views.supervisor_view(snapshot).model_copy(update={"worker": worker})
        if _timeless(supervisor) != _timeless(self.supervisor_views.value):
            self.supervisor_views.publish(supervisor)
        link = views.link_view(snapshot)
        if link != self.link_views.value:
            self.link_views.publish(link)

    def supervisor_view(self) -> SupervisorView:
        """The supervisor's screen, as of now."""
        return views.supervisor_view(self.snapshot())


def _unversioned(view: WorkerView) -> WorkerView:
    return view.model_copy(update={"version": 0})


def _timeless(view: SupervisorView) -> SupervisorView:
    """The supervisor's view but for what moves all the time (the clock, the flange: the
    page runs the clock on, the link's stream has the flange)."""
    robot = view.worker.robot.model_copy(update={"x": None, "marker": None})
    worker = view.worker.model_copy(update={"version": 0, "robot": robot})
    chart = view.chart.model_copy(update={"now": 0.0})
    return view.model_copy(update={"now": 0.0, "worker": worker, "chart": chart})


def _answer(item: _Input, *, refused: str) -> None:
    """Answer an input that waits for one, when it cannot be taken."""
    match item:
        case _Press(answer=answer) if answer is not None and not answer.done():
            answer.set_result(PressResult.NOTHING_TO_CONFIRM)
        case _Choice(answer=answer) | _Resolve(answer=answer) if not answer.done():
            answer.set_result(refused)


def latest_live_run(store: RunStore, station: str) -> int | None:
    """The newest live run of ``station`` that is still running (to resume), if any."""
    for run in store.runs():
        if run.kind == RunKind.LIVE and run.station == station and run.status == RunStatus.RUNNING:
            return run.id
    return None


def interrupt(store: RunStore, run_id: int, note: str, owner: Owner, now: float) -> None:
    """Mark a live run as interrupted, so that it is not resumed (`LeaseHeldError` if a
    coordinator drives it)."""
    store.acquire_lease(run_id, owner, now)
    store.writer(run_id).fail(note, status=RunStatus.INTERRUPTED)
    store.release_lease(run_id, owner)
