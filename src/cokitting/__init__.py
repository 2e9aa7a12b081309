"""CoKitting: human-robot collaborative kitting.

The scheduling API in four names: build an `Instance`, `solve` it into a `Schedule`,
`check` the schedule, draw it with `cokitting.plots.gantt`.

The names are imported when first used, so that importing one part of the package (the
`cokit` command, say) does not import the solvers.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cokitting.model import (
        Agent,
        Instance,
        InstanceError,
        KitObject,
        Pick,
        Schedule,
        ScheduleError,
        Status,
        parse_instance,
        parse_schedule,
    )
    from cokitting.scheduling import Check, SolverName, check, human_only_plan, solve

_HOMES = {
    "cokitting.model": (
        "Agent",
        "Instance",
        "InstanceError",
        "KitObject",
        "Pick",
        "Schedule",
        "ScheduleError",
        "Status",
        "parse_instance",
        "parse_schedule",
    ),
    "cokitting.scheduling": ("Check", "SolverName", "check", "human_only_plan", "solve"),
}
_HOME_OF = {name: module for module, names in _HOMES.items() for name in names}


def __getattr__(name: str) -> Any:
    if name == "__version__":
        from importlib.metadata import version

        return version("cokitting")
    if name in _HOME_OF:
        return getattr(importlib.import_module(_HOME_OF[name]), name)
    raise AttributeError(f"module 'cokitting' has no attribute {name!r}")


__all__ = [
    "Agent",
    "Check",
    "Instance",
    "InstanceError",
    "KitObject",
    "Pick",
    "Schedule",
    "ScheduleError",
    "SolverName",
    "Status",
    "check",
    "human_only_plan",
    "parse_instance",
    "parse_schedule",
    "solve",
]
