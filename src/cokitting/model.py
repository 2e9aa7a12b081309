"""Domain types of the scheduler: kit objects, the scheduling instance and its schedule.

Inputs are validated once, here, into frozen objects; everything downstream trusts them.
The JSON names are the exchange format of docs/scheduling.md, which users script
against: keep them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from enum import StrEnum
from typing import Annotated, Any, Self

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    ValidationError,
    field_serializer,
    model_serializer,
    model_validator,
)

from cokitting.bounds import (
    MAX_KIT_OBJECTS,
    MAX_STRAIN,
    Flag,
    Fraction,
    Number,
    PickSeconds,
    PlanSeconds,
    Position,
    RemainingSeconds,
    Strain,
    WaitSeconds,
)
from cokitting.documents import DecodeError, decode_json


class Agent(StrEnum):
    HUMAN = "human"
    ROBOT = "robot"


class Status(StrEnum):
    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    UNKNOWN = "unknown"


#: The most problems a message lists (a file of a thousand bad objects is not read out).
MAX_LISTED_PROBLEMS = 10


class InputError(ValueError):
    """Data that does not validate; the message names the fields that are wrong (the first
    `MAX_LISTED_PROBLEMS`; ``problems`` has them all)."""

    def __init__(self, problems: Sequence[str], source: str | None = None) -> None:
        self.problems = tuple(problems)
        self.source = source
        where = f"{source}: " if source else ""
        listed = list(self.problems[:MAX_LISTED_PROBLEMS])
        if len(self.problems) > MAX_LISTED_PROBLEMS:
            listed.append(f"and {len(self.problems) - MAX_LISTED_PROBLEMS} more")
        super().__init__(where + "; ".join(listed))


class InstanceError(InputError):
    """An instance that cannot be scheduled; the message names every field that is wrong."""


class ScheduleError(InputError):
    """A schedule that cannot be read; the message names every field that is wrong."""


_FROZEN = ConfigDict(frozen=True, extra="forbid")


def _compact_number(value: float) -> float | int:
    """Write integral numbers as integers (a REBA strain of 6, not 6.0)."""
    return int(value) if float(value).is_integer() else value


def _id_as_text(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError("id must be a string or an integer")
    return str(value) if isinstance(value, int) else value


#: An object's id: text, and an integer is taken as its text.
ObjectId = Annotated[str, BeforeValidator(_id_as_text), Field(min_length=1)]


def _without_unset_rules(data: dict[str, Any]) -> dict[str, Any]:
    """Leave the optional rules out of the JSON when they say nothing (no order, no pin)."""
    for name in ("before", "human_task_before", "robot_task_before"):
        if name in data and not data[name]:
            del data[name]
    if "agent" in data and data["agent"] is None:
        del data["agent"]
    return data


class KitObject(BaseModel):
    """One object of a kit, as the scheduler sees it.

    ``before`` is the packing order: this object's pick ends before the picks of those
    objects start, whoever makes them. ``agent`` pins the object to one agent (the worker's
    say); the robot only where it can pick.
    """

    model_config = _FROZEN

    id: ObjectId
    x: Position
    human_duration: PickSeconds
    robot_duration: PickSeconds | None = None
    strain: Strain
    robot_can_pick: Flag = True
    before: tuple[ObjectId, ...] = Field(default=(), max_length=MAX_KIT_OBJECTS)
    agent: Agent | None = None

    @model_validator(mode="after")
    def _robot_duration_when_pickable(self) -> Self:
        if self.robot_can_pick and self.robot_duration is None:
            raise ValueError("robot_duration is required when robot_can_pick is true")
        if self.agent == Agent.ROBOT and not self.robot_can_pick:
            raise ValueError("agent: pinned to the robot, which cannot pick it")
        return self

    @field_serializer("strain")
    def _strain_compact(self, value: float) -> float | int:
        return _compact_number(value)

    @model_serializer(mode="wrap")
    def _compact(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        return _without_unset_rules(handler(self))


class Instance(BaseModel):
    """One scheduling problem: the objects still to pick and the state of the cell.

    ``first`` is the thesis's ``F``: a first schedule starts with the human's box change; a
    re-schedule starts from the agents' current positions and remaining pick times.
    ``human_task_before`` and ``robot_task_before`` carry the packing order of a re-schedule
    whose predecessor is the pick under way: those picks start after its remaining time.
    """

    model_config = _FROZEN

    objects: tuple[KitObject, ...] = Field(min_length=1, max_length=MAX_KIT_OBJECTS)
    alpha: Fraction
    box_change_time: WaitSeconds
    first: Flag = True
    human_remaining: RemainingSeconds | None = None
    robot_remaining: RemainingSeconds | None = None
    human_x: Position | None = None
    robot_x: Position | None = None
    human_task_before: tuple[ObjectId, ...] = Field(default=(), max_length=MAX_KIT_OBJECTS)
    robot_task_before: tuple[ObjectId, ...] = Field(default=(), max_length=MAX_KIT_OBJECTS)

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        seen: set[str] = set()
        for obj in self.objects:
            if obj.id in seen:
                raise ValueError(f"objects: duplicate id {obj.id!r}")
            seen.add(obj.id)
        if not self.first:
            missing = [
                name
                for name in ("human_remaining", "robot_remaining", "human_x", "robot_x")
                if getattr(self, name) is None
            ]
            if missing:
                raise ValueError(f"{', '.join(missing)} required when first is false")
        problems = _order_problems(self)
        if problems:
            raise ValueError("; ".join(problems))
        return self

    @model_serializer(mode="wrap")
    def _compact(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        return _without_unset_rules(handler(self))

    @property
    def t_rem_h(self) -> float:
        """The human's remaining time of the pick under way (0 for a first schedule)."""
        return 0.0 if self.first or self.human_remaining is None else self.human_remaining

    @property
    def t_rem_r(self) -> float:
        """The robot's remaining time of the pick under way (0 for a first schedule)."""
        return 0.0 if self.first or self.robot_remaining is None else self.robot_remaining

    def object(self, object_id: str) -> KitObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(object_id)

    def to_json(self) -> str:
        return self.model_dump_json(exclude_none=True)


