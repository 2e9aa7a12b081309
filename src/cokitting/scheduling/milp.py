"""The thesis's own model: the big-M MILP of section 4.3, on HiGHS.

The rows are the linearised list of the thesis, one row per printed line, with the errata
E1–E5 fixed (docs/errata.md), so that the thesis can be reproduced and the
CP-SAT backend checked. Times are continuous, in seconds.

Extensions (docs/scheduling.md, Packing order and pins): pins fix ``H_i``; the packing
order is one row per pair, ``t_i + D^h_i H_i + D^r_i (1 - H_i) <= t_j``; constraint 7 gains
the robot durations of the objects ``P`` that come before others, and ``n`` is also 1 when
the robot picks one of them.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Iterator
from typing import Any

import highspy
import numpy as np

from cokitting.model import Schedule, Status
from cokitting.scheduling.deadline import Deadline, OutOfTime
from cokitting.scheduling.problem import Problem
from cokitting.scheduling.solution import Solution, duration, repaired

#: Time kept back from HiGHS for reading its answer (seconds).
SOLVER_MARGIN = 0.005

_GAP = 1e-9


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """HiGHS prints a banner on standard output when it is first created; keep stdout clean."""
    try:
        fd = os.dup(1)
    except OSError:  # no standard output to protect
        yield
        return
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


def _new_highs() -> highspy.Highs:
    with _quiet_stdout():
        highs = highspy.Highs()  # type: ignore[no-untyped-call]
    highs.setOptionValue("output_flag", False)
    return highs


class _Milp:
    """The rows of section 4.3 over the columns H, J, t, T_K, Gamma_K, n, m.

    Building checks ``deadline`` (the rows grow with the square of the kit) and raises
    `OutOfTime` when it passes.
    """

    def __init__(self, problem: Problem, deadline: Deadline) -> None:
        self.problem = problem
        h = self.highs = _new_highs()
        h.setOptionValue("mip_rel_gap", _GAP)
        h.setOptionValue("mip_abs_gap", _GAP)
        h.setOptionValue("random_seed", 0)
        h.setOptionValue("threads", 1)
        inf = highspy.kHighsInf
        p = problem
        K = list(p.objects)
        dh, dr = p.human_duration, p.robot_duration
        big_m = p.t_max + max(*dh, *dr) + 1.0
        self.H = [h.addBinary() for _ in K]
        self.t = [h.addVariable(0.0, p.t_max) for _ in K]
        J: dict[tuple[int, int], highspy.highs_var] = {}
        for i in K:
            deadline.check()
            pairs = [(i, j) for j in K if j != i]
            if pairs:
                J.update(h.addBinaries(pairs))
        self.J = J
        T = self.T = h.addVariable(0.0, p.t_max)  # T_K <= T_max
        G = self.G = h.addVariable(0.0, inf)
        n = self.n = h.addBinary()
        m = self.m = h.addBinary()
        H, t, M = self.H, self.t, big_m

        def row(expr: highspy.highs_linear_expression, upper: float) -> None:
            h.addConstr(expr <= upper)

        for i in K:  # 1) the robot picks only what it can; and the pins
            if not p.may_take(i, False):
                h.addConstr(H[i] == 1)
            elif not p.may_take(i, True):
                h.addConstr(H[i] == 0)
        for i, j in p.R:  # 2) no crossing
            deadline.check()
            row(t[i] - t[j] - M * H[i] + M * H[j] + M * J[i, j], 2 * M - dr[i])
            row(-t[i] + t[j] - M * H[i] + M * H[j] - M * J[i, j], M - dh[j])
        for i in K:  # 3) one pick at a time
            deadline.check()
            for j in K:
                if i == j:
                    continue
                deadline.check()
                row(-t[j] + t[i] + M * H[i] + M * H[j] + M * J[i, j], 3 * M - dh[i])
                row(t[j] - t[i] + M * H[i] + M * H[j] - M * J[i, j], 2 * M - dh[j])
                if p.pickable[i] and p.pickable[j]:
                    row(-t[j] + t[i] - M * H[i] - M * H[j] + M * J[i, j], M - dr[i])
                    row(t[j] - t[i] - M * H[i] - M * H[j] - M * J[i, j], -dr[j])
        if p.first:  # 4) the box change
            for i in K:
                row(-t[i] + M * H[i], M - p.box_change)
            for i in p.L:
                row(-t[i] - M * H[i], -p.box_change)
        else:  # 5) and 6) the picks under way, with E1 fixed
            for i in K:
                if i in p.I_h:
                    row(-t[i] + M * H[i], M - p.t_rem_r)
                else:
                    row(-t[i] + M * H[i], M - p.t_rem_h)
                if not p.pickable[i]:
                    continue
                if i in p.I_r:
                    row(-t[i] - M * H[i], -p.t_rem_h)
                else:
                    row(-t[i] - M * H[i], -p.t_rem_r)
        for i, j in p.precedence:  # the packing order (an extension)
            row(t[i] - t[j] + (dh[i] - dr[i]) * H[i], -dr[i])
        # 7) continuity, with E2 fixed; the human may wait for the robot's picks in P
        first = 1.0 if p.first else 0.0
        leads = sorted(p.leads)
        for i in K:
            deadline.check()
            others = sum(dh[j] * H[j] for j in K if j != i)
            expr = -others + t[i] + (M - dh[i]) * H[i]
            for k in leads:
                expr = expr + dr[k] * H[k]
            if not p.first:
                expr = expr - p.t_rem_h * m - p.t_rem_r * n
            row(expr, M - dh[i] + p.box_change * first + sum(dr[k] for k in leads))
        for i in K:
            row(H[i] - (n if i in p.I_h else m), 0.0)
        for k in leads:
            if p.pickable[k]:
                row(-H[k] - n, -1.0)  # the robot picks k: 1 - H_k <= n
        robot_leads = [k for k in leads if p.pickable[k]]
        row(
            n - sum(H[i] for i in K if i in p.I_h) + sum(H[k] for k in robot_leads),
            float(len(robot_leads)),
        )
        row(m - sum(H[i] for i in K if i not in p.I_h), 0.0)
        # 8) the makespan, with E3 fixed
        for i in K:
            row(t[i] + (dh[i] - dr[i]) * H[i] - T, -dr[i])
        # 9) the strain
        h.addConstr(sum(p.strain[i] * H[i] for i in K) - G == 0)
        time_weight = p.alpha / p.t_max if p.t_max > 0 else 0.0
        strain_weight = (1 - p.alpha) / p.s_max if p.s_max > 0 else 0.0
        h.setObjective(time_weight * T + strain_weight * G, highspy.ObjSense.kMinimize)

    def plan_of(self, values: Any, status: Status, bound: float | None) -> Solution:
        """The plan in a vector of column values."""
        human = frozenset(i for i in self.problem.objects if values[self.H[i].index] > 0.5)
        starts = tuple(max(0.0, float(values[self.t[i].index])) for i in self.problem.objects)
        return Solution(status=status, human=human, starts=starts, bound=bound)

    def start_from(self, plan: Solution) -> None:
        """Give HiGHS a known feasible plan as its first incumbent, every column set."""
        p = self.problem
        human = plan.human
        ends = [plan.starts[i] + duration(p, i, i in human) for i in p.objects]
        values: dict[int, float] = {}
        for i in p.objects:
            values[self.H[i].index] = float(i in human)
            values[self.t[i].index] = plan.starts[i]
        for (i, j), column in self.J.items():
            values[column.index] = float(plan.starts[i] < plan.starts[j])
        values[self.T.index] = max(ends)
        values[self.G.index] = float(sum(p.strain[i] for i in human))
        values[self.n.index] = float(p.waits_for_robot(human))
        values[self.m.index] = float(p.waits_for_own(human))
        columns = np.array(list(values), dtype=np.int32)
        self.highs.setSolution(len(columns), columns, np.array(list(values.values())))


class _Incumbents:
    """The best plan HiGHS has found so far, kept as it finds them (from its solver thread)."""

    def __init__(self, milp: _Milp) -> None:
        self.milp = milp
        self.plan: Solution | None = None

    def take(self, event: Any) -> None:  # a highspy.cb.HighsCallbackEvent
        values = event.data_out.mip_solution
        self.plan = self.milp.plan_of(values, Status.FEASIBLE, None)


def _started(highs: highspy.Highs) -> tuple[threading.Thread, threading.Event]:
    """HiGHS solving in a thread of its own (it lets go of the interpreter meanwhile), and
    the event set when it is done. Not a daemon: a solve left running at the deadline stops
    at HiGHS's next interrupt check, and the interpreter waits for it before it exits."""
    done = threading.Event()

    def run() -> None:
        try:
            highs.run()
        finally:
            done.set()

    solve = threading.Thread(target=run, name="highs")
    solve.start()
    return solve, done


