"""Solving with CP-SAT against one deadline: first plans, decomposition, neighbourhoods,
full search.

1. First plans: the human-only plan, the plan being replaced (on a re-plan, kept in its
   order and moved as early as the new state allows) and the heuristic's; the best is the
   answer if nothing better is found in time.
2. The models are built (on a very large kit the deadline may pass while building: the
   best plan so far is then the answer).
3. Decomposition (logic-based Benders, from 10 objects): the assignment master gives an
   assignment and a lower bound; can the full model with that assignment fixed meet the
   bound? If so the plan is proven optimal at once. If not, the best plan of that
   near-best assignment is looked for (capped), the assignment is cut off and the master
   asked again, its last bound as a floor, a few rounds. From 30 to 100 objects with a
   packing order each assignment is first planned in time order
   (`cokitting.scheduling.generation`: the best of up to a hundred plans, polished), far
   closer to its best plan there than the decoder comes.
   After the first round (most kits are proven by it) and after the rounds, the local
   search polishes the best plan. From 30 objects with a packing order each round first
   checks the bound with a search that places the picks in time order (it finds a plan
   that meets the bound far sooner there, but cannot prove there is none), after asking
   for a plan within 2 % of the bound (found far sooner still, or proven not to be there),
   then polishes the assignment's decoded plan and looks for its best plan; a
   large-neighbourhood search follows the first round. Under 30 objects with a packing
   order, the checks of an assignment use CP-SAT's strongest no-overlap propagation: it
   proves in a tenth of the time that an assignment cannot meet a bound there, but costs
   more than it buys on other kits and on larger ones.
4. A large-neighbourhood search around the best plan: a few objects freed, the others
   kept with their agent and order, CP-SAT places the freed ones (from 10 objects).
5. The full model, started from the best plan so far and told the lower bound proven so
   far, for the time left.

Every solver call gets only the time left; see `cokitting.scheduling.deadline`.
"""

from __future__ import annotations

import itertools
import math
import random
from dataclasses import dataclass, field

from ortools.sat.python import cp_model

from cokitting.model import Agent, Schedule, Status
from cokitting.scheduling.baseline import human_only_solution
from cokitting.scheduling.cpsat.model import (
    DEFAULT_OPTIONS,
    CpSatOptions,
    FullModel,
    Layout,
    Master,
    canonical_picks,
)
from cokitting.scheduling.deadline import Deadline, OutOfTime
from cokitting.scheduling.generation import planned, worth_making
from cokitting.scheduling.heuristic import decoded, heuristic_solution
from cokitting.scheduling.local_search import improved
from cokitting.scheduling.problem import Problem
from cokitting.scheduling.solution import Solution, duration, repaired, to_schedule

