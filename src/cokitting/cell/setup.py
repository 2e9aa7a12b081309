"""A live run's set-up, from the station configuration: kits, settings, rack, reachable objects."""

from __future__ import annotations

from dataclasses import dataclass, field

from cokitting.cell.defaults import (
    DEFAULT_PRESS_GUARD,
    DEFAULT_ROBOT_TIMEOUT,
    DEFAULT_STORE_PATIENCE,
)
from cokitting.cell.protocol import valid_object_id
from cokitting.cell.rack import RackLayout, RackSlot
from cokitting.cell.robot_sim import Reachable
from cokitting.execution import Kit, Mode, PlanDurations, Settings
from cokitting.learning import LearnedDurations, WorkerDocument, document, starting_model
from cokitting.station import Station, StationError
from cokitting.store import RunConfig


@dataclass(frozen=True)
class CellSetup:
    """What a live run makes and how: the kits, the executor's settings, the rack drawing.

    ``config`` is what the store records of the set-up. ``press_guard`` is how long after
    an instruction appears a press is ignored as a bounce or a double press. ``learned`` is
    the model learned durations start from (None: the plans use nominal durations): empty,
    to be fitted from the worker's recorded picks, or an exported model's.
    ``robot_timeout`` is how long the robot may be out of reach before the kit is planned
    without it; ``autostart``: the first kit starts at once, not on the worker's START.
    ``store_patience`` is how long the run store may refuse the run's writes (locked,
    busy) before the run is failed.
    """

    station: str
    kits: tuple[Kit, ...]
    settings: Settings
    rack: RackLayout
    config: RunConfig = field(default_factory=RunConfig)
    press_guard: float = DEFAULT_PRESS_GUARD
    worker: str = ""
    learned: LearnedDurations | None = None
    robot_timeout: float = DEFAULT_ROBOT_TIMEOUT
    autostart: bool = False
    store_patience: float = DEFAULT_STORE_PATIENCE


def rack_layout(station: Station) -> RackLayout:
    """The station's rack as the worker's screen draws it."""
    slots = []
    for o in station.objects:
        details = [f"shelf at {o.height:g} cm", o.size, f"{o.weight:g} kg"]
        slots.append(RackSlot(o.id, o.x, o.height, " · ".join(d for d in details if d)))
    return RackLayout.of(station.rack.length, slots)


def reachable(station: Station) -> dict[str, Reachable]:
    """The objects a robot controller for this station has trajectories for."""
    return {
        o.id: Reachable(o.x, o.robot_duration)
        for o in station.objects
        if o.robot_can_pick and o.robot_duration is not None
    }


def cell_setup(
    station: Station,
    mode: Mode,
    *,
    kits: int | None = None,
    seed: int = 0,
    press_guard: float = DEFAULT_PRESS_GUARD,
    durations: PlanDurations | None = None,
    worker_model: tuple[WorkerDocument, LearnedDurations] | None = None,
    robot_timeout: float = DEFAULT_ROBOT_TIMEOUT,
    autostart: bool = False,
    store_patience: float = DEFAULT_STORE_PATIENCE,
) -> CellSetup:
    """The live run of ``station``: its kit orders (``kits`` of them, drawn with ``seed`` when
    they are random), the executor's settings and the rack; `StationError` if an object's
    id cannot be sent to the robot. ``durations``: by default the station's; learned ones
    start from ``worker_model`` (an exported model) if given, else from the worker's picks
    in the store."""
    bad = [o.id for o in station.objects if o.robot_can_pick and not valid_object_id(o.id)]
    if bad:
        raise StationError(
            [
                f"objects (id {i!r}).id: the robot protocol takes 1-16 letters, digits, _ . -"
                for i in bad
            ]
        )
    orders = station.orders(kits, seed)
    settings = station.settings(mode)
    chosen = station.plan_durations(durations)
    config = RunConfig.of(
        station,
        mode,
        orders=orders,
        seed=seed,
        human_remaining=settings.human_remaining,
        strains=station.strains(),
        durations=chosen,
    )
    learned = None
    if chosen == PlanDurations.LEARNED:
        learned = starting_model(station.simulation.human.pick_cv)
        if worker_model is not None:
            parsed, learned = worker_model
            start = document(learned, parsed.worker, parsed.station)
            config = config.model_copy(update={"worker_model": start})
    return CellSetup(
        station=station.name,
        kits=tuple(station.kits_for(orders)),
        settings=settings,
        rack=rack_layout(station),
        config=config,
        press_guard=press_guard,
        worker=station.worker.id,
        learned=learned,
        robot_timeout=robot_timeout,
        autostart=autostart,
        store_patience=store_patience,
    )
