"""The run store round-trips a run, keeps what an interrupted run recorded, and lists runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from cokitting.execution import (
    DurationModel,
    ExecutedPick,
    ExecutorNote,
    HumanRemaining,
    InputRecord,
    Kit,
    KitStart,
    Mode,
    Settings,
)
from cokitting.model import Instance, KitObject, Schedule
from cokitting.scheduling import solve
from cokitting.simulation.agents import SimulatedHuman, SimulatedRobot
from cokitting.simulation.cluster import ClusterKind, ClusterSpec, open_runner
from cokitting.simulation.experiment import experiment
from cokitting.simulation.run import SimulationResult, simulate
from cokitting.simulation.simulator import SimulatedCell
from cokitting.station import default_station
from cokitting.store import RunConfig, RunKind, RunStatus, RunStore, RunWriter, StoreError

OBJECTS = tuple(
    KitObject(
        id=str(i),
        x=0.18 * i,
        human_duration=4.0 + i % 3,
        robot_duration=None if i == 5 else 7.0 + i % 4,
        strain=1 + (i * 7) % 11,
        robot_can_pick=i != 5,
    )
    for i in range(1, 9)
)
KITS = [Kit(OBJECTS[:6]), Kit(OBJECTS[2:]), Kit(OBJECTS[::2])]


def settings(mode: Mode = Mode.ONLINE) -> Settings:
    return Settings(
        mode=mode,
        alpha=0.8,
        box_change_time=10.0,
        robot_home_x=1.6,
        human_remaining=HumanRemaining.EXPECTED,
        human_durations=DurationModel(cv=0.3),
    )


def cell() -> SimulatedCell:
    noise = DurationModel(cv=0.3)
    return SimulatedCell(SimulatedHuman(noise, noise, 4), SimulatedRobot(DurationModel(), 4))


def begin(store: RunStore, mode: Mode = Mode.ONLINE) -> RunWriter:
    return store.begin(
        kind=RunKind.SIMULATION, mode=mode, station="test", seed=4, config=RunConfig(seed=4)
    )


def assert_round_trip(store: RunStore) -> None:
    writer = begin(store)
    result = simulate(KITS, settings(), cell(), recorder=writer)
    writer.finish()
    stored = store.load(writer.run_id)
    assert stored.summary.status == RunStatus.FINISHED
    assert stored.summary.kits == len(KITS)
    assert list(stored.kits) == result.kits
    assert list(stored.plans) == result.plans
    assert list(stored.picks) == [r for r in result.records if isinstance(r, ExecutedPick)]
    assert list(stored.notes) == [r for r in result.records if isinstance(r, ExecutorNote)]
    assert list(stored.inputs) == [r for r in result.records if isinstance(r, InputRecord)]
    assert not stored.inputs_derived
    assert stored.summary.config == RunConfig(seed=4)
    assert stored.metrics["productivity"] == pytest.approx(result.metrics.productivity)
    assert stored.metrics["strain"] == pytest.approx(result.metrics.strain)
    assert stored.metrics["cost"] == pytest.approx(result.metrics.cost)
    assert stored.metrics["cost_median"] == pytest.approx(result.metrics.spread("cost").median)


def test_sqlite_round_trips_a_run(tmp_path: Path) -> None:
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        assert_round_trip(store)


def test_postgresql_round_trips_a_run(postgres_url: str) -> None:
    with RunStore(postgres_url) as store:
        assert_round_trip(store)


def test_a_failed_run_keeps_what_it_recorded(tmp_path: Path) -> None:
    calls = 0

    def breaks_on_the_fifth_plan(instance: Instance, hint: Schedule | None) -> Schedule:
        nonlocal calls
        calls += 1
        if calls == 5:
            raise RuntimeError("solver crashed")
        return solve(instance, hint=hint)

    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        writer = begin(store)
        with pytest.raises(RuntimeError, match="solver crashed"):
            simulate(KITS, settings(), cell(), planner=breaks_on_the_fifth_plan, recorder=writer)
        writer.fail("solver crashed")
        stored = store.load(writer.run_id)
    assert stored.summary.status == RunStatus.FAILED
    assert stored.summary.note == "solver crashed"
    assert len(stored.plans) == 4
    assert stored.picks  # the picks that had ended are kept
    assert stored.unfinished_kits


def test_runs_are_listed_newest_first_with_their_indices(tmp_path: Path) -> None:
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        result: SimulationResult = simulate(KITS, settings(Mode.HUMAN), cell())
        baseline = store.save(
            result.records,
            kind=RunKind.SIMULATION,
            mode=Mode.HUMAN,
            station="test",
            config=RunConfig(),
        )
        writer = begin(store)
        simulate(KITS, settings(), cell(), recorder=writer)
        writer.finish()
        store.set_baseline(writer.run_id, baseline)
        runs = store.runs()
    assert [r.id for r in runs] == [writer.run_id, baseline]
    assert runs[0].baseline_id == baseline
    assert runs[1].mode == "human"
    assert runs[1].metrics["productivity"] == pytest.approx(result.metrics.productivity)


def test_unknown_runs_and_bad_urls_are_reported(tmp_path: Path) -> None:
    with (
        RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store,
        pytest.raises(StoreError, match="no run 42"),
    ):
        store.load(42)
    with pytest.raises(StoreError, match="cannot use database URL") as unusable:
        RunStore("nosuchdb://me:s3cret@x")
    assert "s3cret" not in str(unusable.value)
    with pytest.raises(StoreError, match="cannot open database"):
        RunStore(f"sqlite:///{tmp_path / 'missing' / 'dir' / 'runs.db'}")


def test_queued_runs_are_written_later_closed_by_how_their_block_ends_or_abandoned(
    tmp_path: Path,
) -> None:
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        queued = [
            store.begin(
                kind=RunKind.SIMULATION,
                mode=Mode.ONLINE,
                station="test",
                config=RunConfig(),
                status=s,
            )
            for s in (RunStatus.QUEUED, RunStatus.QUEUED, RunStatus.QUEUED)
        ]
        assert [r.status for r in store.runs()] == [RunStatus.QUEUED] * 3
        with store.writer(queued[0].run_id).closing() as writer:
            assert store.summary(writer.run_id).status == RunStatus.RUNNING
            simulate(KITS[:1], settings(), cell(), recorder=writer)
        with (
            pytest.raises(KeyboardInterrupt),
            store.writer(queued[1].run_id).closing() as writer,
        ):
            writer.record(KitStart(0, ("1",), 0.0))
            raise KeyboardInterrupt
        orphan = begin(store)  # its writer's process died: it stays running
        orphan.record(KitStart(0, ("2",), 0.0))
        store.abandon([*(w.run_id for w in queued), orphan.run_id], "the worker died")
        finished, interrupted, failed = (store.load(w.run_id) for w in [*queued[:2], orphan])
        assert [r.id for r in store.runs()] == [orphan.run_id, queued[1].run_id, queued[0].run_id]
        with pytest.raises(StoreError, match="no run"):
            store.writer(queued[2].run_id)
    assert finished.summary.status == RunStatus.FINISHED and finished.kits
    assert interrupted.summary.status == RunStatus.INTERRUPTED
    assert interrupted.unfinished_kits == (KitStart(0, ("1",), 0.0),)
    assert (failed.summary.status, failed.summary.note) == (RunStatus.FAILED, "the worker died")
    assert failed.unfinished_kits == (KitStart(0, ("2",), 0.0),)


def test_a_block_that_raises_fails_its_run_with_the_reason(tmp_path: Path) -> None:
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        writer = begin(store)
        with pytest.raises(ValueError), writer.closing():
            raise ValueError("no plan")
        summary = store.summary(writer.run_id)
    assert (summary.status, summary.note) == (RunStatus.FAILED, "ValueError: no plan")


def test_postgresql_takes_the_runs_of_parallel_workers(postgres_url: str) -> None:
    spec = ClusterSpec(ClusterKind.LOCAL, workers=2)
    with open_runner(spec) as runner:
        result = experiment(
            default_station(), cycles=1, min_objects=14, runner=runner, store=postgres_url
        )
    with RunStore(postgres_url) as store:
        stored = {r.id: r for r in store.runs()}
        for run in result.runs:
            assert run.run_id is not None
            assert stored[run.run_id].status == RunStatus.FINISHED
            assert list(store.load(run.run_id).kits) == run.result.kits


def test_postgresql_keeps_long_names_and_large_seeds(postgres_url: str) -> None:
    long_id = "bin-" + "7" * 80
    objects = (KitObject(id=long_id, x=0.5, human_duration=4.0, robot_duration=6.0, strain=3),)
    with RunStore(postgres_url) as store:
        writer = store.begin(
            kind=RunKind.SIMULATION,
            mode=Mode.ONLINE,
            station="s" * 300,
            seed=2**40,
            config=RunConfig(),
        )
        with writer.closing():
            simulate([Kit(objects)], settings(), cell(), recorder=writer)
        stored = store.load(writer.run_id)
    assert stored.summary.seed == 2**40
    assert stored.summary.station == "s" * 300
    assert [p.object for p in stored.picks] == [long_id]


def test_a_workers_picks_are_queried_by_worker_and_station_in_the_order_recorded(
    tmp_path: Path,
) -> None:
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    ids = {}
    for worker, station in (
        ("anna", "test"),
        ("bruno", "test"),
        ("anna", "other"),
        ("anna", "test"),
    ):
        writer = store.begin(
            kind=RunKind.SIMULATION,
            mode=Mode.ONLINE,
            station=station,
            config=RunConfig(seed=4),
            worker=worker,
        )
        with writer.closing():
            simulate(KITS[:1], settings(), cell(), recorder=writer)
        ids.setdefault((worker, station), []).append(writer.run_id)
    picks = store.worker_picks("anna", "test")
    anna = ids[("anna", "test")]
    assert sorted(set(picks.runs)) == anna and list(picks.runs) == sorted(picks.runs)
    first = store.load(anna[0]).picks
    assert len(picks) == 2 * len(first)
    assert list(picks.objects[: len(first)]) == [p.object for p in first]
    assert list(picks.agents[: len(first)]) == [p.agent for p in first]
    assert list(picks.nominals[: len(first)]) == [p.nominal_duration for p in first]
    before = store.worker_picks("anna", "test", before_run=anna[1])
    assert set(before.runs) == {anna[0]}
    assert len(store.worker_picks("carla", "test")) == 0
    assert store.workers() == ["anna", "bruno"]
    assert store.workers("other") == ["anna"]
    assert store.summary(anna[0]).worker == "anna"
