"""The CP-SAT models: the full model of section 4.3, and the assignment master.

Full model. Each object has one optional interval per agent that can pick it, with a
presence literal; exactly one is present. Constraints 4–6 are the domains of the start
variables, so no big-M is needed, and time is integer on the problem's exact grid.
Constraints 2 and 3 are one no-overlap per rack position ``p``: the robot's picks at
``x <= p`` and the human's picks at ``x >= p`` pairwise may not overlap, and every
conflicting pair (same agent, or robot left of or level with the human) lies in one such
set. Global no-overlaps propagate far better than the thesis's pairwise disjunctions.

Work bounds. Each such set, and each agent's picks, must be done one after the other,
so the makespan is at least their work from the earliest time one of them may start. The
bounds are nearly tight for this problem, which is what the master exploits.

Master. Only the assignment (who picks what) and the makespan, under the work bounds: a
relaxation whose optimum bounds the objective from below and whose assignment is, more
often than not, the optimal one.

The packing order: each object in it has one start and one end, whoever picks it, and an
end precedes the next start. The windows start after the earliest end of every pick that
must come before, and end early enough for the shortest work that must come after; each
chain of the order is a set of picks that may not overlap, with its own work bound.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

from ortools.sat.python import cp_model

from cokitting.model import Agent, Pick, Schedule
from cokitting.scheduling.deadline import Deadline
from cokitting.scheduling.problem import Problem


@dataclass(frozen=True)
class CpSatOptions:
    """Model strengthenings and search settings; the defaults are the measured best."""

    position_cliques: bool = True  # one no-overlap per rack position instead of pairs
    work_bounds: bool = True  # makespan >= work of each agent and of each clique
    lp_search: bool = True  # branch on the LP relaxation, which is tight here
    symmetry_breaking: bool = True  # identical objects are taken in a fixed order
    heuristic_hint: bool = True  # start from the heuristic's plan when no hint is given
    local_search: bool = True  # polish the first plan by moving single picks
    decomposition: bool = True  # first solve the assignment master, then sequence it
    master_plans: bool = True  # sequence each master assignment for its best plan, capped
    master_polish: bool = True  # with a packing order: polish master plans, cap bound checks
    neighbourhoods: bool = True  # a large-neighbourhood search around the best plan, from 10
    packing_rounds: bool = True  # from 30 with a packing order: bounds checked in time order first
    strong_propagation: bool = True  # under 30 with a packing order: CP-SAT's strongest no-overlap
    slack_checks: bool = True  # with packing_rounds: a plan within 2 % of the bound asked first
    time_order_plans: bool = True  # with a packing order: assignments also planned in time order
    workers: int = 1


DEFAULT_OPTIONS = CpSatOptions()


@dataclass(frozen=True)
class Window:
    """When an agent's pick of an object may start, in ticks; empty when release > latest."""

    release: int
    latest: int
    duration: int

    @property
    def empty(self) -> bool:
        return self.release > self.latest


