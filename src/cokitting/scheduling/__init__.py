"""Scheduling: build the problem of section 4.3 once, solve it with a backend, check the answer."""

from __future__ import annotations

import time
from collections.abc import Callable
from enum import StrEnum

from cokitting.model import Instance, Schedule
from cokitting.scheduling.baseline import human_only
from cokitting.scheduling.deadline import Deadline
from cokitting.scheduling.problem import Problem, build_problem
from cokitting.scheduling.solution import Solution, to_schedule
from cokitting.scheduling.validate import Check, check


class SolverName(StrEnum):
    """The backends: CP-SAT (the default), and the thesis's MILP on HiGHS."""

    CPSAT = "cpsat"
    MILP = "milp"


Backend = Callable[[Problem, Deadline, Schedule | None], Solution]

#: The backends' names, the default first.
BACKENDS = tuple(SolverName)
DEFAULT_TIME_LIMIT = 10.0


def backend(solver: SolverName | str) -> Backend:
    """The backend named ``solver``, imported when it is first asked for: OR-Tools (and the
    pandas it imports) or HiGHS cost a second of start-up that a command which does not
    solve, such as ``cokit cell --help``, should not pay."""
    try:
        name = SolverName(solver)
    except ValueError:
        raise ValueError(
            f"unknown solver {solver!r}; choose one of {', '.join(BACKENDS)}"
        ) from None
    if name == SolverName.MILP:
        from cokitting.scheduling.milp import solve_milp  # noqa: PLC0415 (HiGHS on demand)

        return solve_milp
    from cokitting.scheduling.cpsat import solve_cpsat  # noqa: PLC0415 (OR-Tools on demand)

    return solve_cpsat


def solve(
    instance: Instance,
    solver: SolverName | str = SolverName.CPSAT,
    time_limit: float = DEFAULT_TIME_LIMIT,
    hint: Schedule | None = None,
) -> Schedule:
    """Schedule ``instance`` with the named backend; ``hint`` is a plan to start the search from.

    The call returns within ``time_limit`` plus a small overhead (benchmarks/scheduler.py):
    building the problem and the model, the first plans and every solver call count
    against it. ``solve_seconds`` covers the whole call.
    """
    run = backend(solver)
    if not time_limit > 0:
        raise ValueError(f"time_limit must be positive, got {time_limit}")
    started = time.perf_counter()
    deadline = Deadline(started + time_limit)
    problem = build_problem(instance)
    solution = run(problem, deadline, hint)
    schedule = to_schedule(problem, solution, SolverName(solver).value, 0.0)
    return schedule.model_copy(update={"solve_seconds": time.perf_counter() - started})


def human_only_plan(instance: Instance) -> Schedule:
    """The plan in which the human picks everything (but what the worker pinned to the
    robot): the baseline of chapter 5."""
    return human_only(build_problem(instance))


__all__ = [
    "BACKENDS",
    "DEFAULT_TIME_LIMIT",
    "Check",
    "Deadline",
    "Problem",
    "SolverName",
    "backend",
    "build_problem",
    "check",
    "human_only_plan",
    "solve",
]
