"""The scheduling problem of thesis section 4.3, built once and shared by every backend.

`Problem` holds the sets `L`, `R`, `I^h`, `I^r`, the bounds `T_max`, `S_max`, each
object's earliest start per agent (constraints 4–6) and the continuity offsets
(constraint 7), in seconds and on an integer time grid that is exact for the data.
Backends only model and solve it.

Two rules extend the thesis's model (docs/scheduling.md, Packing order and pins):

* the packing order: a pick ends before the picks it comes ``before`` start. A pick that
  must follow an agent's pick under way belongs to that agent's area (`I^h` for the
  robot's, `I^r` for the human's). Constraint 7 lets the human wait for the robot's picks
  that must come before others: the latest human end grows by their robot durations, and
  such a robot pick counts as waiting for the robot (``n``);
* pins: an object pinned to an agent is that agent's.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from functools import cached_property

from cokitting.model import Agent, Instance

#: The finest time grid: a microsecond. Coarser grids are used when they are exact.
FINEST_TICKS_PER_SECOND = 1_000_000
#: How far a value may sit off the grid and still count as on it.
_GRID_TOLERANCE = 1e-9
#: Strains are put on a grid of this many steps per unit when they are not integers.
_STRAIN_STEPS = 1000
#: The largest denominator used to turn alpha into an exact fraction.
_ALPHA_DENOMINATOR = 10_000


@dataclass(frozen=True)
class Problem:
    """The instance as the model of section 4.3 sees it; index ``i`` is ``instance.objects[i]``."""

    instance: Instance
    ids: tuple[str, ...]
    x: tuple[float, ...]
    human_duration: tuple[float, ...]
    robot_duration: tuple[float, ...]  # 0 where the robot cannot pick
    strain: tuple[float, ...]
    pickable: tuple[bool, ...]
    first: bool
    alpha: float
    box_change: float
    t_rem_h: float
    t_rem_r: float
    L: frozenset[int]
    I_h: frozenset[int]
    I_r: frozenset[int]
    t_max: float
    s_max: float
    human_release: tuple[float, ...]
    robot_release: tuple[float, ...]
    grid: TimeGrid
    precedence: tuple[tuple[int, int], ...] = ()  # (i, j): i's pick ends before j's starts
    pinned: tuple[Agent | None, ...] = ()  # per object, or empty when nothing is pinned

    @property
    def n(self) -> int:
        return len(self.ids)

    @property
    def objects(self) -> range:
        return range(len(self.ids))

    @cached_property
    def R(self) -> tuple[tuple[int, int], ...]:  # noqa: N802 (the thesis's name)
        """The pairs (i, j), i pickable by the robot and ``x_i <= x_j``: quadratic, so made
        only for the backends that state them one by one."""
        x, pickable = self.x, self.pickable
        return tuple(
            (i, j)
            for i in self.objects
            for j in self.objects
            if i != j and pickable[i] and x[i] <= x[j]
        )

    @cached_property
    def leads(self) -> frozenset[int]:
        """The objects whose pick must end before another's starts."""
        return frozenset(i for i, _ in self.precedence)

    @cached_property
    def successors(self) -> tuple[tuple[int, ...], ...]:
        result: list[list[int]] = [[] for _ in self.objects]
        for i, j in self.precedence:
            result[i].append(j)
        return tuple(tuple(s) for s in result)

    @cached_property
    def predecessors(self) -> tuple[tuple[int, ...], ...]:
        result: list[list[int]] = [[] for _ in self.objects]
        for i, j in self.precedence:
            result[j].append(i)
        return tuple(tuple(p) for p in result)

    def topological(self, key: Callable[[int], tuple[float, ...]]) -> list[int]:
        """Every object, smallest ``key`` first among those whose predecessors are placed:
        the order by ``key`` itself when it keeps the packing order."""
        if not self.precedence:
            return sorted(self.objects, key=lambda i: (*key(i), i))
        waiting = [len(p) for p in self.predecessors]
        ready = [(*key(i), i) for i in self.objects if not waiting[i]]
        heapq.heapify(ready)
        order = []
        while ready:
            i = int(heapq.heappop(ready)[-1])
            order.append(i)
            for j in self.successors[i]:
                waiting[j] -= 1
                if not waiting[j]:
                    heapq.heappush(ready, (*key(j), j))
        return order

    @cached_property
    def rank(self) -> tuple[int, ...]:
        """Each object's place in one order that keeps the packing order."""
        result = [0] * self.n
        for k, i in enumerate(self.topological(lambda i: ())):
            result[i] = k
        return tuple(result)

    def pin(self, i: int) -> Agent | None:
        return self.pinned[i] if self.pinned else None

    @cached_property
    def shortest_duration(self) -> tuple[float, ...]:
        """Each object's shorter duration of the agents that may take it: what bounds the
        work along the packing order from below, whoever picks."""
        return tuple(
            min(
                self.human_duration[i] if self.may_take(i, True) else math.inf,
                self.robot_duration[i] if self.may_take(i, False) else math.inf,
            )
            for i in self.objects
        )

    @cached_property
    def work_after(self) -> tuple[float, ...]:
        """Each object's least work (shortest durations) that the packing order puts after
        it: the priority of a plan made in time order."""
        after = [0.0] * self.n
        for i in sorted(self.objects, key=self.rank.__getitem__, reverse=True):
            after[i] = max(
                (after[j] + self.shortest_duration[j] for j in self.successors[i]), default=0.0
            )
        return tuple(after)

    def may_take(self, i: int, human: bool) -> bool:
        """Whether the agent may take object ``i``: constraint 1 and the pins."""
        pin = self.pin(i)
        if human:
            return pin != Agent.ROBOT
        return self.pickable[i] and pin != Agent.HUMAN

    def continuity_bound(self, human: frozenset[int]) -> float:
        """Constraint 7: the latest end of any human pick, given the objects the human takes."""
        load = sum(self.human_duration[i] for i in human)
        load += sum(self.robot_duration[i] for i in self.leads if i not in human)
        if self.first:
            return load + self.box_change
        return (
            load
            + self.t_rem_h * self.waits_for_own(human)
            + self.t_rem_r * self.waits_for_robot(human)
        )

    def waits_for_robot(self, human: frozenset[int]) -> bool:
        """The thesis's ``n``: the human takes an object in the robot's area, or the robot
        makes a pick that must come before another."""
        return any(i in self.I_h for i in human) or any(i not in human for i in self.leads)

    def waits_for_own(self, human: frozenset[int]) -> bool:
        """The thesis's ``m``: the human takes an object outside the robot's area."""
        return any(i not in self.I_h for i in human)

    def objective(self, makespan: float, strain: float) -> float:
        """The weighted objective of section 4.3."""
        time_term = makespan / self.t_max if self.t_max > 0 else 0.0
        strain_term = strain / self.s_max if self.s_max > 0 else 0.0
        return self.alpha * time_term + (1 - self.alpha) * strain_term

    @cached_property
    def weights(self) -> ObjectiveWeights:
        return ObjectiveWeights.of(self)


