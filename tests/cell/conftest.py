"""Fixtures of the live-cell tests: an event loop runner, fast timings, a simulated robot."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Coroutine
from typing import Any, TypeVar

import pytest

from cokitting.cell.driver import DriverTiming
from cokitting.cell.robot_sim import Reachable
from cokitting.station import Station, parse_station

T = TypeVar("T")

#: Seconds a whole scenario may take before the test fails instead of hanging.
SCENARIO_LIMIT = 30.0

Runner = Callable[[Coroutine[Any, Any, T]], T]


@pytest.fixture
def run() -> Runner[Any]:
    """Run a coroutine to its end on a fresh event loop, failing if it hangs."""

    def runner(coroutine: Coroutine[Any, Any, T]) -> T:
        async def limited() -> T:
            return await asyncio.wait_for(coroutine, SCENARIO_LIMIT)

        return asyncio.run(limited())

    return runner


@pytest.fixture
def fast_timing() -> DriverTiming:
    """Driver timings a hundred times shorter than in the cell, so faults show quickly."""
    return DriverTiming(
        heartbeat=0.05,
        timeout=0.4,
        connect_timeout=0.4,
        reconnect_min=0.02,
        reconnect_max=0.1,
        retry=0.05,
    )


@pytest.fixture
def reachable() -> dict[str, Reachable]:
    """Three objects the simulated robot can pick; durations are scaled down by the tests."""
    return {"3": Reachable(0.15, 9.0), "12": Reachable(0.45, 7.5), "28": Reachable(1.3, 9.5)}


#: A small station with short durations: picks of a few tenths of a second, so that a
#: whole kit is made in about a second on the wall clock.
STATION = """
name: test-cell
rack: {length: 1.6}
worker: {height: 180}
box_change_time: 0.3
alpha: 0.8
kits:
  orders: [["1", "3", "4", "6", "8"], ["2", "3", "5", "7"], ["1", "2", "7", "8"]]
simulation: {solver: cpsat, time_limit: 2.0}
objects:
  - {id: "1", x: 0.1, height: 60, weight: 1, human_duration: 0.4, robot_can_pick: false, strain: 5}
  - {id: "2", x: 0.3, height: 90, weight: 1, human_duration: 0.3, robot_duration: 0.9, strain: 2}
  - {id: "3", x: 0.5, height: 30, weight: 6, human_duration: 0.5, robot_duration: 0.8, strain: 9}
  - {id: "4", x: 0.7, height: 120, weight: 1, human_duration: 0.4, robot_duration: 0.7, strain: 4}
  - {id: "5", x: 0.9, height: 60, weight: 1, human_duration: 0.5, robot_duration: 0.6, strain: 3}
  - {id: "6", x: 1.1, height: 90, weight: 5, human_duration: 0.6, robot_duration: 0.5, strain: 8}
  - {id: "7", x: 1.3, height: 30, weight: 1, human_duration: 0.6, robot_duration: 0.4, strain: 6}
  - {id: "8", x: 1.5, height: 120, weight: 1, human_duration: 0.7, robot_duration: 0.4, strain: 4}
"""


@pytest.fixture(scope="session")
def station() -> Station:
    """The test station, read once: a `Station` is frozen."""
    return parse_station(STATION, "test station")
