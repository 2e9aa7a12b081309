"""The layout study at reduced size: feasible moves, the starting assignment, the search,
its answer on any runner, its JSON."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from cokitting.simulation.cluster import TaskRunner
from cokitting.simulation.layout_study import (
    LayoutStudy,
    expected_assignment,
    expected_costs,
    layout_study,
    neighbour,
)
from cokitting.station import Station, default_station, parse_station, station_text

SMALL = {"evaluations": 4, "seeds": 1, "kits": 1, "population": 2, "seed": 3}


@pytest.fixture(scope="module")
def bundled() -> Station:
    """The bundled station, read once for the module (a `Station` is frozen)."""
    return default_station()


@pytest.fixture(scope="module")
def small(bundled: Station) -> LayoutStudy:
    return layout_study(bundled, **SMALL)  # type: ignore[arg-type]


def _fits(station: Station, layout: dict[str, str]) -> bool:
    slots = {s.id: s for s in station.rack.slots}
    sizes = {o.id: o.size for o in station.objects}
    return len(set(layout.values())) == len(layout) and all(
        slots[slot].fits(sizes[obj]) for obj, slot in layout.items()
    )


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 30))
def test_every_move_keeps_each_object_in_a_free_slot_that_fits_it(
    bundled: Station, seed: int, moves: int
) -> None:
    rng = np.random.default_rng(seed)
    layout = tuple(bundled.layout.items())
    for _ in range(moves):
        moved = neighbour(bundled, layout, rng)
        assert sum(a != b for a, b in zip(moved, layout, strict=True)) in (1, 2)
        layout = moved
        assert _fits(bundled, dict(layout))


def test_the_starting_assignment_fits_and_no_move_lowers_its_expected_cost() -> None:
    station = default_station()
    orders = station.orders(10, seed=1)
    costs = expected_costs(station, orders)
    start = dict(expected_assignment(station, orders))
    assert _fits(station, start) and list(start) == list(station.layout)

    def cost(layout: dict[str, str]) -> float:
        return sum(costs[o, s] for o, s in layout.items())

    assert cost(start) <= cost(dict(station.layout))
    free = {s.id for s in station.rack.slots} - set(start.values())
    objects = list(start)
    for i, a in enumerate(objects):
        moves = [{**start, a: slot} for slot in free]
        moves += [{**start, a: start[b], b: start[a]} for b in objects[i + 1 :]]
        for moved in moves:
            if _fits(station, moved):
                assert cost(start) <= cost(moved) + 1e-9


def test_a_small_search_keeps_the_best_it_evaluated_and_writes_a_station(
    small: LayoutStudy,
) -> None:
    assert small.evaluations == SMALL["evaluations"] and small.stopped_by == "evaluations"
    assert [b.evaluations for b in small.batches] == [2, 4]
    assert small.found.cost == min(c for b in small.batches for c in b.costs)
    assert small.found.cost <= small.baseline.cost
    assert [b.best for b in small.batches] == sorted((b.best for b in small.batches), reverse=True)
    assert small.best.layout == dict(small.found.layout) and _fits(small.station, small.best.layout)
    assert parse_station(station_text(small.best)) == small.best
    data = small.to_json()
    assert set(data) == {"baseline", "best", "evaluations", "layout"}
    assert set(data["baseline"]) == set(data["best"]) == {"productivity", "strain", "cost"}  # type: ignore[arg-type]
    assert data["evaluations"] == 4
    layout = data["layout"]
    assert isinstance(layout, list) and len(layout) == 32
    assert all(set(item) == {"object", "slot", "x", "height"} for item in layout)


def test_the_search_is_the_same_for_a_seed_and_differs_for_another(small: LayoutStudy) -> None:
    again = layout_study(default_station(), **SMALL)  # type: ignore[arg-type]
    assert again.to_json() == small.to_json()
    other = layout_study(default_station(), **{**SMALL, "seed": 4})  # type: ignore[arg-type]
    assert other.to_json() != small.to_json()


@pytest.mark.slow
def test_the_search_gives_the_same_answer_on_one_or_two_workers(
    small: LayoutStudy, local_runners: dict[int, TaskRunner]
) -> None:
    for workers in (1, 2):
        spread = layout_study(default_station(), runner=local_runners[workers], **SMALL)  # type: ignore[arg-type]
        assert spread.to_json() == small.to_json()
        assert spread.batches == small.batches


def test_a_time_budget_stops_the_search_after_a_batch() -> None:
    study = layout_study(default_station(), **{**SMALL, "evaluations": 50, "time_budget": 0})  # type: ignore[arg-type]
    assert study.stopped_by == "time budget"
    assert study.evaluations == 2  # one batch of two, then the budget


def test_a_station_without_slots_has_no_layout_to_search() -> None:
    text = default_station_text_without_slots()
    with pytest.raises(ValueError, match="lists no slots"):
        layout_study(parse_station(text), **SMALL)  # type: ignore[arg-type]


def default_station_text_without_slots() -> str:
    """The bundled station with its objects where they are, and no slots."""
    station = default_station()
    data = station.model_dump(mode="json")
    data["rack"] = {"length": station.rack.length}
    for obj in data["objects"]:
        obj["slot"] = None
        obj["robot_can_pick"] = obj["robot_duration"] is not None
    return yaml.safe_dump(data)
