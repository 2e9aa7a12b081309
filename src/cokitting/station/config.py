"""The station configuration: the rack's objects, the worker, the kits and the simulation.

Validated once (pydantic, unknown fields refused) into frozen objects. From it come the
objects as the scheduler sees them (each with the strain the ergonomic function gives the
worker for it), the kit orders, the executor's settings and the simulated agents' spread.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Annotated, Any, Literal, Self

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    field_validator,
    model_serializer,
    model_validator,
)

from cokitting.bounds import (
    MAX_HEIGHT_CM,
    MAX_KIT_OBJECTS,
    MAX_KITS,
    MAX_RACK_METRES,
    MAX_RACK_OBJECTS,
    MAX_STATURE_CM,
    MIN_STATURE_CM,
    Flag,
    Fraction,
    Kilograms,
    Number,
    PickSeconds,
    Strain,
    TimeLimit,
    WaitSeconds,
    Whole,
)
from cokitting.ergonomics import ergonomic_function
from cokitting.execution import (
    Distribution,
    DurationModel,
    HumanRemaining,
    Kit,
    Mode,
    PlanDurations,
    Settings,
)
from cokitting.model import InputError, KitObject, ObjectId, order_cycle, remaining_objects
from cokitting.station.profiles import HumanProfile, RobotProfile
from cokitting.station.slots import Slot, SlotTimes, moved_durations, place_objects, slot_problems

#: ``strain(worker_height_cm, object_height_cm, load_kg)``: the REBA score of one pick.
StrainFunction = Callable[[float, float, float], float]

_FROZEN = ConfigDict(frozen=True, extra="forbid")
#: The ergonomic function's argument names, and the station fields they come from.
_STRAIN_ARGUMENTS = {"object_height_cm": "height", "load_kg": "weight"}
#: The stream of the seed that draws random kits (the agents use other streams).
_KIT_STREAM = 7


class StationError(InputError):
    """A station that cannot be used; the message names the fields that are wrong."""


class Duration(BaseModel):
    """How actual durations spread around the nominal ones."""

    model_config = _FROZEN

    distribution: Distribution = Distribution.LOGNORMAL
    cv: Number = Field(default=0.0, ge=0, le=3)

    def model(self) -> DurationModel:
        return DurationModel(self.distribution, self.cv)


class RackObject(BaseModel):
    """One object on the rack. Positions in metres, heights in cm, weights in kg, times in s.

    On a rack with slots the object names its ``slot``, which gives its x and height and,
    unless the file gives them, its durations; ``robot_can_pick`` then says whether the
    robot's gripper holds it, and the slot whether the robot reaches it (see `slots`).
    """

    model_config = _FROZEN

    id: ObjectId
    x: Number = Field(ge=0, le=MAX_RACK_METRES)
    height: Number = Field(gt=0, le=MAX_HEIGHT_CM)
    weight: Kilograms
    size: str = ""
    human_duration: PickSeconds
    robot_duration: PickSeconds | None = None
    robot_can_pick: Flag = True
    strain: Strain | None = None  # a measured score; else the function's
    slot: str | None = None  # where it sits, on a rack with slots
    before: tuple[ObjectId, ...] = Field(  # the packing order, in every kit that holds both
        default=(), max_length=MAX_RACK_OBJECTS
    )
    note: str = ""

    @model_validator(mode="after")
    def _robot_duration_when_pickable(self) -> Self:
        if self.robot_can_pick and self.robot_duration is None and self.slot is None:
            raise ValueError("robot_duration is required when robot_can_pick is true")
        return self

    @property
    def robot_picks(self) -> bool:
        """Whether the robot can pick it where it sits (its gripper holds it, it reaches it)."""
        return self.robot_can_pick and self.robot_duration is not None

    @model_serializer(mode="wrap")
    def _compact(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        data: dict[str, Any] = handler(self)
        if not data.get("before", True):
            del data["before"]  # no packing order: the file as it was
        if "slot" in data and data["slot"] is None:
            del data["slot"]  # a rack without slots: the file as it was
        return data


class Rack(BaseModel):
    """The rack: its length and, optionally, its slots and how pick times depend on them."""

    model_config = _FROZEN

    #: metres, from the box end (x = 0) to the robot's end
    length: Number = Field(gt=0, le=MAX_RACK_METRES)
    slots: tuple[Slot, ...] = ()
    pick_times: SlotTimes = SlotTimes()

    def slot(self, slot_id: str) -> Slot:
        return next(s for s in self.slots if s.id == slot_id)


class Worker(BaseModel):
    """The worker the strains are computed for, and whose recorded picks are theirs."""

    model_config = _FROZEN

    id: str = Field(default="worker", min_length=1, max_length=64, pattern=r"^\S(.*\S)?$")
    height: Number = Field(ge=MIN_STATURE_CM, le=MAX_STATURE_CM)  # cm
    hand: Literal["left", "right"] = "right"
    ergonomic_model: str = "thesis"  # a name of cokitting.ergonomics, or a function file
    durations: PlanDurations = PlanDurations.NOMINAL  # what the plans assume of the picks


class RandomKits(BaseModel):
    """Kits of ``min_objects``..``max_objects`` objects drawn from the rack (thesis 5.3)."""

    model_config = _FROZEN

    count: Whole = Field(default=20, ge=1, le=MAX_KITS)
    min_objects: Whole = Field(default=6, ge=1, le=MAX_KIT_OBJECTS)
    max_objects: Whole = Field(default=9, ge=1, le=MAX_KIT_OBJECTS)

    @model_validator(mode="after")
    def _ordered(self) -> Self:
        if self.min_objects > self.max_objects:
            raise ValueError("min_objects must not exceed max_objects")
        return self


class Kits(BaseModel):
    """The kit orders: listed (object ids), or random."""

    model_config = _FROZEN

    orders: tuple[Annotated[tuple[str, ...], Field(max_length=MAX_KIT_OBJECTS)], ...] | None = (
        Field(default=None, max_length=MAX_KITS)
    )
    random: RandomKits | None = None

    @field_validator("orders", mode="before")
    @classmethod
    def _ids_as_text(cls, value: Any) -> Any:
        if isinstance(value, list):
            return [
                [str(i) if isinstance(i, int) and not isinstance(i, bool) else i for i in order]
                if isinstance(order, list)
                else order
                for order in value
            ]
        return value

    @model_validator(mode="after")
    def _one_kind(self) -> Self:
        if (self.orders is None) == (self.random is None):
            raise ValueError("give either orders or random")
        if self.orders is not None and not self.orders:
            raise ValueError("orders: list at least one kit")
        return self


class SimulationConfig(BaseModel):
    """How the simulated agents behave and what the executor assumes of the human."""

    model_config = _FROZEN

    human: HumanProfile = HumanProfile(profile="nominal")
    box_change: Duration = Duration(distribution=Distribution.LOGNORMAL, cv=0.15)
    robot: RobotProfile = RobotProfile(profile="nominal")
    human_remaining: HumanRemaining = HumanRemaining.ZERO
    solver: Literal["cpsat", "milp"] = "cpsat"
    time_limit: TimeLimit = 10.0


class Station(BaseModel):
    """A kitting station: one rack, one worker, one robot, and the kits to make."""

    model_config = _FROZEN

    name: str = Field(min_length=1)
    description: str = ""
    rack: Rack
    objects: tuple[RackObject, ...] = Field(min_length=1, max_length=MAX_RACK_OBJECTS)
    worker: Worker
    box_change_time: WaitSeconds
    alpha: Fraction
    kits: Kits
    simulation: SimulationConfig = SimulationConfig()

    @model_validator(mode="before")
    @classmethod
    def _place_in_slots(cls, data: Any) -> Any:
        """Objects that name a slot sit there: its x and height, their durations there."""
        return place_objects(data)

    @model_validator(mode="after")
    def _consistent(self) -> Self:
        seen: set[str] = set()
        for k, obj in enumerate(self.objects):
            if obj.id in seen:
                raise ValueError(f"objects[{k}]: duplicate id {obj.id!r}")
            seen.add(obj.id)
            if obj.x > self.rack.length:
                raise ValueError(
                    f"objects[{k}] (id {obj.id!r}).x: {obj.x:g} is beyond the rack's "
                    f"length {self.rack.length:g}"
                )
        for k, obj in enumerate(self.objects):
            unknown = [i for i in obj.before if i not in seen]
            if unknown:
                raise ValueError(
                    f"objects[{k}] (id {obj.id!r}).before: unknown object id(s) {unknown}"
                )
        cycle = order_cycle({o.id: o.before for o in self.objects})
        if cycle:
            raise ValueError(
                f"objects: the packing order has a cycle: {' before '.join(map(repr, cycle))}"
            )
        self._check_slots()
        if self.kits.orders is not None:
            for k, order in enumerate(self.kits.orders):
                if not order:
                    raise ValueError(f"kits.orders[{k}]: a kit needs at least one object")
                unknown = [i for i in order if i not in seen]
                if unknown:
                    raise ValueError(f"kits.orders[{k}]: unknown object id(s) {unknown}")
                if len(set(order)) != len(order):
                    raise ValueError(f"kits.orders[{k}]: an object is listed twice")
        if self.kits.random is not None and self.kits.random.max_objects > len(self.objects):
            raise ValueError(
                f"kits.random.max_objects: {self.kits.random.max_objects} is more than the "
                f"{len(self.objects)} objects on the rack"
            )
        return self

    def _check_slots(self) -> None:
        if not self.rack.slots:
            for k, obj in enumerate(self.objects):
                if obj.slot is not None:
                    raise ValueError(f"objects[{k}] (id {obj.id!r}).slot: the rack lists no slots")
            return
        placed = {o.id: (k, o.slot, o.size) for k, o in enumerate(self.objects)}
        problems = slot_problems(self.rack.slots, placed, self.rack.length)
        if problems:
            raise ValueError(problems[0])
        for k, obj in enumerate(self.objects):
            assert obj.slot is not None
            slot, where = self.rack.slot(obj.slot), f"objects[{k}] (id {obj.id!r})"
            for field in ("x", "height"):
                if getattr(obj, field) != getattr(slot, field):
                    raise ValueError(
                        f"{where}.{field}: {getattr(obj, field):g} is not its slot "
                        f"{slot.id!r}'s {getattr(slot, field):g} (leave it out: the slot gives it)"
                    )
            if obj.robot_duration is not None and not (slot.robot_reach and obj.robot_can_pick):
                raise ValueError(
                    f"{where}.robot_duration: the robot cannot pick it at slot {slot.id!r}"
                )

    def plan_durations(self, override: PlanDurations | None = None) -> PlanDurations:
        """The durations the plans use: ``override`` if given, else the worker's."""
        return override or self.worker.durations

    def with_layout(self, layout: Mapping[str, str]) -> Station:
        """The station with objects moved to other slots (``layout``: object id -> slot id;
        objects not named stay): their x and height there, durations moved with them."""
        slots = {s.id: s for s in self.rack.slots}
        moved = []
        for obj in self.objects:
            target = layout.get(obj.id, obj.slot)
            if target == obj.slot or obj.slot is None or target is None:
                moved.append(obj)
                continue
            human, robot = moved_durations(
                weight=obj.weight,
                human_duration=obj.human_duration,
                robot_duration=obj.robot_duration,
                robot_can_pick=obj.robot_can_pick,
                source=slots[obj.slot],
                target=slots[target],
                times=self.rack.pick_times,
                length=self.rack.length,
            )
            moved.append(
                obj.model_copy(
                    update={
                        "slot": target,
                        "x": slots[target].x,
                        "height": slots[target].height,
                        "human_duration": human,
                        "robot_duration": robot,
                    }
                )
            )
        return Station.model_validate(
            {**self.model_dump(), "objects": [o.model_dump() for o in moved]}
        )

    @property
    def layout(self) -> dict[str, str]:
        """Where each object sits: object id -> slot id (empty on a rack without slots)."""
        return {o.id: o.slot for o in self.objects if o.slot is not None}

    # ---- what the executor and the scheduler need --------------------------------------

    def strain_function(self) -> StrainFunction:
        """The worker's ergonomic function (chapter 3): the strain of each pick."""
        try:
            return ergonomic_function(self.worker.ergonomic_model).strain
        except ValueError as exc:
            message = str(exc).removeprefix("model: ")
            raise StationError([f"worker.ergonomic_model: {message}"]) from None

    def strains(self, strain: StrainFunction | None = None) -> dict[str, float]:
        """Each object's REBA score for this worker: measured if given, else from ``strain``
        (by default the worker's ergonomic function)."""
        function = strain or self.strain_function()
        strains: dict[str, float] = {}
        problems = []
        for k, o in enumerate(self.objects):
            if o.strain is not None:
                strains[o.id] = o.strain
                continue
            try:
                strains[o.id] = float(function(self.worker.height, o.height, o.weight))
            except ValueError as exc:
                message = str(exc)
                if message.startswith("worker_height_cm: "):  # the same for every object
                    raise StationError([f"worker.height: {message.split(': ', 1)[1]}"]) from None
                field = _STRAIN_ARGUMENTS.get(message.split(": ", 1)[0])
                where = f"objects[{k}] (id {o.id!r})" + (f".{field}" if field else "")
                problems.append(f"{where}: {message.split(': ', 1)[-1] if field else message}")
        if problems:
            raise StationError(problems)
        return strains

    def kit_objects(self, strain: StrainFunction | None = None) -> dict[str, KitObject]:
        """The rack's objects as the scheduler sees them."""
        strains = self.strains(strain)
        return {
            o.id: KitObject(
                id=o.id,
                x=o.x,
                human_duration=o.human_duration,
                robot_duration=o.robot_duration if o.robot_picks else None,
                strain=strains[o.id],
                robot_can_pick=o.robot_picks,
                before=o.before,
            )
            for o in self.objects
        }

    def orders(self, count: int | None = None, seed: int = 0) -> list[tuple[str, ...]]:
        """The kit orders: the listed ones (the first ``count``), or ``count`` random kits."""
        if self.kits.orders is not None:
            listed = list(self.kits.orders)
            if count is not None and count > len(listed):
                raise ValueError(f"the station lists {len(listed)} kits, not {count}")
            return listed[:count] if count is not None else listed
        spec = self.kits.random
        assert spec is not None
        return self.random_orders(
            spec.count if count is None else count, spec.min_objects, spec.max_objects, seed
        )

    def random_orders(
        self, count: int, min_objects: int, max_objects: int, seed: int
    ) -> list[tuple[str, ...]]:
        """``count`` random kits of ``min_objects``..``max_objects`` distinct objects.

        Each kit lists its objects in rack order (the order a worker alone walks the rack);
        the draw depends only on the arguments.
        """
        if not 1 <= min_objects <= max_objects <= len(self.objects):
            raise ValueError(
                f"kits of {min_objects}..{max_objects} objects from a rack of {len(self.objects)}"
            )
        rng = np.random.default_rng([seed, _KIT_STREAM, min_objects, max_objects])
        by_rack_order = sorted(self.objects, key=lambda o: (o.x, o.height))
        orders = []
        for _ in range(count):
            size = int(rng.integers(min_objects, max_objects + 1))
            chosen = sorted(rng.choice(len(by_rack_order), size=size, replace=False))
            orders.append(tuple(by_rack_order[int(i)].id for i in chosen))
        return orders

    def kits_for(
        self, orders: list[tuple[str, ...]], strain: StrainFunction | None = None
    ) -> list[Kit]:
        objects = list(self.kit_objects(strain).values())
        return [Kit(remaining_objects(objects, order)) for order in orders]

    def settings(self, mode: Mode, human_remaining: HumanRemaining | None = None) -> Settings:
        """The executor's settings; the robot waits at the rack's right end."""
        return Settings(
            mode=mode,
            alpha=self.alpha,
            box_change_time=self.box_change_time,
            robot_home_x=self.rack.length,
            human_remaining=human_remaining or self.simulation.human_remaining,
            human_durations=self.simulation.human.noise(),
        )
