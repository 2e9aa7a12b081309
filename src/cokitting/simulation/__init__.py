"""Simulation: the executor on a simulated clock with simulated agents, and the studies.

`simulator.drive` is the discrete-event loop around the clock-free `execution.Executor`;
`agents` are the seeded simulated worker and robot; `run` runs a station; `alpha_study`
and `experiment` regenerate the studies of thesis chapter 5 over the machine's cores.
Nothing here prints: the studies report progress through a callback (the CLI draws it).
"""

from cokitting.simulation.agents import SimulatedHuman, SimulatedRobot
from cokitting.simulation.alpha_study import AlphaStudy, alpha_study
from cokitting.simulation.experiment import Experiment, experiment
from cokitting.simulation.recorded import RecordedRun, run_with_baseline
from cokitting.simulation.run import SimulationResult, StationRun, cell_for, simulate
from cokitting.simulation.simulator import SimulatedCell, drive

__all__ = [
    "AlphaStudy",
    "Experiment",
    "RecordedRun",
    "SimulatedCell",
    "SimulatedHuman",
    "SimulatedRobot",
    "SimulationResult",
    "StationRun",
    "alpha_study",
    "cell_for",
    "drive",
    "experiment",
    "run_with_baseline",
    "simulate",
]
