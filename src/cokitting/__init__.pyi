"""The package's names, loaded from their modules when first used (see __init__.py)."""

from .model import Agent as Agent
from .model import Instance as Instance
from .model import InstanceError as InstanceError
from .model import KitObject as KitObject
from .model import Pick as Pick
from .model import Schedule as Schedule
from .model import ScheduleError as ScheduleError
from .model import Status as Status
from .model import parse_instance as parse_instance
from .model import parse_schedule as parse_schedule
from .scheduling import Check as Check
from .scheduling import SolverName as SolverName
from .scheduling import check as check
from .scheduling import human_only_plan as human_only_plan
from .scheduling import solve as solve

__version__: str
