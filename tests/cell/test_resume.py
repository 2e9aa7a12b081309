"""Resuming from the store: the executor's recorded inputs and plans replay it exactly."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from cokitting.cell.resume import MissingOnly, ReplayPlanner, ResumeError
from cokitting.execution import (
    Distribution,
    DurationModel,
    ExecutedPick,
    Executor,
    ExecutorEvent,
    HumanRemaining,
    InputRecord,
    Kit,
    MemoryRecorder,
    Mode,
    Planner,
    Settings,
    replay,
)
from cokitting.model import Instance, Schedule
from cokitting.scheduling import solve
from cokitting.simulation.agents import SimulatedHuman, SimulatedRobot
from cokitting.simulation.run import simulate
from cokitting.simulation.simulator import SimulatedCell
from cokitting.station import Station
from cokitting.store import RunConfig, RunKind, RunStore


def never(instance: Instance, hint: Schedule | None) -> Schedule:
    raise AssertionError("the replay asked the planner for a plan the store holds")


def fast_planner(instance: Instance, hint: Schedule | None) -> Schedule:
    return solve(instance, time_limit=2.0, hint=hint)


def simulated(station: Station, seed: int) -> tuple[list[Kit], Settings, MemoryRecorder]:
    """A noisy online run: late and early workers, so re-plans of every cause and timers."""
    kits = station.kits_for([tuple(o) for o in station.orders()])
    settings = Settings(
        mode=Mode.ONLINE,
        alpha=station.alpha,
        box_change_time=station.box_change_time,
        robot_home_x=station.rack.length,
        human_remaining=HumanRemaining.EXPECTED,
        human_durations=DurationModel(Distribution.LOGNORMAL, 0.6),
    )
    human = DurationModel(Distribution.LOGNORMAL, 0.6)
    cell = SimulatedCell(SimulatedHuman(human, human, seed), SimulatedRobot(DurationModel(), seed))
    memory = MemoryRecorder()
    simulate(kits, settings, cell, planner=fast_planner, recorder=memory)
    return kits, settings, memory


def replayed(kits: list[Kit], settings: Settings, memory: MemoryRecorder, live: Planner) -> Any:
    copy = MemoryRecorder()
    executor = Executor(kits, settings, planner=ReplayPlanner(memory.plans, live), recorder=copy)
    for record in memory.inputs:
        executor.feed(record.event)
    return executor, copy


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_run_replays_to_the_same_records(station: Station, seed: int) -> None:
    kits, settings, memory = simulated(station, seed)
    kinds = {e.kind for e in memory.notes}
    assert {ExecutorEvent.REPLAN, ExecutorEvent.TIMER} & kinds
    executor, copy = replayed(kits, settings, memory, never)
    assert executor.finished
    assert [type(r) for r in copy.records] == [type(r) for r in memory.records]
    assert copy.picks == memory.picks
    assert copy.kits == memory.kits
    assert [(p.kit, p.number, p.schedule) for p in copy.plans] == [
        (p.kit, p.number, p.schedule) for p in memory.plans
    ]


def test_a_replay_cut_short_plans_what_the_store_lacks(station: Station) -> None:
    kits, settings, memory = simulated(station, 4)
    cut = len(memory.plans) // 2
    short = MemoryRecorder([*memory.plans[:cut], *memory.inputs])
    executor, copy = replayed(kits, settings, short, fast_planner)
    assert executor.finished
    assert [p.schedule for p in copy.plans[:cut]] == [p.schedule for p in memory.plans[:cut]]
    assert len(copy.plans) == len(memory.plans)


def test_only_what_the_store_lacks_is_written(station: Station, tmp_path: Path) -> None:
    kits, settings, memory = simulated(station, 5)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    writer = store.begin(
        kind=RunKind.LIVE, mode=Mode.ONLINE, station=station.name, config=RunConfig()
    )
    replay(memory.records[: len(memory.records) // 2], writer)  # then the coordinator stopped
    missing = MissingOnly.over(writer, store.load(writer.run_id))
    executor = Executor(
        kits, settings, planner=ReplayPlanner(memory.plans, never), recorder=missing
    )
    for record in memory.inputs:
        executor.feed(record.event)
    assert not missing.unmatched_picks
    writer.finish()
    stored = store.load(writer.run_id)
    assert list(stored.picks) == memory.picks
    assert list(stored.kits) == memory.kits
    assert len(stored.plans) == len(memory.plans)
    assert list(stored.notes) == memory.notes
    assert list(stored.inputs) == memory.inputs


def test_a_plan_for_other_objects_does_not_replay(station: Station) -> None:
    kits, settings, memory = simulated(station, 6)
    planner = ReplayPlanner(memory.plans[1:], never)  # every plan shifted by one
    executor = Executor(kits, settings, planner=planner, recorder=MemoryRecorder())
    with pytest.raises(ResumeError, match="the store holds one for"):
        for record in memory.inputs:
            executor.feed(record.event)


def test_an_input_stored_without_what_followed_it_still_replays(
    station: Station, tmp_path: Path
) -> None:
    """The coordinator killed right after it recorded an input: the replay makes again
    what the input led to (a pick, its note, a re-plan) and writes it, once."""
    kits, settings, memory = simulated(station, 7)
    cut = next(
        i
        for i, r in enumerate(memory.records)
        if isinstance(r, InputRecord) and isinstance(memory.records[i + 1], ExecutedPick)
        if i > len(memory.records) // 2
    )
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    writer = store.begin(
        kind=RunKind.LIVE, mode=Mode.ONLINE, station=station.name, config=RunConfig()
    )
    replay(memory.records[: cut + 1], writer)  # the input, and nothing after it
    stored = store.load(writer.run_id)
    missing = MissingOnly.over(writer, stored)
    executor = Executor(
        kits, settings, planner=ReplayPlanner(stored.plans, fast_planner), recorder=missing
    )
    for record in stored.inputs:
        executor.feed(record.event)
    assert not missing.unmatched_picks
    again = store.load(writer.run_id)
    assert list(again.picks) == memory.picks[: len(stored.picks) + 1]  # the pick, made again
    assert list(again.inputs) == list(stored.inputs)  # no input written twice
    assert len(again.notes) > len(stored.notes)