#: Rounds of the decomposition, and its share of the time limit, before the full search.
DECOMPOSITION_ROUNDS = 6
DECOMPOSITION_SHARE = 0.8
#: Below this many objects the full search alone is as fast (benchmarks/scheduler.py).
DECOMPOSITION_FROM = 10
#: The most of the decomposition's time left that sequencing one assignment may take: a
#: sequencing that does not meet the master's bound can be slow to prove.
SEQUENCING_SHARE = 0.3
#: From this many objects, on kits with a packing order, each master assignment's decoded
#: plan is polished (the decoder is far off there), and the check that the assignment meets
#: the master's bound may take at most this share of the time: on 40-object kits that
#: check, when the answer is no, can take far longer than the time limit. On smaller kits
#: it answers in time and usually proves the optimum; without a packing order the polish
#: cost more than it bought (a 40-object fine-grid kit: 5 % off instead of 0 %).
MASTER_POLISH_FROM = 30
MEETS_SHARE = 0.4
#: From MASTER_POLISH_FROM objects with a packing order (``packing_rounds``): the share of
#: the decomposition's time left that a round's bound check may take, the share of that
#: given to the search in time order first, and the share of the time left given to the
#: large-neighbourhood search after the first round.
PACKING_CHECK_SHARE = 0.5
TIME_ORDER_SHARE = 0.8
ROUND_NEIGHBOURHOOD_SHARE = 0.3
#: With ``slack_checks``, before those: the share of the check's time in which CP-SAT is
#: asked for a plan of the assignment within this fraction of the master's bound (far
#: sooner found than one meeting it: within 2 % of the best known in 0.02-0.2 s, as good
#: as it in 0.15 s to over 3 s, on five of six 40-object kits tried), or told there is
#: none (a stronger bound on the assignment).
SLACK = 0.02
SLACK_SHARE = 0.6
#: With a packing order, the most time (seconds) the plans of one master assignment made
#: in time order may take, with their polish (a hundred take about 0.1 s at 40 objects).
SAMPLING_MOST = 0.15
#: The heuristic's share of the time limit, and its most (it is done sooner on most kits:
#: some 40 ms at 20 objects, 300 ms at 40); the local search's share.
HEURISTIC_SHARE = 0.25
HEURISTIC_MOST = 0.3
LOCAL_SEARCH_SHARE = 0.25
#: The local search's share of the time left after the decomposition, if it did not prove.
REPOLISH_SHARE = 0.5
#: Below this many objects CP-SAT proves the optimum sooner than the local search ends.
LOCAL_SEARCH_FROM = 10
#: Time kept back from every solver call for reading its answer (seconds; measured in
#: benchmarks/scheduler.py), and the least time worth starting a call with.
SOLVER_MARGIN = 0.005
SOLVER_LEAST = 0.002
#: The large-neighbourhood search: its share of the time left after the decomposition and
#: its most (seconds), the steps in a row without a better plan after which it gives the
#: rest of the time to the full search (with a long limit, a search that has stalled only
#: delays the proof: 20-object kits proven in 0.3 s took 7 s at a 10 s limit), how many
#: objects it frees at first and at least, the most one step may take, its seed.
NEIGHBOURHOOD_SHARE = 0.7
NEIGHBOURHOOD_MOST = 1.0
NEIGHBOURHOOD_STALL = 8
NEIGHBOURHOOD_SIZE = 6
NEIGHBOURHOOD_LEAST = 4
NEIGHBOURHOOD_SECONDS = 0.05
NEIGHBOURHOOD_SEED = 0


def plan_value(problem: Problem, solution: Solution) -> int:
    """The integer objective of a plan, as the models count it."""
    grid, weights = problem.grid, problem.weights
    makespan = max(
        grid.ticks(solution.starts[i] + duration(problem, i, i in solution.human))
        for i in problem.objects
    )
    strain = sum(weights.strain_units(problem.strain[i]) for i in solution.human)
    return weights.time * makespan + weights.strain * strain


def _solver(deadline: Deadline, options: CpSatOptions, lp_search: bool) -> cp_model.CpSolver:
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = max(deadline.left() - SOLVER_MARGIN, 0.001)
    solver.parameters.num_workers = options.workers
    solver.parameters.random_seed = 0
    if lp_search:
        solver.parameters.search_branching = cp_model.LP_SEARCH
    solver.parameters.hint_conflict_limit = 0  # take a hint as a first plan, then search freely
    solver.parameters.catch_sigint_signal = False  # leave Ctrl-C to the application
    return solver


def _worth_a_call(deadline: Deadline) -> bool:
    return deadline.left() - SOLVER_MARGIN >= SOLVER_LEAST


def _read(problem: Problem, solver: cp_model.CpSolver, full: FullModel) -> Solution:
    human = frozenset(i for i in problem.objects if solver.boolean_value(full.human[i]))
    starts = []
    for i in problem.objects:
        var = full.human_start[i] if i in human else full.robot_start[i]
        assert var is not None
        starts.append(problem.grid.seconds(solver.value(var)))
    return Solution(Status.FEASIBLE, human, tuple(starts))


