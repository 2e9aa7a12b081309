"""One simulated run: the executor driven on a simulated clock, recorded, with its indices."""

from __future__ import annotations

import copy
import json
from collections.abc import Sequence
from dataclasses import dataclass

from cokitting.execution import (
    Executor,
    Fanout,
    HumanRemaining,
    Kit,
    MemoryRecorder,
    Mode,
    PlanDurations,
    Planner,
    Record,
    Recorder,
    RecordsView,
    RunMetrics,
    Settings,
    SolverPlanner,
    default_planner,
)
from cokitting.learning import LearnedDurations, starting_model
from cokitting.simulation.agents import SimulatedHuman, SimulatedRobot
from cokitting.simulation.simulator import SimulatedCell, drive
from cokitting.station import Station, StrainFunction


@dataclass(frozen=True)
class SimulationResult(RecordsView):
    """Everything a simulated run recorded, in order, and where its clock ended."""

    mode: Mode
    records: tuple[Record, ...]
    end: float

    @property
    def metrics(self) -> RunMetrics:
        return RunMetrics.of(self.kits)

    def to_json(self) -> str:
        """The JSON of ``cokit simulate --json``: the indices, and every kit as executed."""
        metrics = self.metrics
        return json.dumps(
            {
                "metrics": {
                    "productivity": metrics.productivity,
                    "strain": metrics.strain,
                    "cost": metrics.cost,
                    "kits": [
                        {
                            "kit": m.kit,
                            "productivity": m.productivity,
                            "strain": m.strain,
                            "cost": m.cost,
                            "duration": m.duration,
                        }
                        for m in metrics.kits
                    ],
                },
                "kits": [
                    {
                        "kit": kit.kit,
                        "objects": list(kit.objects),
                        "start": kit.start,
                        "end": kit.end,
                        "picks": [
                            {
                                "object": p.object,
                                "agent": p.agent.value,
                                "start": p.start,
                                "end": p.end,
                                "x": p.x,
                            }
                            for p in sorted(kit.picks, key=lambda p: (p.start, p.agent))
                        ],
                    }
                    for kit in self.kits
                ],
            }
        )


def simulate(
    kits: Sequence[Kit],
    settings: Settings,
    cell: SimulatedCell,
    planner: Planner = default_planner,
    recorder: Recorder | None = None,
    *,
    learned: LearnedDurations | None = None,
) -> SimulationResult:
    """Run ``kits`` in ``settings.mode``; ``recorder`` (the run store) sees every record live.

    With ``learned``, the plans use its durations, and it learns from each pick as it ends.
    """
    memory = MemoryRecorder()
    recorders: tuple[Recorder, ...] = (memory,)
    if learned is not None:
        recorders += (learned,)
    if recorder is not None:
        recorders += (recorder,)
    sink: Recorder = memory if len(recorders) == 1 else Fanout(recorders)
    executor = Executor(kits, settings, planner=planner, recorder=sink, durations=learned)
    end = drive(executor, cell)
    return SimulationResult(settings.mode, tuple(memory.records), end)


def cell_for(station: Station, seed: int, strain: StrainFunction | None = None) -> SimulatedCell:
    """The station's simulated worker and robot, seeded (``strain``: as for the kits)."""
    spread = station.simulation
    return SimulatedCell(
        human=SimulatedHuman(
            spread.human, spread.box_change.model(), seed, station.strains(strain)
        ),
        robot=SimulatedRobot(spread.robot, seed),
    )


def learned_durations_for(station: Station) -> LearnedDurations:
    """An empty model of the station's worker and robot (nominal until it has picks)."""
    return starting_model(station.simulation.human.pick_cv)


def planner_for(station: Station) -> SolverPlanner:
    return SolverPlanner(station.simulation.solver, station.simulation.time_limit)


@dataclass(frozen=True)
class StationRun:
    """A simulated run of a station: what to run, ready to hand to a worker process."""

    kits: tuple[Kit, ...]
    settings: Settings
    cell: SimulatedCell
    planner: SolverPlanner
    learned: LearnedDurations | None = None  # the model learned durations start from

    @classmethod
    def of(
        cls,
        station: Station,
        mode: Mode,
        *,
        orders: Sequence[tuple[str, ...]],
        seed: int,
        strain: StrainFunction | None = None,
        human_remaining: HumanRemaining | None = None,
        durations: PlanDurations | None = None,
        learned_from: LearnedDurations | None = None,
    ) -> StationRun:
        """``durations``: by default the station's (``worker.durations``); learned ones
        start from ``learned_from`` (by default an empty model: nominal)."""
        learned = None
        if station.plan_durations(durations) == PlanDurations.LEARNED:
            learned = learned_from if learned_from is not None else learned_durations_for(station)
        return cls(
            kits=tuple(station.kits_for(list(orders), strain)),
            settings=station.settings(mode, human_remaining),
            cell=cell_for(station, seed, strain),
            planner=planner_for(station),
            learned=learned,
        )

    @property
    def durations(self) -> PlanDurations:
        return PlanDurations.NOMINAL if self.learned is None else PlanDurations.LEARNED

    def run(self, recorder: Recorder | None = None) -> SimulationResult:
        """One run; learned durations start from a copy of the model, every time."""
        learned = None if self.learned is None else copy.deepcopy(self.learned)
        return simulate(
            self.kits, self.settings, self.cell, self.planner, recorder, learned=learned
        )
