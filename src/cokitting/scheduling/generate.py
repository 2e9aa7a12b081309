"""Random instances for property tests and benchmarks: the thesis's kind, and families of
other kinds a real cell meets (see `FAMILIES`). Every draw depends only on the generator
passed in, so a seed gives the same kits on every machine.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from cokitting.model import Agent, Instance, KitObject


class Family(StrEnum):
    """Kinds of kits, each unlike the thesis's in one way (``mixed``: in several)."""

    THESIS = "thesis"  # robot 1.2-2.2x slower than the worker, 0.1 s grid, strains 1-12
    FAST_ROBOT = "fast-robot"  # the robot faster than the worker on some objects
    FINE_GRID = "fine-grid"  # durations on a 0.01 s grid
    UNPICKABLE = "unpickable"  # most objects out of the robot's reach
    CLUSTERED = "clustered"  # objects on a few rack positions
    STRAINS = "strains"  # REBA strains 3-11 only
    MIXED = "mixed"  # fast robot on some objects, 0.01 s grid, strains 3-11
    PACKING = "packing"  # a packing order (`before`) among about a third of the objects
    PINNED = "pinned"  # about one object in six pinned to an agent


@dataclass(frozen=True)
class _Shape:
    """How one family draws its objects."""

    robot_ratio: tuple[float, float] = (1.2, 2.2)  # robot duration / human duration
    decimals: int = 1
    strains: tuple[int, int] = (1, 12)
    unpickable_share: float = 0.2
    clusters: int = 0  # 0: positions anywhere on the rack
    order_share: float = 0.0  # share of objects that come before another
    pin_share: float = 0.0


_SHAPES: dict[Family, _Shape] = {
    Family.THESIS: _Shape(),
    Family.FAST_ROBOT: _Shape(robot_ratio=(0.6, 2.0)),
    Family.FINE_GRID: _Shape(decimals=2),
    Family.UNPICKABLE: _Shape(unpickable_share=0.6),
    Family.CLUSTERED: _Shape(clusters=3),
    Family.STRAINS: _Shape(strains=(3, 11)),
    Family.MIXED: _Shape(robot_ratio=(0.6, 2.0), decimals=2, strains=(3, 11)),
    Family.PACKING: _Shape(order_share=0.35),
    Family.PINNED: _Shape(pin_share=0.15),
}

#: Every family, in a fixed order.
FAMILIES = tuple(Family)


def random_instance(
    rng: random.Random,
    n: int,
    *,
    first: bool | None = None,
    alpha: float | None = None,
    unpickable_share: float = 0.2,
) -> Instance:
    """A kit of ``n`` objects on a 1.6 m rack, durations on a 0.1 s grid, REBA strains 1-12."""
    return family_instance(
        Family.THESIS, rng, n, first=first, alpha=alpha, unpickable_share=unpickable_share
    )


def family_instance(
    family: Family | str,
    rng: random.Random,
    n: int,
    *,
    first: bool | None = None,
    alpha: float | None = None,
    unpickable_share: float | None = None,
) -> Instance:
    """A kit of ``n`` objects of ``family``: a first schedule or a re-plan (``first`` None:
    either, at random), alpha 0..1 in steps of 0.1 unless given."""
    shape = _SHAPES[Family(family)]
    share = shape.unpickable_share if unpickable_share is None else unpickable_share
    centres = [round(rng.uniform(0.0, 1.6), 2) for _ in range(shape.clusters)]
    objects: list[dict[str, Any]] = []
    for k in range(n):
        pickable = rng.random() >= share
        human = round(rng.uniform(3.0, 8.0), shape.decimals)
        if centres:
            x = round(min(1.6, max(0.0, rng.choice(centres) + rng.choice([0.0, 0.0, 0.05]))), 2)
        else:
            x = round(rng.uniform(0.0, 1.6), 2)
        robot = None
        if pickable:
            drawn = round(human * rng.uniform(*shape.robot_ratio), shape.decimals)
            robot = max(drawn, 10.0**-shape.decimals)
        objects.append(
            {
                "id": str(k + 1),
                "x": x,
                "human_duration": human,
                "robot_duration": robot,
                "strain": rng.randint(*shape.strains),
                "robot_can_pick": pickable,
            }
        )
    _add_rules(rng, objects, shape)
    if first is None:
        first = rng.random() < 0.5
    state: dict[str, Any] = {}
    if not first:
        state = {
            "human_remaining": rng.choice([0.0, 0.0, round(rng.uniform(0, 5), shape.decimals)]),
            "robot_remaining": rng.choice([0.0, round(rng.uniform(0, 10), shape.decimals)]),
            "human_x": round(rng.uniform(0.0, 1.6), 2),
            "robot_x": round(rng.uniform(0.0, 1.6), 2),
        }
        if shape.order_share and objects:  # the robot's pick under way comes before one
            if state["robot_remaining"] > 0 and rng.random() < 0.5:
                state["robot_task_before"] = (rng.choice(objects)["id"],)
            if state["human_remaining"] > 0 and rng.random() < 0.5:
                state["human_task_before"] = (rng.choice(objects)["id"],)
    return Instance(
        objects=tuple(KitObject(**o) for o in objects),
        alpha=rng.choice([round(a * 0.1, 1) for a in range(11)]) if alpha is None else alpha,
        box_change_time=round(rng.uniform(5.0, 12.0), 1),
        first=first,
        **state,
    )


def _add_rules(rng: random.Random, objects: list[dict[str, Any]], shape: _Shape) -> None:
    """A packing order (each chosen object before one or two later ones: no cycle) and pins."""
    if shape.order_share:
        for k, obj in enumerate(objects[:-1]):
            if rng.random() < shape.order_share:
                later = objects[k + 1 :]
                count = min(len(later), 2 if rng.random() < 0.3 else 1)
                obj["before"] = tuple(o["id"] for o in rng.sample(later, count))
    if shape.pin_share:
        for obj in objects:
            if rng.random() < shape.pin_share:
                agents = [Agent.HUMAN, Agent.ROBOT] if obj["robot_can_pick"] else [Agent.HUMAN]
                obj["agent"] = rng.choice(agents)
