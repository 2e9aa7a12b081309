"""The worker's and the supervisor's screens in a real headless Chromium."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from cokitting.cell.setup import cell_setup
from cokitting.execution import ExecutorEvent, Mode, run_violations
from cokitting.model import Agent
from cokitting.station import Station
from cokitting.store import PressSource, RunStatus, RunStore

from .conftest import CellThread

#: Resolves when the page shows a new instruction to confirm, or that the run is over.
NEXT_INSTRUCTION = """previous => {
  const b = document.body.dataset;
  return ["finished", "fault"].includes(b.instruction) || (b.token !== "" && b.token !== previous);
}"""


def shown(page: Any) -> tuple[str, str, str | None]:
    """What the page shows: its instruction, its token and the highlighted slot."""
    data = page.evaluate("() => ({...document.body.dataset})")
    target = page.query_selector("#rack .slot.target")
    return (
        data["instruction"],
        data["token"],
        target.get_attribute("data-object") if target else None,
    )


def test_a_whole_run_done_by_clicking_done(page: Any, station: Station, tmp_path: Path) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=2, press_guard=0.0)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store, speed=4.0) as cell:
        supervisor = page.context.new_page()
        supervisor.goto(cell.url + "/supervisor")
        page.goto(cell.url + "/")
        page.wait_for_selector("#rack .slot")
        confirmed: list[tuple[str, str | None]] = []
        token = ""
        while True:
            page.wait_for_function(NEXT_INSTRUCTION, arg=token)
            instruction, token, target = shown(page)
            if instruction in ("finished", "fault"):
                break
            human = cell.cell.coordinator.snapshot().human  # what the worker was told
            assert human is not None and str(human.token) == token
            if instruction == "pick":
                assert page.inner_text("#object") == human.object
                assert target == human.object  # its place is highlighted on the rack
                assert page.inner_text("#verb") == "Pick"
            else:
                assert instruction == "box" and human.object is None
                assert target is None
                assert page.query_selector("#rack #box.target") is not None  # the box is
            if len(confirmed) == 3:
                supervisor.wait_for_selector("#indices tr.current")  # the kit so far
            confirmed.append((instruction, human.object))
            page.click("#done")
        assert instruction == "finished"
        assert (
            page.inner_text("#progress-text")
            == f"{len(setup.kits[-1].ids)} of {len(setup.kits[-1].ids)} objects"
        )
        supervisor.wait_for_function(
            "n => document.querySelectorAll('#indices tbody tr').length === n", arg=len(setup.kits)
        )
        assert supervisor.inner_text("#Lambda") != "–"
        supervisor.wait_for_selector("#gantt svg")
        supervisor.close()
        run_id = cell.cell.coordinator.run_id
    stored = store.load(run_id or 0)
    assert stored.summary.status == RunStatus.FINISHED
    assert run_violations(list(stored.kits)) == []
    assert [o for kind, o in confirmed if kind == "pick"] == [
        p.object for p in stored.picks if p.agent == Agent.HUMAN
    ]
    assert [kind for kind, _ in confirmed].count("box") == len(setup.kits)


def test_done_on_the_keyboard_and_a_double_press(
    page: Any, station: Station, tmp_path: Path
) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.4)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store, speed=4.0) as cell:
        page.goto(cell.url + "/")
        page.wait_for_function(NEXT_INSTRUCTION, arg="")
        assert shown(page)[0] == "box"
        page.wait_for_timeout(500)  # past the guard
        page.keyboard.press("Space")
        page.keyboard.press("Space")  # a double press: it must not confirm the next pick
        page.dblclick("#done")
        page.wait_for_function("() => document.body.dataset.instruction === 'pick'")
        first_pick = page.inner_text("#object")
        page.wait_for_timeout(600)
        assert page.inner_text("#object") == first_pick  # still to be picked
        events = [e.kind for e in store.load(cell.cell.coordinator.run_id or 0).notes]
        assert events.count(ExecutorEvent.BOX_CHANGE_DONE) == 1
        assert events.count(ExecutorEvent.HUMAN_PICK_DONE) == 0
        page.keyboard.press("Enter")
        page.wait_for_function(
            "o => document.body.dataset.instruction !== 'pick' || "
            "document.getElementById('object').textContent !== o",
            arg=first_pick,
        )
        assert cell.call(cell.cell.coordinator.press(PressSource.SCREEN, -1)) != "accepted"


def test_the_screen_says_when_the_robot_is_offline(
    page: Any, station: Station, tmp_path: Path
) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store, speed=4.0) as cell:
        page.goto(cell.url + "/")
        page.wait_for_selector("#robot.idle, #robot.picking")
        simulator = cell.cell.simulator
        assert simulator is not None
        cell.call(_stop_answering(simulator))
        page.wait_for_selector("#robot.offline")
        assert "offline" in page.inner_text("#message")
        supervisor = page.context.new_page()
        supervisor.goto(cell.url + "/supervisor")
        supervisor.wait_for_function(
            "() => document.getElementById('link').textContent.includes('down: link down')"
        )
        assert "no answer" in supervisor.inner_text("#link")  # why, for the supervisor
        supervisor.close()
        cell.call(_resume_answering(simulator))
        page.wait_for_selector("#robot.idle, #robot.picking")


async def _stop_answering(simulator: Any) -> None:
    simulator.stop_answering()


async def _resume_answering(simulator: Any) -> None:
    simulator.resume_answering()
