"""Executing kits: the clock-free executor shared by the simulator and the live cell.

`Executor` turns timestamped events into commands (`events`), records what it decides
through a `Recorder` (`records`), and `metrics` computes the indices of section 5.3 from
the kits it executed.

The package imports a module of its own only when one of its names is first used, so that a
command's options can name `Mode` (`choices`) without importing numpy, pydantic and the
scheduler with the executor.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cokitting.execution.choices import (
        HumanRemaining,
        Mode,
        PlanDurations,
    )
    from cokitting.execution.durations import (
        Distribution,
        DurationEstimates,
        DurationModel,
        Lognormal,
        NominalDurations,
        ceil_ms,
        log_variance,
    )
    from cokitting.execution.events import (
        ChangeBox,
        Command,
        Event,
        EventKind,
        HumanDone,
        KitDone,
        KitStarted,
        RobotAvailable,
        RobotDone,
        RobotMoved,
        RobotPickLost,
        RobotStarted,
        RobotUnavailable,
        SetTimer,
        StartPick,
        TimerFired,
        WorkerChose,
    )
    from cokitting.execution.executor import (
        BOX_X,
        ExecutionError,
        Executor,
        Kit,
        Planner,
        Settings,
        SolverPlanner,
        crosses,
        default_planner,
    )
    from cokitting.execution.metrics import (
        INDICES,
        KitMetrics,
        RunMetrics,
        Spread,
        change_percent,
    )
    from cokitting.execution.records import (
        BoxChangeDoneNote,
        Cause,
        ExecutedPick,
        ExecutorEvent,
        ExecutorNote,
        FallbackNote,
        Fanout,
        InputRecord,
        KitDoneNote,
        KitRecord,
        KitStart,
        KitStartedNote,
        MemoryRecorder,
        PickDoneNote,
        PlanRecord,
        Record,
        Recorder,
        RecordsView,
        ReplanNote,
        TimerNote,
        replay,
    )
    from cokitting.execution.validate import (
        kit_violations,
        run_violations,
    )

#: The module of each name the package exports.
_MODULES: dict[str, tuple[str, ...]] = {
    "choices": (
        "HumanRemaining",
        "Mode",
        "PlanDurations",
    ),
    "durations": (
        "Distribution",
        "DurationEstimates",
        "DurationModel",
        "Lognormal",
        "NominalDurations",
        "ceil_ms",
        "log_variance",
    ),
    "events": (
        "ChangeBox",
        "Command",
        "Event",
        "EventKind",
        "HumanDone",
        "KitDone",
        "KitStarted",
        "RobotAvailable",
        "RobotDone",
        "RobotMoved",
        "RobotPickLost",
        "RobotStarted",
        "RobotUnavailable",
        "SetTimer",
        "StartPick",
        "TimerFired",
        "WorkerChose",
    ),
    "executor": (
        "BOX_X",
        "ExecutionError",
        "Executor",
        "Kit",
        "Planner",
        "Settings",
        "SolverPlanner",
        "crosses",
        "default_planner",
    ),
    "metrics": (
        "INDICES",
        "KitMetrics",
        "RunMetrics",
        "Spread",
        "change_percent",
    ),
    "records": (
        "BoxChangeDoneNote",
        "Cause",
        "ExecutedPick",
        "ExecutorEvent",
        "ExecutorNote",
        "FallbackNote",
        "Fanout",
        "InputRecord",
        "KitDoneNote",
        "KitRecord",
        "KitStart",
        "KitStartedNote",
        "MemoryRecorder",
        "PickDoneNote",
        "PlanRecord",
        "Record",
        "Recorder",
        "RecordsView",
        "ReplanNote",
        "TimerNote",
        "replay",
    ),
    "validate": (
        "kit_violations",
        "run_violations",
    ),
}
_HOME = {name: module for module, names in _MODULES.items() for name in names}


if not TYPE_CHECKING:  # mypy reads the imports above, and still flags a name not there

    def __getattr__(name: str) -> Any:
        """Import the module that defines ``name`` (PEP 562), once: then it is the package's."""
        module = _HOME.get(name)
        if module is None:
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
        globals()[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*globals(), *_HOME})


__all__ = [
    "BOX_X",
    "INDICES",
    "BoxChangeDoneNote",
    "Cause",
    "ChangeBox",
    "Command",
    "Distribution",
    "DurationEstimates",
    "DurationModel",
    "Event",
    "EventKind",
    "ExecutedPick",
    "ExecutionError",
    "Executor",
    "ExecutorEvent",
    "ExecutorNote",
    "FallbackNote",
    "Fanout",
    "HumanDone",
    "HumanRemaining",
    "InputRecord",
    "Kit",
    "KitDone",
    "KitDoneNote",
    "KitMetrics",
    "KitRecord",
    "KitStart",
    "KitStarted",
    "KitStartedNote",
    "Lognormal",
    "MemoryRecorder",
    "Mode",
    "NominalDurations",
    "PickDoneNote",
    "PlanDurations",
    "PlanRecord",
    "Planner",
    "Record",
    "Recorder",
    "RecordsView",
    "ReplanNote",
    "RobotAvailable",
    "RobotDone",
    "RobotMoved",
    "RobotPickLost",
    "RobotStarted",
    "RobotUnavailable",
    "RunMetrics",
    "SetTimer",
    "Settings",
    "SolverPlanner",
    "Spread",
    "StartPick",
    "TimerFired",
    "TimerNote",
    "WorkerChose",
    "ceil_ms",
    "change_percent",
    "crosses",
    "default_planner",
    "kit_violations",
    "log_variance",
    "replay",
    "run_violations",
]