def _order_problems(instance: Instance) -> list[str]:
    """Unknown ids in the packing order, a task's order on a first schedule, and cycles."""
    ids = {o.id for o in instance.objects}
    problems = [
        f"objects[{k}] (id {o.id!r}).before: unknown object id {other!r}"
        for k, o in enumerate(instance.objects)
        for other in o.before
        if other not in ids
    ]
    for name in ("human_task_before", "robot_task_before"):
        listed: tuple[str, ...] = getattr(instance, name)
        if listed and instance.first:
            problems.append(f"{name}: only a re-schedule (first false) has a task under way")
        problems += [f"{name}: unknown object id {other!r}" for other in listed if other not in ids]
    if problems:
        return problems
    cycle = order_cycle({o.id: o.before for o in instance.objects})
    if cycle:
        return [f"objects: the packing order has a cycle: {' before '.join(map(repr, cycle))}"]
    return []


def order_cycle(before: Mapping[str, Sequence[str]]) -> list[str]:
    """A cycle of the order ``before`` (id -> the ids it comes before), as ids from one back
    to itself; empty when there is none. Ids that are not keys are ignored."""
    state: dict[str, int] = {}  # 1 on the path being explored, 2 done
    for root in before:
        if root in state:
            continue
        path: list[str] = [root]
        todo: list[list[str]] = [[s for s in before[root] if s in before]]
        state[root] = 1
        while todo:
            if not todo[-1]:
                todo.pop()
                state[path.pop()] = 2
                continue
            node = todo[-1].pop()
            if state.get(node) == 1:
                return [*path[path.index(node) :], node]
            if node not in state:
                state[node] = 1
                path.append(node)
                todo.append([s for s in before[node] if s in before])
    return []


def restricted_order(
    before: Mapping[str, Sequence[str]], kept: Sequence[str]
) -> dict[str, tuple[str, ...]]:
    """The order ``before`` among the ``kept`` ids only: ``a`` comes before ``b`` when a chain
    of the full order leads from ``a`` to ``b`` through ids that are not kept.

    A station's order applied to one kit, or a kit's order to the objects not yet picked.
    """
    rank = {object_id: k for k, object_id in enumerate(kept)}
    result: dict[str, tuple[str, ...]] = {}
    for start in kept:
        found: list[str] = []
        seen = {start}
        stack = list(before.get(start, ()))
        while stack:
            node = stack.pop()
            if node in seen:
                continue
            seen.add(node)
            if node in rank:
                found.append(node)
            else:
                stack.extend(before.get(node, ()))
        result[start] = tuple(sorted(found, key=rank.__getitem__))
    return result


def remaining_objects(objects: Sequence[KitObject], kept: Sequence[str]) -> tuple[KitObject, ...]:
    """The ``kept`` objects of a kit, with the packing order restricted to them."""
    by_id = {o.id: o for o in objects}
    order = restricted_order({o.id: o.before for o in objects}, kept)
    return tuple(
        by_id[i]
        if by_id[i].before == order[i]
        else by_id[i].model_copy(update={"before": order[i]})
        for i in kept
    )


