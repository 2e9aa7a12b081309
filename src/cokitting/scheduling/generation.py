"""Plans of an assignment made in time order: for kits with a packing order.

The decoder (`cokitting.scheduling.heuristic`) takes the human's picks in an order fixed
beforehand, along the rack; a packing order serves it badly: the human reaches a pick
that must wait for one of the robot's, idles, and the picks after it slip. On good
assignments (CP-SAT's best in 5 s) of 42 kits with a packing order of 40 objects, its
plans were 6.4 % worse than the best plan of the same assignment on average, up to 21 %.

Here picks are placed one at a time, in time order (a schedule-generation scheme, as in
project scheduling): each step finds the pick that could start soonest, takes as
candidates the picks that could start within `ELIGIBLE` of it (of both agents, or of that
pick's agent only), and places the one with the most work still to follow it by the
packing order, its own pick included. A `Rule` says which candidates, and a random draw
weighs them by that work and by where they lie on the rack: the human working right of the
robot, or left of it, is what the crossing rule makes matter. The best of a hundred plans
was 1.2 % off the best plan of those assignments on average (31 of 42 within 2 %), and
1.8 % on 26 kits not looked at while it was made (the decoder 5.9 %), in about 0.1 s at 40
objects (benchmarks/scheduler.py shows what it buys in the solve).
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass

from cokitting.model import Status
from cokitting.scheduling.local_search import shifted
from cokitting.scheduling.placement import Placement
from cokitting.scheduling.problem import Problem
from cokitting.scheduling.solution import Solution, plan_objective

#: Candidates could start at most this many typical picks after the soonest one.
ELIGIBLE = 0.3
#: A random draw weighs a candidate by exp(priority / (this many typical picks)).
TEMPERATURE = 0.3
#: A random draw's rack weight is uniform in plus or minus this many typical picks per
#: rack length: positive puts the human's picks on the right first, the robot's on the left.
SPATIAL = 2.0
#: How many plans `sampled` makes at most, and the share of `planned`'s time they may take
#: (the rest polishes the best).
SAMPLES = 100
SAMPLING_SHARE = 0.6
#: From this many objects up to that many, plans made in time order are worth their cost.
#: Below, the exact search proves most kits in time and they only delay it (20-object
#: `packing` kits: 17 of 20 proven at 0.5 s instead of 19). Above, their cost, which grows
#: as n^2 (some 1 ms a plan at 40 objects, 80 ms at 300, where the decoder's four ways
#: take 1 and 27 ms), leaves a search too little time for other assignments.
FROM_OBJECTS = 30
MOST_OBJECTS = 100


@dataclass(frozen=True)
class Rule:
    """How one plan chooses its next pick: ``together``, the candidates are both agents'
    (else only the agent of the pick that could start soonest); ``spatial``, the rack
    weight, in typical picks per rack length; ``random``, drawn, else the best taken."""

    together: bool = True
    spatial: float = 0.0
    random: bool = False


#: The rules of the first plans: no draw.
GREEDY = (Rule(together=True), Rule(together=False))


def worth_making(problem: Problem) -> bool:
    """Whether to plan the kit's assignments in time order too: with a packing order, from
    `FROM_OBJECTS` to `MOST_OBJECTS`."""
    return bool(problem.precedence) and FROM_OBJECTS <= problem.n <= MOST_OBJECTS


def generated(
    problem: Problem,
    human: frozenset[int],
    rule: Rule,
    rng: random.Random | None = None,
    *,
    stop: float = math.inf,
) -> Solution | None:
    """The plan of the assignment (``human`` takes these, the robot the rest) that ``rule``
    makes, or None if it overruns T_max, makes the human wait longer than constraint 7
    allows or is not done by ``stop`` (a ``time.perf_counter`` time). ``rng`` is needed for
    a random rule."""
    after = problem.work_after
    durations = [
        problem.human_duration[i] if i in human else problem.robot_duration[i]
        for i in problem.objects
    ]
    typical = sum(durations) / max(problem.n, 1)
    span = (max(problem.x) - min(problem.x)) or 1.0
    weight = 0.0
    if rule.random:
        assert rng is not None, "a random rule needs a generator"
        weight = rng.uniform(-rule.spatial, rule.spatial) * typical / span
    priority = [
        after[i] + durations[i] + weight * (problem.x[i] if i in human else -problem.x[i])
        for i in problem.objects
    ]
    eligible, temperature = ELIGIBLE * typical, TEMPERATURE * typical
    placed = Placement(problem)
    waiting = [len(p) for p in problem.predecessors]
    ready = {i for i in problem.objects if not waiting[i]}
    while ready:
        if time.perf_counter() >= stop:
            return None
        starts = {
            i: placed.human_start_of(i) if i in human else placed.robot_start_of(i) for i in ready
        }
        soonest = min(ready, key=lambda i: (starts[i], i not in human, i))
        by_human = soonest in human
        latest = starts[soonest] + eligible
        candidates = sorted(
            i for i in ready if starts[i] <= latest and (rule.together or (i in human) == by_human)
        )
        if rule.random:
            assert rng is not None
            top = max(priority[i] for i in candidates)
            odds = [math.exp((priority[i] - top) / temperature) for i in candidates]
            chosen = rng.choices(candidates, odds)[0]
        else:
            chosen = max(candidates, key=lambda i: (priority[i], -starts[i]))
        if chosen in human:
            placed.human(chosen)
        else:
            placed.robot(chosen)
        ready.discard(chosen)
        for j in problem.successors[chosen]:
            waiting[j] -= 1
            if not waiting[j]:
                ready.add(j)
    finished = placed.finished(human)
    return None if finished is None else Solution(Status.FEASIBLE, human, finished[1])


def sampled(
    problem: Problem, human: frozenset[int], stop: float, samples: int = SAMPLES
) -> Solution | None:
    """The best plan of the assignment that the greedy rules and random draws make, by
    ``stop`` (a ``time.perf_counter`` time) or ``samples`` plans; seeded, so that the same
    number of plans gives the same answer."""
    rng = random.Random(0)
    best: Solution | None = None
    value = math.inf
    for k in range(samples):
        if time.perf_counter() >= stop:
            break
        rule = GREEDY[k] if k < len(GREEDY) else Rule(k % 2 == 0, SPATIAL, random=True)
        plan = generated(problem, human, rule, rng, stop=stop)
        if plan is not None and (v := plan_objective(problem, plan)) < value:
            best, value = plan, v
    return best


def planned(problem: Problem, human: frozenset[int], stop: float) -> Solution | None:
    """The best plan of the assignment made in time order (`sampled`, for
    `SAMPLING_SHARE` of the time to ``stop``), then `shifted` until ``stop``."""
    now = time.perf_counter()
    best = sampled(problem, human, now + SAMPLING_SHARE * (stop - now))
    return None if best is None else shifted(problem, best, stop)