@dataclass
class _Search:
    """The best plan so far and the best lower bound proven so far (integer objective)."""

    problem: Problem
    options: CpSatOptions
    deadline: Deadline
    plan: Solution | None = None
    value: float = math.inf
    lower: float = 0.0
    polished: Solution | None = field(default=None, repr=False)  # a known local optimum
    decodings: dict[frozenset[int], Solution] = field(default_factory=dict, repr=False)
    first_plans: dict[frozenset[int], Solution] = field(default_factory=dict, repr=False)

    def polish(self, share: float) -> None:
        """The local search from the best plan, for ``share`` of the time left; again only
        if the plan has changed or the last search was cut short."""
        if self.plan is None or self.plan == self.polished:
            return
        result = improved(
            self.problem, self.plan, self.deadline.sooner(share * self.deadline.left())
        )
        self.offer(result.plan)
        if result.local_optimum:  # from here the search would come back to the same plan
            self.polished = self.plan

    def offer(self, plan: Solution | None) -> None:
        if plan is None:
            return
        value = plan_value(self.problem, plan)
        if value < self.value:
            self.plan, self.value = plan, value

    @property
    def proven(self) -> bool:
        return self.plan is not None and self.lower >= self.value

    @property
    def time_order(self) -> bool:
        """Whether assignments are also planned in time order (`worth_making`)."""
        return self.options.time_order_plans and worth_making(self.problem)

    @property
    def large_packing(self) -> bool:
        """A kit with a packing order, from MASTER_POLISH_FROM objects."""
        return bool(self.problem.precedence) and self.problem.n >= MASTER_POLISH_FROM

    @property
    def strong_checks(self) -> bool:
        """Whether an assignment's checks use CP-SAT's strong no-overlap propagation: with
        a packing order, under MASTER_POLISH_FROM objects."""
        precedence = bool(self.problem.precedence)
        return self.options.strong_propagation and precedence and not self.large_packing

    def decompose(self, full: FullModel, layout: Layout, polish: bool) -> None:
        """The master rounds; ``polish``: the local search after the first, if it did not
        prove the optimum (most kits are proven in the first round: they need no polish)."""
        master = Master(self.problem, self.options, layout, self.deadline)
        stop = self.deadline.share(DECOMPOSITION_SHARE)
        explored = math.inf  # the least lower bound of the assignments cut off so far
        large = self.options.master_polish and self.large_packing
        rounds = large and self.options.packing_rounds
        for round_ in range(DECOMPOSITION_ROUNDS):
            if round_ == 1 and polish and not self.proven:
                self.polish(LOCAL_SEARCH_SHARE)
                if rounds and self.options.neighbourhoods and not self.proven:
                    self.neighbourhoods(full, ROUND_NEIGHBOURHOOD_SHARE)
            if self.proven or not _worth_a_call(stop):
                return
            solver = _solver(stop, self.options, lp_search=False)
            code = solver.solve(master.model)
            if code == cp_model.INFEASIBLE:  # every assignment has been cut off
                self.lower = max(self.lower, explored)
                return
            if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                self.lower = max(self.lower, min(solver.best_objective_bound, explored))
                return
            human = frozenset(
                i for i in self.problem.objects if solver.boolean_value(master.human[i])
            )
            bound = math.ceil(solver.best_objective_bound - 1e-6)  # for this assignment too
            self.lower = max(self.lower, min(bound, explored))
            if self.proven:
                return
            if rounds:
                check = stop.sooner(PACKING_CHECK_SHARE * stop.left())
                slack = SLACK if self.options.slack_checks else 0.0
                least = self._meets(
                    full, human, bound, check, time_order=TIME_ORDER_SHARE, slack=slack
                )
                if polish and self.value > bound:  # the assignment's best plan is not known yet
                    self._polish_assignment(human)
            else:
                if polish and large:
                    self._polish_assignment(human)
                meets = stop.sooner(MEETS_SHARE * stop.left()) if large else stop
                least = self._meets(full, human, bound, meets)
            unknown = least > bound or (rounds and self.value > bound)
            if self.options.master_plans and unknown and not self.proven:
                cap = stop.sooner(SEQUENCING_SHARE * stop.left())
                least = max(least, self._best_plan(full, human, least, cap))
            explored = min(explored, least)
            if code != cp_model.OPTIMAL:  # out of time in the master
                return
            master.exclude(human)
            master.model.add(master.objective >= bound)

    def _polish_assignment(self, human: frozenset[int]) -> None:
        """The local search from the decoder's plan of a master assignment: the master's
        assignment is most often near the best, its decoded plan far from it (packing
        orders, fine grids), and a few moves bring it close."""
        start = self._decoded(human)
        budget = self.deadline.sooner(LOCAL_SEARCH_SHARE * self.deadline.left())
        self.offer(improved(self.problem, start, budget).plan)

    def _best_plan(
        self, full: FullModel, human: frozenset[int], bound: float, stop: Deadline
    ) -> float:
        """The best plan of an assignment whose plans are worth at least ``bound``, if it is
        better than the best so far; returns a lower bound on the assignment's best."""
        if not _worth_a_call(stop):
            return bound
        fixed = self._fixed(full, human)
        if math.isfinite(self.value):
            fixed.add(full.objective <= int(self.value) - 1)
        fixed.add(full.objective >= math.ceil(bound))
        solver, code = self._solve_fixed(full, fixed, stop)
        if code == cp_model.OPTIMAL:
            return float(solver.objective_value)
        if code == cp_model.INFEASIBLE:  # no better than the plan we have
            return self.value
        return max(bound, math.ceil(solver.best_objective_bound - 1e-6))

    def _meets(
        self,
        full: FullModel,
        human: frozenset[int],
        bound: int,
        stop: Deadline,
        *,
        time_order: float = 0.0,
        slack: float = 0.0,
    ) -> float:
        """Whether an assignment can be sequenced to meet the master's bound: a feasibility
        question, which CP-SAT answers far faster than the optimisation; returns a lower
        bound on the assignment's best plan. Up to three searches, one after the other,
        each until its share of the check's time (counted from the start) has passed:
        with ``slack``, one for a plan within that fraction of the bound, until
        `SLACK_SHARE`; with ``time_order``, one placing the picks in time order, until that
        share; CP-SAT's own search for a plan meeting the bound, until ``stop``."""
        if not _worth_a_call(stop):
            return bound
        searches: list[tuple[Deadline, int, bool]] = []  # until when, the target, in order
        if slack:
            searches.append(
                (stop.sooner(SLACK_SHARE * stop.left()), bound + math.ceil(slack * bound), False)
            )
        if time_order:
            searches.append((stop.sooner(time_order * stop.left()), bound, True))
        searches.append((stop, bound, False))
        for until, target, in_time_order in searches:
            fixed = self._fixed(full, human)
            fixed.add(full.objective <= target)
            _, code = self._solve_fixed(full, fixed, until, human if in_time_order else None)
            if code == cp_model.INFEASIBLE:  # no plan of the assignment is worth target or less
                return target + 1
            if code in (cp_model.OPTIMAL, cp_model.FEASIBLE) and target == bound:
                return bound
        return bound

    def _fixed(self, full: FullModel, human: frozenset[int]) -> cp_model.CpModel:
        """The full model with the assignment fixed, started from its best plan so far."""
        fixed = full.with_assignment(human)
        known = self.plan is not None and self.plan.human == human
        plan = self.plan if known and self.plan is not None else self._first_plan(human)
        start = to_schedule(self.problem, plan)
        full.add_hint(start, self.options.symmetry_breaking, fixed)
        return fixed

    def _decoded(self, human: frozenset[int]) -> Solution:
        """The decoder's plan of an assignment, made once, by the deadline (on a very large
        kit it may not be done by then: the human-only plan stands in): the local search's
        start, as it moves plans of the decoder's kind."""
        if human not in self.decodings:
            self.decodings[human] = decoded(self.problem, human, self.deadline.end)
        return self.decodings[human]

    def _first_plan(self, human: frozenset[int]) -> Solution:
        """The best first plan of an assignment, the hint of its searches: the decoder's,
        or with a packing order the best of the plans made in time order, polished
        (`SAMPLING_MOST`), if better, which is offered as the best plan."""
        if human not in self.first_plans:
            plan = self._decoded(human)
            if self.time_order:
                made = planned(self.problem, human, self.deadline.sooner(SAMPLING_MOST).end)
                if made is not None and plan_value(self.problem, made) < plan_value(
                    self.problem, plan
                ):
                    plan = made
                    self.offer(plan)
            self.first_plans[human] = plan
        return self.first_plans[human]

    def _solve_fixed(
        self,
        full: FullModel,
        fixed: cp_model.CpModel,
        stop: Deadline,
        in_time_order: frozenset[int] | None = None,
    ) -> tuple[cp_model.CpSolver, cp_model.CpSolverStatus]:
        """Solve a model whose assignment is fixed; ``in_time_order``: that assignment,
        whose picks are then placed earliest start first."""
        solver = _solver(stop, self.options, lp_search=False)
        if self.strong_checks:
            solver.parameters.use_strong_propagation_in_disjunctive = True
        if in_time_order is not None:
            starts = (
                full.human_start[i] if i in in_time_order else full.robot_start[i]
                for i in self.problem.objects
            )
            fixed.add_decision_strategy(
                [fixed.get_int_var_from_proto_index(v.index) for v in starts if v is not None],
                cp_model.CHOOSE_LOWEST_MIN,
                cp_model.SELECT_MIN_VALUE,
            )
            solver.parameters.search_branching = cp_model.FIXED_SEARCH
        code = solver.solve(fixed)
        if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            self.offer(_read(self.problem, solver, full))
        return solver, code

    def neighbourhoods(self, full: FullModel, share: float) -> None:
        """A large-neighbourhood search for ``share`` of the time left: free a few objects
        of the best plan (picks close in time, on the rack, or in the packing order), keep
        the others' agents and order, and let CP-SAT place the free ones best."""
        stop = self.deadline.sooner(min(NEIGHBOURHOOD_MOST, share * self.deadline.left()))
        rng = random.Random(NEIGHBOURHOOD_SEED)
        size = min(self.problem.n, NEIGHBOURHOOD_SIZE)
        kinds = itertools.cycle(_NEIGHBOURHOODS)
        stalled = 0
        while (
            _worth_a_call(stop)
            and not self.proven
            and self.plan is not None
            and stalled < NEIGHBOURHOOD_STALL
        ):
            value = self.value
            human, starts = self._ticks(self.plan)
            free = next(kinds)(self.problem, starts, size, rng)
            model = full.around(human, starts, free)
            full.add_hint(
                to_schedule(self.problem, self.plan), self.options.symmetry_breaking, model
            )
            model.add(full.objective <= int(self.value))
            solver = _solver(stop.sooner(NEIGHBOURHOOD_SECONDS), self.options, lp_search=False)
            solver.parameters.cp_model_presolve = False  # it would take longer than the search
            code = solver.solve(model)
            if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                self.offer(_read(self.problem, solver, full))
            stalled = stalled + 1 if self.value >= value else 0
            # Grow the neighbourhood while CP-SAT settles it, shrink it when it does not.
            grown = size + 1 if code == cp_model.OPTIMAL else size - 1
            size = max(NEIGHBOURHOOD_LEAST, min(self.problem.n, grown))

    def _ticks(self, plan: Solution) -> tuple[frozenset[int], tuple[int, ...]]:
        """The plan as the model's hint sees it (identical objects in the symmetry-breaking
        order): who picks what, and the starts in ticks."""
        schedule = to_schedule(self.problem, plan)
        picks = [schedule.pick(object_id) for object_id in self.problem.ids]
        if self.options.symmetry_breaking:
            picks = canonical_picks(self.problem, picks)
        human = frozenset(i for i, pick in enumerate(picks) if pick.agent == Agent.HUMAN)
        return human, tuple(self.problem.grid.ticks(pick.start) for pick in picks)

    def full_search(self, full: FullModel) -> None:
        if self.plan is not None:
            full.add_hint(to_schedule(self.problem, self.plan), self.options.symmetry_breaking)
        full.model.add(full.objective >= math.ceil(self.lower))
        if not _worth_a_call(self.deadline):
            return
        solver = _solver(self.deadline, self.options, self.options.lp_search)
        code = solver.solve(full.model)
        if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            self.offer(_read(self.problem, solver, full))
        if code == cp_model.OPTIMAL:
            self.lower = self.value
        elif code in (cp_model.FEASIBLE, cp_model.UNKNOWN):
            self.lower = max(self.lower, solver.best_objective_bound)


