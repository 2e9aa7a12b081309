"""A simulated run of a station recorded in the run store, with its human-only baseline.

The baseline runs the same kits with the same simulated worker (same seed) in ``human``
mode, first. Both are written as they happen; a run that fails or is interrupted is marked
so and keeps what it recorded.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pydantic import JsonValue

from cokitting.execution import Fanout, HumanRemaining, Mode, PlanDurations, Recorder
from cokitting.learning import LearnedDurations
from cokitting.simulation.run import SimulationResult, StationRun
from cokitting.station import Station
from cokitting.store import RunConfig, RunKind, RunStore


@dataclass(frozen=True)
class RecordedRun:
    result: SimulationResult
    baseline: SimulationResult
    run_id: int | None = None
    baseline_id: int | None = None


def run_with_baseline(
    station: Station,
    mode: Mode,
    *,
    orders: Sequence[tuple[str, ...]],
    seed: int,
    human_remaining: HumanRemaining | None = None,
    store: RunStore | None = None,
    observer: Recorder | None = None,
    kind: RunKind = RunKind.SIMULATION,
    durations: PlanDurations | None = None,
    learned_from: LearnedDurations | None = None,
    worker_model: dict[str, JsonValue] | None = None,
) -> RecordedRun:
    """Simulate ``orders`` in ``mode`` and in human-only mode; store both when ``store``.

    ``durations``: what the run's plans assume (by default the station's); learned ones start
    from ``learned_from`` (an exported model, whose document is ``worker_model``, or the
    worker's picks recorded before). The human-only baseline plans nothing: it is nominal.
    """
    remaining = human_remaining or station.simulation.human_remaining
    strains = station.strains()

    def record(
        run_mode: Mode,
        recorders: tuple[Recorder, ...],
        label: str = "",
        baseline_id: int | None = None,
        plans: PlanDurations = PlanDurations.NOMINAL,
    ) -> tuple[SimulationResult, int | None]:
        """Run ``run_mode``; with a store, it is written there as it happens."""
        run = StationRun.of(
            station,
            run_mode,
            orders=orders,
            seed=seed,
            human_remaining=remaining,
            durations=plans,
            learned_from=learned_from,
        )
        if store is None:
            return run.run(Fanout(recorders) if recorders else None), None
        config = RunConfig.of(
            station,
            run_mode,
            orders=orders,
            seed=seed,
            human_remaining=remaining,
            strains=strains,
            durations=plans,
        )
        if plans == PlanDurations.LEARNED and worker_model is not None:
            config = config.model_copy(update={"worker_model": worker_model})
        writer = store.begin(
            kind=kind,
            mode=run_mode,
            station=station.name,
            seed=seed,
            config=config,
            label=label,
            baseline_id=baseline_id,
            worker=station.worker.id,
        )
        with writer.closing():
            result = run.run(Fanout((writer, *recorders)))
        return result, writer.run_id

    observers = () if observer is None else (observer,)
    plans = station.plan_durations(durations)
    if mode == Mode.HUMAN:  # the run is its own baseline
        result, run_id = record(mode, observers, plans=plans)
        return RecordedRun(result, result, run_id, None)
    baseline, baseline_id = record(Mode.HUMAN, (), label="baseline")
    result, run_id = record(mode, observers, baseline_id=baseline_id, plans=plans)
    return RecordedRun(result, baseline, run_id, baseline_id)
