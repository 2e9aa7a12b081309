"""An independent check of a schedule against every constraint of section 4.3.

It is written from the thesis's definitions directly on the `Instance`, sharing no code
with the problem builder or the backends, so that a mistake there shows up here.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from cokitting.model import Agent, Instance, KitObject, Pick, Schedule, Status

#: Slack allowed on times (seconds) and on the reported figures.
TIME_TOLERANCE = 1e-5
FIGURE_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Check:
    """The verdict on one schedule: the violations found and the figures recomputed."""

    violations: tuple[str, ...]
    makespan: float | None = None
    strain: float | None = None
    objective: float | None = None
    t_max: float = 0.0
    s_max: float = 0.0
    notes: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return not self.violations

    def to_json(self) -> str:
        """The verdict as ``cokit validate --json`` prints it."""
        return json.dumps(
            {
                "valid": self.ok,
                "violations": list(self.violations),
                "makespan": _finite_or_none(self.makespan),
                "strain": _finite_or_none(self.strain),
                "objective": _finite_or_none(self.objective),
            },
            allow_nan=False,
        )


def _finite_or_none(value: float | None) -> float | None:
    """A figure for standard JSON, which has no NaN or Infinity."""
    return value if value is not None and math.isfinite(value) else None


def _overlap(a: Pick, b: Pick) -> bool:
    return a.start < b.end - TIME_TOLERANCE and b.start < a.end - TIME_TOLERANCE


def check(instance: Instance, schedule: Schedule) -> Check:
    """Check ``schedule`` against ``instance``; an empty ``violations`` means it is valid."""
    objects = {o.id: o for o in instance.objects}
    tb = instance.box_change_time
    rem_h = 0.0 if instance.first else instance.human_remaining or 0.0
    rem_r = 0.0 if instance.first else instance.robot_remaining or 0.0
    t_max = (
        sum(
            max(
                o.human_duration, o.robot_duration if o.robot_can_pick and o.robot_duration else 0.0
            )
            for o in instance.objects
        )
        + max(rem_h, rem_r)
        + (tb if instance.first else 0.0)
    )
    s_max = float(sum(o.strain for o in instance.objects))
    problems: list[str] = []

    if not math.isclose(schedule.t_max, t_max, rel_tol=1e-9, abs_tol=FIGURE_TOLERANCE):
        problems.append(f"t_max is {schedule.t_max}, expected {t_max}")
    if not math.isclose(schedule.s_max, s_max, abs_tol=FIGURE_TOLERANCE):
        problems.append(f"s_max is {schedule.s_max}, expected {s_max}")

    if schedule.status in (Status.INFEASIBLE, Status.UNKNOWN):
        if schedule.status == Status.INFEASIBLE:
            problems.append("status is infeasible, but the human-only plan is always feasible")
        if schedule.picks:
            problems.append(f"status is {schedule.status} but the schedule has picks")
        return Check(tuple(problems), t_max=t_max, s_max=s_max)

    picks = list(schedule.picks)
    seen: dict[str, Pick] = {}
    for p in picks:
        if p.object not in objects:
            problems.append(f"pick of unknown object {p.object!r}")
        elif p.object in seen:
            problems.append(f"object {p.object!r} is picked more than once")
        else:
            seen[p.object] = p
    for object_id in objects:
        if object_id not in seen:
            problems.append(f"object {object_id!r} is never picked")
    picks = list(seen.values())

    def obj(p: Pick) -> KitObject:
        return objects[p.object]

    for p in picks:
        o = obj(p)
        if o.agent is not None and p.agent != o.agent:
            problems.append(f"pin: {o.id!r} is pinned to the {o.agent}, but the {p.agent} picks it")
        if p.agent == Agent.ROBOT and not o.robot_can_pick:
            problems.append(f"constraint 1: the robot picks {o.id!r}, which it cannot pick")
            continue
        expected = o.human_duration if p.agent == Agent.HUMAN else o.robot_duration
        assert expected is not None
        if abs((p.end - p.start) - expected) > TIME_TOLERANCE:
            problems.append(
                f"pick of {o.id!r} by the {p.agent} lasts {p.end - p.start:g} s, not {expected:g} s"
            )
        if p.start < -TIME_TOLERANCE:
            problems.append(f"pick of {o.id!r} starts before the moment of planning")

    humans = [p for p in picks if p.agent == Agent.HUMAN]
    robots = [p for p in picks if p.agent == Agent.ROBOT]

    # Constraint 2: no crossing. Constraint 3: one pick at a time.
    for group, name in ((humans, "human"), (robots, "robot")):
        for a in group:
            for b in group:
                if a.object < b.object and _overlap(a, b):
                    problems.append(
                        f"constraint 3: the {name}'s picks of {a.object!r} and {b.object!r} overlap"
                    )
    for r in robots:
        for h in humans:
            if obj(r).x <= obj(h).x and _overlap(r, h):
                problems.append(
                    f"constraint 2: the robot at {r.object!r} (x={obj(r).x:g}) crosses "
                    f"the human at {h.object!r} (x={obj(h).x:g})"
                )

    # The packing order: a pick ends before the picks it comes before start, and a pick
    # that follows an agent's pick under way starts after its remaining time.
    for p in picks:
        for later in obj(p).before:
            q = seen.get(later)
            if q is not None and q.start < p.end - TIME_TOLERANCE:
                problems.append(
                    f"packing order: {later!r} starts at {q.start:g} s, before {p.object!r} "
                    f"ends at {p.end:g} s"
                )
    for agent, remaining, listed in (
        (Agent.HUMAN, rem_h, instance.human_task_before),
        (Agent.ROBOT, rem_r, instance.robot_task_before),
    ):
        for later in listed:
            q = seen.get(later)
            if q is not None and q.start < remaining - TIME_TOLERANCE:
                problems.append(
                    f"packing order: {later!r} starts at {q.start:g} s, before the {agent}'s "
                    f"pick under way ends at {remaining:g} s"
                )

    # Constraints 4-6: when each agent may start.
    def in_robot_area(o: KitObject) -> bool:
        assert instance.robot_x is not None
        return (o.x >= instance.robot_x or o.id in instance.robot_task_before) and rem_h <= rem_r

    for p in picks:
        o = obj(p)
        if instance.first:
            waits_for_box = p.agent == Agent.HUMAN or (o.robot_duration or 0.0) < tb
            earliest = tb if waits_for_box else 0.0
            rule = "constraint 4"
        elif p.agent == Agent.HUMAN:
            in_area = in_robot_area(o)
            earliest = rem_r if in_area else rem_h
            rule = "constraint 5" if in_area else "constraint 6"
        else:
            assert instance.human_x is not None
            in_human_area = (
                o.x <= instance.human_x or o.id in instance.human_task_before
            ) and rem_r <= rem_h
            earliest = rem_h if in_human_area else rem_r
            rule = "constraint 5" if in_human_area else "constraint 6"
        if p.start < earliest - TIME_TOLERANCE:
            problems.append(
                f"{rule}: the {p.agent} starts {o.id!r} at {p.start:g} s, before {earliest:g} s"
            )

    # Constraint 7: the human picks without idle time, but for the robot's picks that must
    # come before others (the packing order).
    if humans:
        in_order = {o.id for o in instance.objects if o.before}
        robot_leads = [p for p in robots if p.object in in_order]
        load = sum(obj(p).human_duration for p in humans)
        load += sum(obj(p).robot_duration or 0.0 for p in robot_leads)
        if instance.first:
            offset = tb
        else:
            waits = [in_robot_area(obj(p)) for p in humans]
            offset = rem_h * any(not w for w in waits) + rem_r * (any(waits) or bool(robot_leads))
        latest = load + offset
        last = max(p.end for p in humans)
        if last > latest + TIME_TOLERANCE:
            problems.append(
                f"constraint 7: the human's last pick ends at {last:g} s, after {latest:g} s"
            )

    # Constraint 8: the makespan; constraint 9: the strain; and the objective.
    makespan = max((p.end for p in picks), default=0.0)
    strain = float(sum(obj(p).strain for p in humans))
    if makespan > t_max + TIME_TOLERANCE:
        problems.append(f"constraint 8: makespan {makespan:g} s exceeds T_max {t_max:g} s")
    time_term = makespan / t_max if t_max > 0 else 0.0
    strain_term = strain / s_max if s_max > 0 else 0.0
    objective = instance.alpha * time_term + (1 - instance.alpha) * strain_term
    for name, reported, actual in (
        ("makespan", schedule.makespan, makespan),
        ("strain", schedule.strain, strain),
        ("objective", schedule.objective, objective),
    ):
        if reported is None or abs(reported - actual) > max(FIGURE_TOLERANCE, TIME_TOLERANCE):
            problems.append(f"reported {name} {reported} differs from the plan's {actual:g}")
    return Check(tuple(problems), makespan, strain, objective, t_max, s_max)