def _in_time(
    problem: Problem, starts: tuple[int, ...], size: int, rng: random.Random
) -> frozenset[int]:
    """``size`` picks next to each other in time, from a random one on."""
    order = sorted(problem.objects, key=lambda i: (starts[i], i))
    first = rng.randrange(max(1, len(order) - size + 1))
    return frozenset(order[first : first + size])


def _on_the_rack(
    problem: Problem, starts: tuple[int, ...], size: int, rng: random.Random
) -> frozenset[int]:
    """The ``size`` objects nearest a random one on the rack."""
    centre = problem.x[rng.randrange(problem.n)]
    near = sorted(problem.objects, key=lambda i: (abs(problem.x[i] - centre), starts[i], i))
    return frozenset(near[:size])


def _in_order(
    problem: Problem, starts: tuple[int, ...], size: int, rng: random.Random
) -> frozenset[int]:
    """A random object, those the packing order ties it to, and the picks nearest it in
    time (only the latter when it has no packing order)."""
    seed = rng.randrange(problem.n)
    free = {seed}
    frontier = [seed]
    while frontier and len(free) < size:
        i = frontier.pop(0)
        for j in (*problem.predecessors[i], *problem.successors[i]):
            if j not in free and len(free) < size:
                free.add(j)
                frontier.append(j)
    near = sorted(problem.objects, key=lambda i: (abs(starts[i] - starts[seed]), i))
    for i in near:
        if len(free) >= size:
            break
        free.add(i)
    return frozenset(free)


