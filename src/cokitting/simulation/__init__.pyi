"""The simulation's names, loaded from their modules when first used (see __init__.py)."""

from .agents import SimulatedHuman as SimulatedHuman
from .agents import SimulatedRobot as SimulatedRobot
from .alpha_study import AlphaStudy as AlphaStudy
from .alpha_study import alpha_study as alpha_study
from .experiment import Experiment as Experiment
from .experiment import experiment as experiment
from .recorded import RecordedRun as RecordedRun
from .recorded import run_with_baseline as run_with_baseline
from .run import SimulationResult as SimulationResult
from .run import StationRun as StationRun
from .run import cell_for as cell_for
from .run import simulate as simulate
from .simulator import SimulatedCell as SimulatedCell
from .simulator import drive as drive
