"""The discrete-event driver: runs an `Executor` on a simulated clock with simulated agents.

A heap of future events; each popped event is fed to the executor and each command it
returns becomes a future event (a pick's end, a box change's end, a timer, the next kit).
At equal times the human's event comes first, then the robot's, then timers, then the
next kit, so that a human who ends exactly on time is never taken for late.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass

from cokitting.execution import (
    ChangeBox,
    Event,
    ExecutionError,
    Executor,
    HumanDone,
    KitDone,
    KitStarted,
    RobotDone,
    SetTimer,
    StartPick,
    TimerFired,
)
from cokitting.model import Agent
from cokitting.simulation.agents import SimulatedHuman, SimulatedRobot

_PRIORITY = {HumanDone: 0, RobotDone: 1, TimerFired: 2, KitStarted: 3}


@dataclass(frozen=True)
class SimulatedCell:
    human: SimulatedHuman
    robot: SimulatedRobot


def drive(executor: Executor, cell: SimulatedCell, start: float = 0.0) -> float:
    """Run every kit of ``executor`` to its end; returns the simulated time it ends at."""
    queue: list[tuple[float, int, int, Event]] = []
    order = itertools.count()

    def push(event: Event) -> None:
        heapq.heappush(queue, (event.time, _PRIORITY[type(event)], next(order), event))

    push(KitStarted(start))
    human = cell.human.start_shift(start)
    end = start
    while queue:
        _, _, _, event = heapq.heappop(queue)
        for command in executor.feed(event):
            t = command.time
            match command:
                case ChangeBox():
                    duration = human.box_change_duration(command.kit, command.nominal_duration)
                    push(HumanDone(t + duration))
                case StartPick(agent=Agent.HUMAN):
                    duration = human.pick_duration(
                        command.kit, command.object, command.nominal_duration, t
                    )
                    push(HumanDone(t + duration))
                case StartPick():
                    duration = cell.robot.pick_duration(
                        command.kit, command.object, command.nominal_duration
                    )
                    push(RobotDone(t + duration))
                case SetTimer():
                    push(TimerFired(command.at))
                case KitDone():
                    end = t
                    if not command.last:
                        push(KitStarted(t))
    if not executor.finished:
        raise ExecutionError(f"the run stalled in kit {executor.kit}")
    return end
