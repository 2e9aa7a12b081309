"""The bundled examples schedule, validate and agree across backends."""

from __future__ import annotations

from cokitting import Status, check, human_only_plan, solve
from cokitting.examples import EXAMPLES, example_text
from cokitting.model import parse_instance

#: Long enough for the MILP to prove the examples optimal on a loaded machine.
PROOF_LIMIT = 240.0


def test_examples_solve_to_a_valid_optimum(solver: str) -> None:
    for name in EXAMPLES:
        instance = parse_instance(example_text(name))
        schedule = solve(instance, solver=solver, time_limit=PROOF_LIMIT)
        assert schedule.status == Status.OPTIMAL
        assert check(instance, schedule).ok
        assert schedule.objective is not None
        baseline = human_only_plan(instance)
        assert baseline.objective is not None
        assert schedule.objective <= baseline.objective + 1e-9
