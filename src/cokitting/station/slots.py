"""The rack's slots, and how long a pick takes from where an object sits.

A station may list its rack's slots (``rack.slots``): where a box can sit (rack, x, shelf
height), the box sizes that fit there and whether the robot reaches it. Each object then
names its slot and keeps what it is (weight, size, whether the robot's gripper holds it);
its x and height are its slot's, and its pick durations a function of where it sits
(`PickTimes`, one per agent, ``rack.pick_times``):

    D = base + per_metre * d + per_cm_low * max(0, low - h) + per_cm_high * max(0, h - high)
             + per_kg * max(0, w - light_kg)

with ``d`` the distance along the rack from the agent's end (the worker's is the box end,
x = 0; the robot's is its home, x = ``rack.length``), ``h`` the shelf height in cm and ``w``
the weight in kg: walking or reaching along the rack, bending below a comfortable band of
heights or stretching above it, and heavy boxes. An object whose durations the file gives
had them measured where it sits: moved to another slot, its durations change by the
difference of the function between the two slots, so what the function does not explain
(a box that is awkward to hold) stays with the object. Durations are rounded to the
millisecond. A station without slots keeps each object's fixed x, height and durations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Annotated, Any, Self

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from cokitting.bounds import (
    MAX_HEIGHT_CM,
    MAX_LOAD_KG,
    MAX_PICK_SECONDS,
    MAX_RACK_METRES,
    MAX_RACK_OBJECTS,
    Flag,
    Kilograms,
    Number,
    PickSeconds,
)

_FROZEN = ConfigDict(frozen=True, extra="forbid")
#: The longest slot id, rack name or box size.
_MAX_NAME = 64
#: Durations are kept to the millisecond.
_DIGITS = 3


class PickTimes(BaseModel):
    """One agent's pick duration as a function of where the object sits (module docstring).
    Each term alone stays within an hour over the whole rack, every height and load
    (`cokitting.bounds`); a pick their sum makes longer is refused at the object."""

    model_config = _FROZEN

    base: PickSeconds  # s: at the agent's end of the rack, in the comfortable band
    per_metre: Number = Field(ge=0, le=MAX_PICK_SECONDS / MAX_RACK_METRES)  # s/m from the end
    low: Number = Field(gt=0, le=MAX_HEIGHT_CM)  # cm: below this height, bending
    high: Number = Field(gt=0, le=MAX_HEIGHT_CM)  # cm: above this height, stretching
    per_cm_low: Number = Field(ge=0, le=MAX_PICK_SECONDS / MAX_HEIGHT_CM)  # s/cm below ``low``
    per_cm_high: Number = Field(ge=0, le=MAX_PICK_SECONDS / MAX_HEIGHT_CM)  # s/cm above ``high``
    per_kg: Number = Field(default=0.0, ge=0, le=MAX_PICK_SECONDS / MAX_LOAD_KG)  # s/kg above
    light_kg: Kilograms = 2.0  # ``light_kg``

    @model_validator(mode="after")
    def _band(self) -> Self:
        if self.low > self.high:
            raise ValueError(f"low ({self.low:g}) must not exceed high ({self.high:g})")
        return self

    def duration(self, distance: float, height: float, weight: float) -> float:
        """The pick's duration (s) ``distance`` m from the agent's end, at ``height`` cm."""
        return (
            self.base
            + self.per_metre * distance
            + self.per_cm_low * max(0.0, self.low - height)
            + self.per_cm_high * max(0.0, height - self.high)
            + self.per_kg * max(0.0, weight - self.light_kg)
        )


class SlotTimes(BaseModel):
    """The worker's and the robot's `PickTimes`; the defaults are illustrative, set near the
    bundled station's durations (a 180 cm worker, the thesis's slow Comau robot)."""

    model_config = _FROZEN

    human: PickTimes = PickTimes(
        base=3.2, per_metre=1.5, low=60, high=105, per_cm_low=0.05, per_cm_high=0.05, per_kg=0.3
    )
    robot: PickTimes = PickTimes(
        base=6.0, per_metre=3.0, low=60, high=110, per_cm_low=0.05, per_cm_high=0.03, per_kg=0.15
    )

    def human_duration(self, slot: Slot, weight: float) -> float:
        return self.human.duration(slot.x, slot.height, weight)

    def robot_duration(self, slot: Slot, weight: float, length: float) -> float:
        return self.robot.duration(length - slot.x, slot.height, weight)


class Slot(BaseModel):
    """A place on the rack for one box."""

    model_config = _FROZEN

    id: str = Field(min_length=1, max_length=_MAX_NAME)
    rack: str = Field(default="", max_length=_MAX_NAME)  # which rack of the station (drawn)
    x: Number = Field(ge=0, le=MAX_RACK_METRES)  # m from the box end
    height: Number = Field(gt=0, le=MAX_HEIGHT_CM)  # cm, the shelf
    sizes: tuple[Annotated[str, Field(max_length=_MAX_NAME)], ...] = Field(  # the box sizes
        min_length=1, max_length=MAX_RACK_OBJECTS
    )
    robot_reach: Flag = True  # whether the robot reaches it
    note: str = ""

    def fits(self, size: str) -> bool:
        return size in self.sizes


class _SlottedRack(BaseModel):
    """The parts of ``rack`` that placing objects needs, read before the station is."""

    model_config = ConfigDict(frozen=True, extra="ignore")

    length: Number = Field(gt=0, le=MAX_RACK_METRES)
    slots: tuple[Slot, ...]
    pick_times: SlotTimes = SlotTimes()


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if math.isfinite(value) else None


def place_objects(data: Any) -> Any:
    """The station data with each object that names a known slot given that slot's x and
    height and its durations there (unless the file gives them); the rest as it was, for
    the station's validation to report."""
    if not isinstance(data, dict) or not isinstance(data.get("objects"), list):
        return data
    rack_data = data.get("rack")
    if not isinstance(rack_data, dict) or not rack_data.get("slots"):
        return data
    try:
        rack = _SlottedRack.model_validate(rack_data)
    except ValidationError:
        return data
    slots = {s.id: s for s in rack.slots}
    placed = []
    for item in data["objects"]:
        named = item.get("slot") if isinstance(item, dict) else None
        slot = slots.get(named) if isinstance(named, str) else None
        placed.append(item if slot is None else _placed(item, slot, rack))
    return {**data, "objects": placed}