def windows(problem: Problem) -> list[tuple[Window, Window | None]]:
    """Each object's human window and robot window (None when the robot may not take it).

    With a packing order, a pick starts no earlier than the earliest end of each pick that
    must come before it, and ends early enough for the least work that must come after it.
    """
    grid = problem.grid
    horizon = grid.ticks(problem.t_max)
    human_d = [grid.ticks(problem.human_duration[i]) for i in problem.objects]
    robot_d = [grid.ticks(problem.robot_duration[i]) for i in problem.objects]
    human_ok = [problem.may_take(i, True) for i in problem.objects]
    robot_ok = [problem.may_take(i, False) for i in problem.objects]
    head = [0] * problem.n  # the earliest time the pick of i may start, by the order
    earliest_end = [0] * problem.n
    tail = [0] * problem.n  # the least work that must follow the pick of i
    order = sorted(problem.objects, key=problem.rank.__getitem__)
    for i in order:
        head[i] = max((earliest_end[a] for a in problem.predecessors[i]), default=0)
        ends = [
            max(head[i], grid.ticks_up(release)) + d
            for ok, release, d in (
                (human_ok[i], problem.human_release[i], human_d[i]),
                (robot_ok[i], problem.robot_release[i], robot_d[i]),
            )
            if ok
        ]
        earliest_end[i] = min(ends)
    for i in reversed(order):
        tail[i] = max(
            (
                tail[j]
                + min(d for ok, d in ((human_ok[j], human_d[j]), (robot_ok[j], robot_d[j])) if ok)
                for j in problem.successors[i]
            ),
            default=0,
        )
    result: list[tuple[Window, Window | None]] = []
    for i in problem.objects:
        release = max(head[i], grid.ticks_up(problem.human_release[i]))
        human = Window(release, horizon - human_d[i] - tail[i], human_d[i])
        if not human_ok[i]:
            human = Window(release, release - 1, human_d[i])  # empty: the robot's
        robot = None
        if robot_ok[i]:
            release = max(head[i], grid.ticks_up(problem.robot_release[i]))
            robot = Window(release, horizon - robot_d[i] - tail[i], robot_d[i])
        result.append((human, robot))
    return result


@dataclass(frozen=True)
class Layout:
    """What both models are built from, computed once: each object's windows, the position
    cliques and the chains of the packing order."""

    spans: list[tuple[Window, Window | None]]
    cliques: list[Clique]
    chains: list[list[int]]

    @classmethod
    def of(cls, problem: Problem, deadline: Deadline | None = None) -> Layout:
        """The layout of ``problem``; raises `OutOfTime` if ``deadline`` passes meanwhile."""
        return cls(windows(problem), position_cliques(problem, deadline), order_chains(problem))


def add_assignment_rules(
    model: cp_model.CpModel, layout: Layout, human: list[cp_model.IntVar]
) -> None:
    """Constraint 1 and the pins, and no agent takes an object it has no time window for."""
    for i, (human_window, robot_window) in enumerate(layout.spans):
        if robot_window is None or robot_window.empty:
            model.add(human[i] == 1)
        elif human_window.empty:
            model.add(human[i] == 0)


def objective(
    problem: Problem, human: list[cp_model.IntVar], makespan: cp_model.IntVar
) -> cp_model.LinearExprT:
    """The integer objective that orders plans exactly as f (see `ObjectiveWeights`)."""
    weights = problem.weights
    coefficients = [
        weights.strain * weights.strain_units(problem.strain[i]) for i in problem.objects
    ]
    return cp_model.LinearExpr.weighted_sum([makespan, *human], [weights.time, *coefficients])


@dataclass(frozen=True)
class _Member:
    """One agent's optional pick of one object, as the work bounds see it."""

    object: int
    by_human: bool
    window: Window


def _presence_sum(
    human: list[cp_model.IntVar], members: list[_Member], weight: Callable[[_Member], int]
) -> cp_model.LinearExpr:
    """``sum(weight(m) * presence(m))``: presence is ``human`` for the human's picks and
    ``1 - human`` for the robot's."""
    coefficients: dict[int, int] = {}
    constant = 0
    for m in members:
        w = weight(m)
        if m.by_human:
            coefficients[m.object] = coefficients.get(m.object, 0) + w
        else:
            coefficients[m.object] = coefficients.get(m.object, 0) - w
            constant += w
    return (
        cp_model.LinearExpr.weighted_sum(
            [human[i] for i in coefficients], list(coefficients.values())
        )
        + constant
    )


def _literal(human: list[cp_model.IntVar], m: _Member) -> cp_model.LiteralT:
    return human[m.object] if m.by_human else ~human[m.object]


@dataclass(frozen=True)
class Clique:
    """Picks that pairwise may not overlap: the robot's at x <= p, the human's at x >= p."""

    robot: tuple[int, ...]
    human: tuple[int, ...]