class Pick(BaseModel):
    """One planned pick; times are seconds from the moment of planning."""

    model_config = _FROZEN

    object: str
    agent: Agent
    start: PlanSeconds
    end: PlanSeconds


class Schedule(BaseModel):
    """A solver's answer to an instance.

    ``bound`` is the best lower bound on the objective that the solver proved; it equals
    ``objective`` when the status is optimal.
    """

    model_config = _FROZEN

    status: Status
    objective: Number | None
    makespan: PlanSeconds | None
    strain: Number | None = Field(ge=0, le=MAX_KIT_OBJECTS * MAX_STRAIN)
    t_max: PlanSeconds
    s_max: Number = Field(ge=0, le=MAX_KIT_OBJECTS * MAX_STRAIN)
    solver: str
    solve_seconds: Number = Field(ge=0)
    bound: Number | None = None
    picks: tuple[Pick, ...] = ()

    @property
    def solved(self) -> bool:
        return self.status in (Status.OPTIMAL, Status.FEASIBLE)

    def picks_of(self, agent: Agent) -> tuple[Pick, ...]:
        """The agent's picks in the order it makes them."""
        return tuple(sorted((p for p in self.picks if p.agent == agent), key=lambda p: p.start))

    def pick(self, object_id: str) -> Pick:
        for pick in self.picks:
            if pick.object == object_id:
                return pick
        raise KeyError(object_id)

    @field_serializer("strain", "s_max")
    def _strain_compact(self, value: float | None) -> float | int | None:
        return None if value is None else _compact_number(value)

    def to_json(self) -> str:
        return self.model_dump_json()


def _describe_location(loc: tuple[int | str, ...], data: Any) -> str:
    """Turn a pydantic location into ``objects[2] (id '12').human_duration``."""
    parts: list[str] = []
    node = data
    for key in loc:
        if isinstance(key, int):
            label = f"[{key}]"
            item = node[key] if isinstance(node, Sequence) and key < len(node) else None
            if isinstance(item, Mapping) and "id" in item:
                label += f" (id {str(item['id'])!r})"
            parts.append(label)
            node = item
        else:
            printable = key and key.isprintable() and key.strip() == key
            name = key if printable else repr(key)  # a key of newlines stays on one line
            parts.append(("." if parts else "") + name)
            node = node.get(key) if isinstance(node, Mapping) else None
    return "".join(parts)


def validation_problems(error: ValidationError, data: Any) -> list[str]:
    """Readable lines, one per problem, naming the field and, where there is one, the object."""
    return [problem for _, problem in located_problems(error, data)]


def located_problems(error: ValidationError, data: Any) -> list[tuple[tuple[int | str, ...], str]]:
    """`validation_problems`, each with the location in ``data`` it is about."""
    problems = []
    errors = error.errors()
    for item in errors:
        loc = tuple(k for k in item["loc"] if k not in ("function-after", "function-before"))
        if item["type"] == "too_short" and _has_inner_error(errors, item["loc"]):
            continue  # a list left short by its own bad items: the items say what is wrong
        message = item["msg"].removeprefix("Value error, ")
        if item["type"] == "extra_forbidden":
            message = "unknown field"
        where = _describe_location(loc, data)
        problems.append((loc, f"{where}: {message}" if where else message))
    return problems


def _has_inner_error(errors: Sequence[Any], loc: tuple[int | str, ...]) -> bool:
    return any(len(e["loc"]) > len(loc) and e["loc"][: len(loc)] == loc for e in errors)


def parse_instance(data: Any, source: str | None = None) -> Instance:
    """Validate raw data (a mapping, or JSON text) into an `Instance`, or raise `InstanceError`."""
    if isinstance(data, str | bytes):
        try:
            data = decode_json(data)
        except DecodeError as exc:
            raise InstanceError([str(exc)], source) from None
    if not isinstance(data, Mapping):
        raise InstanceError(["an instance must be a JSON object"], source)
    try:
        return Instance.model_validate(data)
    except ValidationError as exc:
        raise InstanceError(validation_problems(exc, data), source) from None


def parse_schedule(data: Any, source: str | None = None) -> Schedule:
    """Validate raw data (a mapping, or JSON text) into a `Schedule`, or raise `ScheduleError`."""
    if isinstance(data, str | bytes):
        try:
            data = decode_json(data)
        except DecodeError as exc:
            raise ScheduleError([str(exc)], source) from None
    if not isinstance(data, Mapping):
        raise ScheduleError(["a schedule must be a JSON object"], source)
    try:
        return Schedule.model_validate(data)
    except ValidationError as exc:
        raise ScheduleError(validation_problems(exc, data), source) from None