_NEIGHBOURHOODS = (_in_time, _on_the_rack, _in_order)


def solve_cpsat(
    problem: Problem,
    time_limit: float | Deadline,
    hint: Schedule | None = None,
    options: CpSatOptions = DEFAULT_OPTIONS,
) -> Solution:
    """Solve with CP-SAT by ``time_limit`` (seconds from now, or a deadline); deterministic
    for a given input and options when it proves the optimum in time."""
    deadline = time_limit if isinstance(time_limit, Deadline) else Deadline.after(time_limit)
    search = _Search(problem, options, deadline)
    baseline = human_only_solution(problem)  # the answer of last resort: it always fits
    search.offer(baseline)
    search.offer(repaired(problem, hint) if hint is not None else None)
    budget = min(HEURISTIC_MOST, HEURISTIC_SHARE * deadline.left())
    heuristic = heuristic_solution(
        problem, budget, baseline, in_time_order=options.time_order_plans
    )
    if options.heuristic_hint:
        search.offer(heuristic)
    decompose = options.decomposition and options.work_bounds and problem.n >= DECOMPOSITION_FROM
    polish = options.local_search and problem.n >= LOCAL_SEARCH_FROM
    if polish and not decompose:
        search.polish(LOCAL_SEARCH_SHARE)
    try:
        layout = Layout.of(problem, deadline)
        full = FullModel(problem, options, layout, deadline)
        if decompose:
            search.decompose(full, layout, polish)
            if polish and not search.proven:
                search.polish(REPOLISH_SHARE)  # from the master's plans, or further
            if options.neighbourhoods and not search.proven:
                search.neighbourhoods(full, NEIGHBOURHOOD_SHARE)
        if not search.proven:
            search.full_search(full)
    except OutOfTime:
        pass
    search.offer(heuristic)
    assert search.plan is not None
    status = Status.OPTIMAL if search.proven else Status.FEASIBLE
    bound = problem.weights.objective_bound(min(search.lower, search.value))
    return Solution(status, search.plan.human, search.plan.starts, bound)