def position_cliques(problem: Problem, deadline: Deadline | None = None) -> list[Clique]:
    cliques = []
    for p in sorted(set(problem.x)):
        if deadline is not None:
            deadline.check()
        robot = tuple(
            i for i in problem.objects if problem.may_take(i, False) and problem.x[i] <= p
        )
        human = tuple(j for j in problem.objects if problem.x[j] >= p)
        cliques.append(Clique(robot, human))
    return cliques


def add_work_bounds(
    model: cp_model.CpModel,
    layout: Layout,
    human: list[cp_model.IntVar],
    makespan: cp_model.IntVar,
    position_cliques_too: bool,
    *,
    deadline: Deadline | None = None,
) -> None:
    """The makespan is at least the work of any set of picks that may not overlap, from
    the earliest time one of them may start (each agent's picks; each position clique;
    each chain of the packing order)."""
    spans = layout.spans
    by_human = {j: _Member(j, True, spans[j][0]) for j in range(len(spans))}
    by_robot = {i: _Member(i, False, robot) for i, (_, robot) in enumerate(spans) if robot}
    # Every object is picked by someone, so the makespan is at least this anyway:
    floor = max(
        min(
            m.window.release + m.window.duration
            for m in (by_human[i], by_robot.get(i, by_human[i]))
        )
        for i in by_human
    )
    for i, member in by_human.items():
        choices = [member, *([by_robot[i]] if i in by_robot else [])]
        end = _presence_sum(human, choices, lambda m: m.window.release + m.window.duration)
        model.add(makespan >= end)
    groups = [list(by_human.values()), list(by_robot.values())]
    groups += [
        [m for i in chain for m in (by_human[i], by_robot.get(i)) if m is not None]
        for chain in layout.chains
    ]
    if position_cliques_too:
        groups += [
            [by_robot[i] for i in c.robot] + [by_human[j] for j in c.human] for c in layout.cliques
        ]
    for members in groups:
        if deadline is not None:
            deadline.check()
        if not members:
            continue
        earliest = min(m.window.release for m in members)
        work = _presence_sum(human, members, lambda m: m.window.duration)
        if earliest <= floor:
            model.add(makespan >= earliest + work)
            continue
        some = model.new_bool_var("")  # the offset holds only if one of them is picked at all
        literals = [_literal(human, m) for m in members]
        model.add_bool_or(literals).only_enforce_if(some)
        for literal in literals:
            model.add_implication(literal, some)
        model.add(makespan >= work + earliest * some)


def order_chains(problem: Problem) -> list[list[int]]:
    """Chains of the packing order, one per object that nothing must follow: the longest
    (by the shorter of the two durations) that ends at it. Their picks never overlap."""
    if not problem.precedence:
        return []
    shortest = problem.shortest_duration
    length = [0.0] * problem.n
    previous: list[int | None] = [None] * problem.n
    for i in sorted(problem.objects, key=problem.rank.__getitem__):
        for a in problem.predecessors[i]:
            if length[a] > length[i]:
                length[i], previous[i] = length[a], a
        length[i] += shortest[i]
    chains: list[list[int]] = []
    for i in problem.objects:
        if problem.successors[i] or previous[i] is None:
            continue
        chain: list[int] = []
        node: int | None = i
        while node is not None:
            chain.append(node)
            node = previous[node]
        chains.append(chain[::-1])
    return chains


