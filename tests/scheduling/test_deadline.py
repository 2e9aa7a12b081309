"""A deadline that has passed still gets an honest answer from every backend."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import threading
import time

import highspy
import pytest

from cokitting.model import Status
from cokitting.scheduling import build_problem, check, milp, solve
from cokitting.scheduling.cpsat import solve_cpsat
from cokitting.scheduling.deadline import Deadline, OutOfTime
from cokitting.scheduling.generate import Family, family_instance
from cokitting.scheduling.milp import solve_milp
from cokitting.scheduling.solution import to_schedule


def passed() -> Deadline:
    return Deadline(time.perf_counter() - 1.0)


def test_a_deadline_tells_the_time_left() -> None:
    deadline = Deadline.after(60)
    assert 0 < deadline.left() <= 60 and not deadline.passed
    assert deadline.sooner(1).left() <= 1
    assert deadline.share(0.5).left() <= 30
    with pytest.raises(OutOfTime):
        passed().check()
    assert passed().left() == 0


@pytest.mark.parametrize("family", [Family.THESIS, Family.PACKING, Family.PINNED])
def test_cpsat_out_of_time_answers_with_its_first_plan(family: Family) -> None:
    instance = family_instance(family, random.Random(4), 25)
    problem = build_problem(instance)
    schedule = to_schedule(problem, solve_cpsat(problem, passed()))
    assert schedule.status == Status.FEASIBLE
    assert check(instance, schedule).ok


def test_milp_out_of_time_answers_with_the_plan_it_was_given_or_nothing() -> None:
    instance = family_instance(Family.THESIS, random.Random(5), 12)
    problem = build_problem(instance)
    assert solve_milp(problem, passed()).status == Status.UNKNOWN
    hint = solve(instance, time_limit=5)
    answer = to_schedule(problem, solve_milp(problem, passed(), hint))
    assert answer.status == Status.FEASIBLE and check(instance, answer).ok
    assert answer.objective == pytest.approx(hint.objective)


def test_milp_answers_at_the_deadline_while_highs_is_still_busy(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """When HiGHS is in a step that checks no limit at the deadline, the call answers with
    the best plan known (HiGHS's incumbent, else the hint) and HiGHS ends on its own."""
    instance = family_instance(Family.PACKING, random.Random(6), 8)
    problem = build_problem(instance)
    hint = solve(instance, time_limit=5)
    started = milp._started
    solves: list[threading.Thread] = []

    def busy(highs: highspy.Highs) -> tuple[threading.Thread, threading.Event]:
        solve, _ = started(highs)
        solves.append(solve)
        return solve, threading.Event()  # never set: HiGHS looks busy at the deadline

    monkeypatch.setattr(milp, "_started", busy)
    answer = to_schedule(problem, solve_milp(problem, Deadline.after(0.5), hint))
    assert answer.status == Status.FEASIBLE and check(instance, answer).ok
    assert answer.objective is not None and hint.objective is not None
    assert answer.objective <= hint.objective + 1e-9
    [solve_thread] = solves
    assert not solve_thread.daemon  # the interpreter waits for it before it exits
    solve_thread.join(30)
    assert not solve_thread.is_alive()


@pytest.mark.slow
def test_ctrl_c_stops_highs_long_before_its_deadline() -> None:
    """An interrupted `milp` solve tells HiGHS to stop at its next check: the process then
    ends, though the solve's limit is far off (the interpreter waits for HiGHS's thread)."""
    script = (
        "import random, sys\n"
        "from cokitting.scheduling import build_problem\n"
        "from cokitting.scheduling.generate import Family, family_instance\n"
        "from cokitting.scheduling.milp import solve_milp\n"
        "problem = build_problem(family_instance(Family.MIXED, random.Random(1), 40))\n"
        "print('solving', flush=True)\n"
        "try:\n"
        "    solve_milp(problem, 600.0)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(130)\n"
        "print('solved', flush=True)\n"
    )
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert process.stdout is not None
    assert process.stdout.readline().strip() == "solving"
    time.sleep(3.0)  # the model built (some 0.2 s), HiGHS under way
    process.send_signal(signal.SIGINT)
    try:
        code = process.wait(timeout=120)
    finally:
        process.kill()
    assert code == 130 and process.stdout.read().strip() == "interrupted"