@dataclass(frozen=True)
class TimeGrid:
    """An integer time grid: ``ticks = seconds / seconds_per_tick``, exact for the data."""

    seconds_per_tick: float
    exact: bool

    @classmethod
    def for_values(cls, values: list[float]) -> TimeGrid:
        """The coarsest grid on which every value is a whole number of ticks."""
        positive = [v for v in values if v > 0]
        for decimals in range(7):
            scale = 10**decimals
            if all(abs(v * scale - round(v * scale)) <= _GRID_TOLERANCE * scale for v in positive):
                ticks = [round(v * scale) for v in positive]
                step = math.gcd(*ticks) if ticks else scale
                return cls(step / scale, exact=True)
        return cls(1 / FINEST_TICKS_PER_SECOND, exact=False)

    def ticks(self, seconds: float) -> int:
        return round(seconds / self.seconds_per_tick)

    def ticks_up(self, seconds: float) -> int:
        """Round up, for release times, so that a grid that is not exact stays safe."""
        return math.ceil(seconds / self.seconds_per_tick - _GRID_TOLERANCE)

    def seconds(self, ticks: int) -> float:
        return ticks * self.seconds_per_tick


@dataclass(frozen=True)
class ObjectiveWeights:
    """Integer weights so that ``time * T_ticks + strain * S_steps`` orders plans exactly as f.

    When alpha is 0 or 1, the criterion that f ignores breaks ties: among the plans of
    least strain the fastest, among the fastest the least straining.
    """

    time: int
    strain: int
    strain_steps: int  # integer steps per unit of strain
    t_max_ticks: int
    s_max_steps: int
    alpha: Fraction

    @classmethod
    def of(cls, problem: Problem) -> ObjectiveWeights:
        steps = 1 if all(float(s).is_integer() for s in problem.strain) else _STRAIN_STEPS
        s_max = round(problem.s_max * steps)
        t_max = max(problem.grid.ticks(problem.t_max), 1)
        alpha = Fraction(problem.alpha).limit_denominator(_ALPHA_DENOMINATOR)
        if s_max == 0:
            time, strain = 1, 0
        elif alpha == 1:
            time, strain = s_max + 1, 1
        elif alpha == 0:
            time, strain = 1, t_max + 1
        else:
            time = alpha.numerator * s_max
            strain = (alpha.denominator - alpha.numerator) * t_max
            common = math.gcd(time, strain)
            time, strain = time // common, strain // common
        return cls(time, strain, steps, t_max, s_max, alpha)

    def strain_units(self, strain: float) -> int:
        return round(strain * self.strain_steps)

    def objective_bound(self, combined: float) -> float:
        """A lower bound on f, from a lower bound on ``time * T + strain * S``."""
        alpha = float(self.alpha)
        if self.s_max_steps == 0:
            return alpha * combined / self.t_max_ticks
        if self.alpha == 1:
            return max(0.0, (combined - self.s_max_steps) / self.time) / self.t_max_ticks
        if self.alpha == 0:
            return max(0.0, (combined - self.t_max_ticks) / self.strain) / self.s_max_steps
        per_tick = self.time / (alpha / self.t_max_ticks)  # combined units per unit of f
        return combined / per_tick


