"""The coordinator's own last check before a robot pick goes out, whatever was decided.

The executor's interlock already keeps the robot from a pick that would cross the worker's
task under way; this check is made again at the moment a pick is handed to the robot link,
against the task the worker is shown then, and holds the pick back while it would cross.
"""

from __future__ import annotations

from dataclasses import dataclass

from cokitting.cell.snapshot import HumanTask, RobotTask
from cokitting.execution import crosses
from cokitting.store import InterlockHoldNote


@dataclass
class Interlock:
    """Whether the robot's pick may go out now; a hold is noted once, when it begins."""

    holding: bool = False

    def clear(
        self, robot: RobotTask, human: HumanTask | None, *, time: float, kit: int
    ) -> tuple[bool, InterlockHoldNote | None]:
        """(whether ``robot`` may be sent, the note to record of a hold that begins)."""
        if human is not None and crosses(robot.x, human.x):
            note = None if self.holding else InterlockHoldNote(time, kit, robot.object, human.x)
            self.holding = True
            return False, note
        self.holding = False
        return True, None