class FullModel:
    """The CP-SAT model of one problem, with handles on its decision variables.

    Building it checks ``deadline`` and raises `OutOfTime` when it passes (large kits).
    """

    def __init__(
        self,
        problem: Problem,
        options: CpSatOptions,
        layout: Layout | None = None,
        deadline: Deadline | None = None,
    ) -> None:
        self.problem = problem
        layout = Layout.of(problem) if layout is None else layout
        grid = problem.grid
        m = self.model = cp_model.CpModel()
        K = problem.objects
        spans = layout.spans

        self.human = [m.new_bool_var(f"human_{i}") for i in K]
        self.flags: list[tuple[cp_model.IntVar, tuple[int, ...], tuple[int, ...]]] = []
        self.order_start: dict[int, cp_model.IntVar] = {}
        self.human_start: list[cp_model.IntVar] = []
        self.robot_start: list[cp_model.IntVar | None] = []
        human_pick: dict[int, cp_model.IntervalVar] = {}
        robot_pick: dict[int, cp_model.IntervalVar] = {}
        add_assignment_rules(m, layout, self.human)
        for i, (human_window, robot_window) in enumerate(spans):
            start = _start_var(m, human_window)
            self.human_start.append(start)
            human_pick[i] = m.new_optional_fixed_size_interval_var(
                start, human_window.duration, self.human[i], f"h{i}"
            )
            if robot_window is None:
                self.robot_start.append(None)
                continue
            start = _start_var(m, robot_window)
            self.robot_start.append(start)
            robot_pick[i] = m.new_optional_fixed_size_interval_var(
                start, robot_window.duration, ~self.human[i], f"r{i}"
            )

        # Constraints 2 and 3.
        if options.position_cliques:
            for clique in layout.cliques:
                if deadline is not None:
                    deadline.check()
                m.add_no_overlap(
                    [robot_pick[i] for i in clique.robot] + [human_pick[j] for j in clique.human]
                )
        else:
            m.add_no_overlap(list(human_pick.values()))
            m.add_no_overlap(list(robot_pick.values()))
            for i, j in problem.R:
                if i in robot_pick:
                    m.add_no_overlap([robot_pick[i], human_pick[j]])

        # The packing order: one start and one end per object in it, whoever picks it.
        if problem.precedence:
            self._order(spans, human_pick, robot_pick)

        # Constraint 7: the human picks without idle time from the start offset on, but
        # for the robot's picks that must come before others.
        dh = [window.duration for window, _ in spans]
        waits = [
            grid.ticks(problem.robot_duration[k]) * (1 - self.human[k])
            for k in sorted(problem.leads)
            if spans[k][1] is not None
        ]
        load = cp_model.LinearExpr.weighted_sum(self.human, dh) + sum(waits)
        if problem.first:
            latest_end = load + grid.ticks(problem.box_change)
        else:
            n = self._any(
                [i for i in K if i in problem.I_h],
                [k for k in sorted(problem.leads) if self.robot_start[k] is not None],
            )
            m_ = self._any([i for i in K if i not in problem.I_h], [])
            latest_end = load + grid.ticks(problem.t_rem_h) * m_ + grid.ticks(problem.t_rem_r) * n
        for i in K:  # one sum per object: it propagates better than one shared variable
            if deadline is not None:
                deadline.check()
            m.add(self.human_start[i] + dh[i] <= latest_end).only_enforce_if(self.human[i])

        # Constraint 8: the makespan; constraint 9: the strain, in the objective.
        self.makespan = m.new_int_var(0, grid.ticks(problem.t_max), "makespan")
        for i, (human_window, robot_window) in enumerate(spans):
            m.add(self.makespan >= self.human_start[i] + human_window.duration).only_enforce_if(
                self.human[i]
            )
            robot_start = self.robot_start[i]
            if robot_start is not None and robot_window is not None:
                m.add(self.makespan >= robot_start + robot_window.duration).only_enforce_if(
                    ~self.human[i]
                )
        if options.work_bounds:
            add_work_bounds(
                m, layout, self.human, self.makespan, options.position_cliques, deadline=deadline
            )
        if options.symmetry_breaking:
            self._break_symmetry()
        self.objective = objective(problem, self.human, self.makespan)
        m.minimize(self.objective)

    def _break_symmetry(self) -> None:
        """The human takes the first of identical objects, and each agent takes them in order."""
        m = self.model
        for group in identical_groups(self.problem):
            for a, b in itertools.pairwise(group):
                m.add_implication(self.human[b], self.human[a])
                both_human = [self.human[a], self.human[b]]
                m.add(self.human_start[a] < self.human_start[b]).only_enforce_if(both_human)
                robot_a, robot_b = self.robot_start[a], self.robot_start[b]
                if robot_a is not None and robot_b is not None:
                    both_robot = [~self.human[a], ~self.human[b]]
                    m.add(robot_a < robot_b).only_enforce_if(both_robot)

    def _order(
        self,
        spans: list[tuple[Window, Window | None]],
        human_pick: dict[int, cp_model.IntervalVar],
        robot_pick: dict[int, cp_model.IntervalVar],
    ) -> None:
        """Each object of the packing order gets one start and one end; ends precede starts."""
        m, problem = self.model, self.problem
        start = self.order_start
        end: dict[int, cp_model.LinearExprT] = {}
        for i in sorted({k for pair in problem.precedence for k in pair}):
            human_window, robot_window = spans[i]
            low = min(w.release for w in (human_window, robot_window) if w and not w.empty)
            high = max(w.latest for w in (human_window, robot_window) if w and not w.empty)
            start[i] = m.new_int_var(low, max(low, high), f"start_{i}")
            m.add(start[i] == self.human_start[i]).only_enforce_if(self.human[i])
            robot_start = self.robot_start[i]
            if robot_start is None or robot_window is None:
                end[i] = start[i] + human_window.duration
                continue
            m.add(start[i] == robot_start).only_enforce_if(~self.human[i])
            end[i] = (
                start[i]
                + robot_window.duration
                + (human_window.duration - robot_window.duration) * self.human[i]
            )
        for i, j in problem.precedence:
            m.add(end[i] <= start[j])

    def _any(self, by_human: list[int], by_robot: list[int]) -> cp_model.IntVar:
        """A literal that is true when the human takes one of ``by_human`` or the robot one
        of ``by_robot`` (the thesis's n and m)."""
        literals = [self.human[i] for i in by_human] + [~self.human[i] for i in by_robot]
        flag = self.model.new_bool_var("")
        if literals:
            self.model.add_bool_or(literals).only_enforce_if(flag)
            for literal in literals:
                self.model.add_implication(literal, flag)
        else:
            self.model.add(flag == 0)
        self.flags.append((flag, tuple(by_human), tuple(by_robot)))
        return flag

    def add_hint(
        self, plan: Schedule, symmetry_breaking: bool, model: cp_model.CpModel | None = None
    ) -> None:
        """Start the search from a known plan of the same objects: a complete assignment.
        ``model`` is this model or a copy of it (`with_assignment`)."""
        grid = self.problem.grid
        model = self.model if model is None else model
        try:
            picks = [plan.pick(object_id) for object_id in self.problem.ids]
        except KeyError:
            return  # not a plan of these objects
        if symmetry_breaking:
            picks = canonical_picks(self.problem, picks)
        model.clear_hints()  # type: ignore[no-untyped-call]
        human: set[int] = set()
        for i, pick in enumerate(picks):
            robot_start = self.robot_start[i]
            is_human = pick.agent == Agent.HUMAN or robot_start is None
            if is_human:
                human.add(i)
            model.add_hint(self.human[i], is_human)
            chosen, other = (
                (self.human_start[i], robot_start)
                if is_human
                else (robot_start, self.human_start[i])
            )
            assert chosen is not None
            model.add_hint(chosen, grid.ticks(pick.start))
            if other is not None:
                model.add_hint(other, other.proto.domain[0])
        for flag, by_human, by_robot in self.flags:
            model.add_hint(
                flag, any(i in human for i in by_human) or any(i not in human for i in by_robot)
            )
        for i, start in self.order_start.items():
            model.add_hint(start, grid.ticks(picks[i].start))
        model.add_hint(self.makespan, grid.ticks(max(p.end for p in picks)))

    def around(
        self, human: frozenset[int], starts: tuple[int, ...], free: frozenset[int]
    ) -> cp_model.CpModel:
        """A copy of the model near a plan (``starts`` in ticks): the objects outside
        ``free`` keep their agent and their order in that agent's sequence, the ``free``
        ones may go anywhere. A large neighbourhood, small enough to search in a few ms."""
        copy = self.model.clone()
        fixed = [i for i in self.problem.objects if i not in free]
        for i in fixed:
            copy.add(copy.get_bool_var_from_proto_index(self.human[i].index) == (i in human))
        for by_human in (True, False):
            sequence = sorted(
                (i for i in fixed if (i in human) == by_human), key=starts.__getitem__
            )
            variables = [self.human_start[i] if by_human else self.robot_start[i] for i in sequence]
            durations = [
                self.problem.grid.ticks(
                    self.problem.human_duration[i] if by_human else self.problem.robot_duration[i]
                )
                for i in sequence
            ]
            for (a, b), d in zip(itertools.pairwise(variables), durations, strict=False):
                assert a is not None and b is not None
                copy.add(
                    copy.get_int_var_from_proto_index(a.index) + d
                    <= copy.get_int_var_from_proto_index(b.index)
                )
        return copy

    def with_assignment(self, human: frozenset[int]) -> cp_model.CpModel:
        """A copy of the model with the assignment fixed: what is left is sequencing."""
        copy = self.model.clone()
        for i, literal in enumerate(self.human):
            copy.add(copy.get_bool_var_from_proto_index(literal.index) == (i in human))
        return copy