def build_problem(instance: Instance) -> Problem:
    """Sets, bounds and earliest starts of section 4.3, with errata E1–E5 fixed."""
    objects = instance.objects
    ids = tuple(o.id for o in objects)
    x = tuple(o.x for o in objects)
    dh = tuple(o.human_duration for o in objects)
    pickable = tuple(o.robot_can_pick for o in objects)
    dr = tuple(
        o.robot_duration if o.robot_can_pick and o.robot_duration is not None else 0.0
        for o in objects
    )
    strain = tuple(o.strain for o in objects)
    first = instance.first
    tb = instance.box_change_time
    t_rem_h, t_rem_r = instance.t_rem_h, instance.t_rem_r
    idx = range(len(objects))

    L = frozenset(i for i in idx if pickable[i] and dr[i] < tb)
    if first:
        I_h: frozenset[int] = frozenset()
        I_r: frozenset[int] = frozenset()
    else:
        assert instance.robot_x is not None and instance.human_x is not None
        after_robot = set(instance.robot_task_before)
        after_human = set(instance.human_task_before)
        I_h = frozenset(
            i
            for i in idx
            if (x[i] >= instance.robot_x or ids[i] in after_robot) and t_rem_h <= t_rem_r
        )
        I_r = frozenset(
            i
            for i in idx
            if pickable[i]
            and (x[i] <= instance.human_x or ids[i] in after_human)
            and t_rem_r <= t_rem_h
        )
    index = {object_id: i for i, object_id in enumerate(ids)}
    precedence = tuple(
        dict.fromkeys((i, index[later]) for i, o in enumerate(objects) for later in o.before)
    )
    pins = tuple(o.agent for o in objects)

    # E4: the box change belongs in T_max, or a human-only first schedule is infeasible.
    t_max = sum(max(dh[i], dr[i]) for i in idx) + max(t_rem_h, t_rem_r) + (tb if first else 0.0)
    s_max = float(sum(strain))

    if first:  # constraint 4
        human_release = tuple(tb for _ in idx)
        robot_release = tuple(tb if i in L else 0.0 for i in idx)
    else:  # constraints 5 and 6
        human_release = tuple(t_rem_r if i in I_h else t_rem_h for i in idx)
        robot_release = tuple(t_rem_h if i in I_r else t_rem_r for i in idx)

    grid = TimeGrid.for_values([*dh, *dr, tb, t_rem_h, t_rem_r])
    return Problem(
        instance=instance,
        ids=ids,
        x=x,
        human_duration=dh,
        robot_duration=dr,
        strain=strain,
        pickable=pickable,
        first=first,
        alpha=instance.alpha,
        box_change=tb,
        t_rem_h=t_rem_h,
        t_rem_r=t_rem_r,
        L=L,
        I_h=I_h,
        I_r=I_r,
        t_max=t_max,
        s_max=s_max,
        human_release=human_release,
        robot_release=robot_release,
        grid=grid,
        precedence=precedence,
        pinned=pins if any(pins) else (),
    )