def _placed(item: dict[str, Any], slot: Slot, rack: _SlottedRack) -> dict[str, Any]:
    placed = {"x": slot.x, "height": slot.height, **item}
    weight = _number(item.get("weight"))
    if weight is None:
        return placed
    if "human_duration" not in item:
        placed["human_duration"] = _rounded(rack.pick_times.human_duration(slot, weight))
    can_grip = item.get("robot_can_pick", True) is True
    if can_grip and slot.robot_reach and "robot_duration" not in item:
        placed["robot_duration"] = _rounded(
            rack.pick_times.robot_duration(slot, weight, rack.length)
        )
    return placed


def _rounded(seconds: float) -> float:
    return round(seconds, _DIGITS)


def moved_durations(
    *,
    weight: float,
    human_duration: float,
    robot_duration: float | None,
    robot_can_pick: bool,
    source: Slot,
    target: Slot,
    times: SlotTimes,
    length: float,
) -> tuple[float, float | None]:
    """An object's durations at ``target`` from those at ``source``: changed by the
    difference of the function between the two (the function alone for a robot pick that
    had no duration, out of the robot's reach); None for the robot where it cannot pick."""
    human = human_duration + times.human_duration(target, weight)
    human -= times.human_duration(source, weight)
    if not (robot_can_pick and target.robot_reach):
        return _rounded(human), None
    robot = times.robot_duration(target, weight, length)
    if robot_duration is not None:
        robot += robot_duration - times.robot_duration(source, weight, length)
    return _rounded(human), _rounded(robot)


def slot_problems(
    slots: tuple[Slot, ...], objects: Mapping[str, tuple[int, str | None, str]], length: float
) -> list[str]:
    """What is wrong with the slots and where the objects sit (``objects``: id -> (index,
    slot, size)): unknown or shared slots, sizes that fit no slot or not the object's own,
    slots no object fits, slots beyond the rack."""
    problems = []
    by_id: dict[str, Slot] = {}
    sizes = {size for _, _, size in objects.values()}
    for k, slot in enumerate(slots):
        where = f"rack.slots[{k}] (id {slot.id!r})"
        if slot.id in by_id:
            problems.append(f"{where}: duplicate id")
        by_id[slot.id] = slot
        if slot.x > length:
            problems.append(f"{where}.x: {slot.x:g} is beyond the rack's length {length:g}")
        if not sizes & set(slot.sizes):
            problems.append(f"{where}: no object fits it (it holds {', '.join(slot.sizes)})")
    taken: dict[str, str] = {}
    for object_id, (k, slot_id, size) in objects.items():
        where = f"objects[{k}] (id {object_id!r})"
        if slot_id is None:
            problems.append(f"{where}.slot: the rack has slots, so each object names its own")
            continue
        found = by_id.get(slot_id)
        if found is None:
            problems.append(f"{where}.slot: no slot {slot_id!r} on the rack")
            continue
        slot = found
        if slot_id in taken:
            problems.append(f"{where}.slot: {slot_id!r} already holds object {taken[slot_id]!r}")
        taken[slot_id] = object_id
        if not any(s.fits(size) for s in slots):
            problems.append(f"{where}.size: {size!r} fits no slot of the rack")
        elif not slot.fits(size):
            problems.append(
                f"{where}.slot: {slot_id!r} holds {', '.join(slot.sizes)}, not {size!r}"
            )
    return problems
