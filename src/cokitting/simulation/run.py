"""One simulated run: the executor driven on a simulated clock, recorded, with its indices."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from cokitting.execution import (
    Executor,
    Fanout,
    HumanRemaining,
    Kit,
    MemoryRecorder,
    Mode,
    Planner,
    Record,
    Recorder,
    RecordsView,
    RunMetrics,
    Settings,
    SolverPlanner,
    default_planner,
)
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


def simulate(
    kits: Sequence[Kit],
    settings: Settings,
    cell: SimulatedCell,
    planner: Planner = default_planner,
    recorder: Recorder | None = None,
) -> SimulationResult:
    """Run ``kits`` in ``settings.mode``; ``recorder`` (the run store) sees every record live."""
    memory = MemoryRecorder()
    sink: Recorder = memory if recorder is None else Fanout((memory, recorder))
    executor = Executor(kits, settings, planner=planner, recorder=sink)
    end = drive(executor, cell)
    return SimulationResult(settings.mode, tuple(memory.records), end)


def cell_for(station: Station, seed: int) -> SimulatedCell:
    """The station's simulated worker and robot, seeded."""
    spread = station.simulation
    return SimulatedCell(
        human=SimulatedHuman(spread.human.model(), spread.box_change.model(), seed),
        robot=SimulatedRobot(spread.robot.model(), seed),
    )


def planner_for(station: Station) -> SolverPlanner:
    return SolverPlanner(station.simulation.solver, station.simulation.time_limit)


@dataclass(frozen=True)
class StationRun:
    """A simulated run of a station: what to run, ready to hand to a worker process."""

    kits: tuple[Kit, ...]
    settings: Settings
    cell: SimulatedCell
    planner: SolverPlanner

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
    ) -> StationRun:
        return cls(
            kits=tuple(station.kits_for(list(orders), strain)),
            settings=station.settings(mode, human_remaining),
            cell=cell_for(station, seed),
            planner=planner_for(station),
        )

    def run(self, recorder: Recorder | None = None) -> SimulationResult:
        return simulate(self.kits, self.settings, self.cell, self.planner, recorder)