def solve_milp(
    problem: Problem, time_limit: float | Deadline, hint: Schedule | None = None
) -> Solution:
    """Solve the thesis's MILP with HiGHS, on one thread with a fixed seed; ``hint``, a
    plan of the same objects (the plan being replaced), is its first incumbent if it fits.

    HiGHS runs in a thread of its own and the call returns at the deadline whatever it is
    doing: some of its steps (presolve, the root node's cuts) check neither its time limit
    nor the interrupt callback for a few hundred ms on 40-object kits. The answer is then
    the best plan HiGHS had found, else that hint, else nothing; HiGHS stops at its next
    check. If the time is up before HiGHS can start, the answer is the hint, or nothing."""
    deadline = time_limit if isinstance(time_limit, Deadline) else Deadline.after(time_limit)
    start = repaired(problem, hint) if hint is not None else None
    fallback = Solution(status=Status.UNKNOWN)
    if start is not None:
        fallback = Solution(Status.FEASIBLE, start.human, start.starts)
    try:
        milp = _Milp(problem, deadline)
    except OutOfTime:
        return fallback
    if start is not None:
        milp.start_from(start)
    highs = milp.highs
    # The feasibility jump runs before the search and checks neither limit: on 40-object
    # kits it overran short time limits by up to a second (benchmarks/scheduler.py).
    highs.setOptionValue("mip_heuristic_run_feasibility_jump", False)
    highs.setOptionValue("time_limit", max(deadline.left() - SOLVER_MARGIN, 0.001))
    stop = Deadline(deadline.end - SOLVER_MARGIN)
    cancelled = threading.Event()

    def interrupt(event: Any) -> None:  # a highspy.cb.HighsCallbackEvent
        if stop.passed or cancelled.is_set():  # HiGHS checks its own limit too seldom
            event.interrupt()

    found = _Incumbents(milp)
    highs.cbSimplexInterrupt += interrupt
    highs.cbIpmInterrupt += interrupt
    highs.cbMipInterrupt += interrupt
    highs.cbMipImprovingSolution += found.take
    _, done = _started(highs)
    try:
        finished = done.wait(stop.left())
    except BaseException:  # Ctrl-C, say: HiGHS stops at its next check, not at the deadline
        cancelled.set()
        raise
    if not finished:  # in a step that checks no limit: answer now
        return found.plan or fallback
    model_status = highs.getModelStatus()
    info = highs.getInfo()
    has_solution = info.primal_solution_status == highspy.kSolutionStatusFeasible
    bound = _finite_or_none(info.mip_dual_bound)
    if model_status == highspy.HighsModelStatus.kOptimal:
        status = Status.OPTIMAL
    elif model_status == highspy.HighsModelStatus.kInfeasible:
        return Solution(status=Status.INFEASIBLE)
    elif has_solution:
        status = Status.FEASIBLE
    else:
        return Solution(status=Status.UNKNOWN, bound=bound)
    return milp.plan_of(highs.getSolution().col_value, status, bound)


def _finite_or_none(value: float) -> float | None:
    return value if abs(value) < highspy.kHighsInf else None
