"""The run report: a finished run against its baseline, and a run that never finished a kit."""

from __future__ import annotations

from pathlib import Path

import pytest

from cokitting.execution import KitRecord, Mode, RunMetrics, replay
from cokitting.report import run_report, write_run_report
from cokitting.report.page import number
from cokitting.simulation.run import StationRun
from cokitting.station import default_station
from cokitting.store import RunConfig, RunKind, RunStatus, RunStore


def test_a_run_without_finished_kits_still_has_a_report(tmp_path: Path) -> None:
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        writer = store.begin(
            kind=RunKind.LIVE, mode=Mode.ONLINE, station="cell", config=RunConfig()
        )
        writer.fail("the robot disconnected", RunStatus.FAILED)
        page = run_report(store.load(writer.run_id))
    assert "No kit was finished" in page
    assert "the robot disconnected" in page


@pytest.mark.slow
def test_the_report_shows_indices_plans_and_the_safety_check(tmp_path: Path) -> None:
    station = default_station()
    orders = station.orders(2, seed=4)
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        ids = {}
        for mode in (Mode.HUMAN, Mode.ONLINE):
            result = StationRun.of(station, mode, orders=orders, seed=4).run()
            ids[mode] = store.save(
                result.records,
                kind=RunKind.SIMULATION,
                mode=mode,
                station="default",
                config=RunConfig(),
            )
        store.set_baseline(ids[Mode.ONLINE], ids[Mode.HUMAN])
        path = write_run_report(store, ids[Mode.ONLINE], tmp_path / "r" / "run.html")
    page = path.read_text()
    assert "no agent overlaps itself, no crossing" in page
    assert "Plan evolution of kit" in page
    assert page.count("data:image/png;base64,") == 3
    for index in ("productivity Λ", "strain E", "cost Δ"):
        assert index in page


@pytest.mark.slow
def test_an_interrupted_run_is_compared_with_the_same_kits_of_its_baseline(
    tmp_path: Path,
) -> None:
    station = default_station()
    orders = station.orders(4, seed=4)
    with RunStore(f"sqlite:///{tmp_path / 'runs.db'}") as store:
        human = StationRun.of(station, Mode.HUMAN, orders=orders, seed=4).run()
        baseline = store.save(
            human.records,
            kind=RunKind.SIMULATION,
            mode=Mode.HUMAN,
            station="default",
            config=RunConfig(),
        )
        online = StationRun.of(station, Mode.ONLINE, orders=orders, seed=4).run()
        second_kit_done = next(
            k for k, r in enumerate(online.records) if isinstance(r, KitRecord) and r.kit == 1
        )
        writer = store.begin(
            kind=RunKind.SIMULATION,
            mode=Mode.ONLINE,
            station="default",
            config=RunConfig(),
            baseline_id=baseline,
        )
        replay(list(online.records[: second_kit_done + 1]), writer)
        writer.fail("interrupted", RunStatus.INTERRUPTED)
        page = run_report(store.load(writer.run_id), store.load(baseline))
    same_two = RunMetrics.of(human.kits[:2])
    assert f"<td>{number(same_two.productivity)}</td>" in page
    assert f"<td>{number(human.metrics.productivity)}</td>" not in page
    assert "those of the 2 kits this run finished" in page
    assert "interrupted (interrupted)" not in page