class Master:
    """The assignment master: who picks what, and the makespan, under the work bounds."""

    def __init__(
        self,
        problem: Problem,
        options: CpSatOptions,
        layout: Layout | None = None,
        deadline: Deadline | None = None,
    ) -> None:
        self.problem = problem
        layout = Layout.of(problem) if layout is None else layout
        m = self.model = cp_model.CpModel()
        self.human = [m.new_bool_var(f"human_{i}") for i in problem.objects]
        makespan = m.new_int_var(0, problem.grid.ticks(problem.t_max), "makespan")
        add_assignment_rules(m, layout, self.human)
        add_work_bounds(
            m, layout, self.human, makespan, options.position_cliques, deadline=deadline
        )
        self.objective = objective(problem, self.human, makespan)
        m.minimize(self.objective)

    def exclude(self, human: frozenset[int]) -> None:
        """A no-good: the master may not return this assignment again."""
        self.model.add_bool_or(
            [~literal if i in human else literal for i, literal in enumerate(self.human)]
        )


def _start_var(model: cp_model.CpModel, window: Window) -> cp_model.IntVar:
    return model.new_int_var(window.release, max(window.release, window.latest), "")


def identical_groups(problem: Problem) -> list[list[int]]:
    """Groups of objects that no plan can tell apart (same position, durations, strain,
    rules)."""
    groups: dict[tuple[object, ...], list[int]] = {}
    for i in problem.objects:
        key = (
            problem.x[i],
            problem.human_duration[i],
            problem.robot_duration[i],
            problem.strain[i],
            problem.pickable[i],
            problem.pin(i),
            i in problem.I_h,
            i in problem.I_r,
            frozenset(problem.successors[i]),
            frozenset(problem.predecessors[i]),
        )
        groups.setdefault(key, []).append(i)
    return [group for group in groups.values() if len(group) > 1]


def canonical_picks(problem: Problem, picks: list[Pick]) -> list[Pick]:
    """The same plan with identical objects relabelled into the symmetry-breaking order."""
    result = list(picks)
    for group in identical_groups(problem):
        ordered = sorted((picks[i] for i in group), key=lambda p: (p.agent != Agent.HUMAN, p.start))
        for i, pick in zip(group, ordered, strict=True):
            result[i] = pick.model_copy(update={"object": problem.ids[i]})
    return result
