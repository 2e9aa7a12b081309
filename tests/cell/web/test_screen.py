"""The worker's and the supervisor's screens in a real headless Chromium."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from playwright.sync_api import TimeoutError as PlaywrightTimeout

from cokitting.cell.setup import cell_setup
from cokitting.execution import ExecutorEvent, Mode, WorkerChose, run_violations
from cokitting.model import Agent
from cokitting.station import Station
from cokitting.store import PressIgnoredNote, PressSource, RunStatus, RunStore

from .conftest import CellThread

#: Resolves when the page shows a new instruction to confirm, or that the run is over.
NEXT_INSTRUCTION = """previous => {
  const b = document.body.dataset;
  return ["finished", "fault"].includes(b.instruction) || (b.token !== "" && b.token !== previous);
}"""


#: Keeps every text the feedback line shows, in ``window.feedbackLog``.
FEEDBACK_LOG = """() => {
  window.feedbackLog = [];
  const line = document.getElementById("feedback");
  new MutationObserver(() => window.feedbackLog.push(line.textContent))
    .observe(line, { childList: true, characterData: true, subtree: true });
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
    setup = cell_setup(station, Mode.ONLINE, kits=2, press_guard=0.0, autostart=True)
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
    # a guard long enough for the presses below to come within it on a loaded machine
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=1.5, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store, speed=4.0) as cell:
        page.goto(cell.url + "/")
        page.wait_for_function(NEXT_INSTRUCTION, arg="")
        assert shown(page)[0] == "box"
        page.wait_for_timeout(1600)  # past the guard
        page.evaluate(FEEDBACK_LOG)
        page.keyboard.press("Space")
        page.keyboard.press("Space")  # a double press: it must not confirm the next pick
        page.dblclick("#done")
        page.wait_for_function("() => document.body.dataset.instruction === 'pick'")
        first_pick = page.inner_text("#object")
        page.wait_for_timeout(600)
        assert page.inner_text("#object") == first_pick  # still to be picked
        notes = store.load(cell.cell.coordinator.run_id or 0).notes
        events = [e.kind for e in notes]
        assert events.count(ExecutorEvent.BOX_CHANGE_DONE) == 1
        assert events.count(ExecutorEvent.HUMAN_PICK_DONE) == 0
        ignored = [n for n in notes if isinstance(n, PressIgnoredNote)]
        assert len(ignored) >= 3 and {n.source for n in ignored} == {PressSource.SCREEN}
        said = page.evaluate("() => window.feedbackLog")
        assert not [text for text in said if text]  # no "nothing to confirm" flash
        page.wait_for_timeout(1000)  # past the guard of the pick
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
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0, autostart=True)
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


def test_the_first_kit_starts_on_the_screens_start(
    page: Any, station: Station, tmp_path: Path
) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store) as cell:
        page.goto(cell.url + "/")
        page.wait_for_function("() => document.body.dataset.instruction === 'start'")
        assert page.inner_text("#done-label") == "START" and page.inner_text("#verb") == "Ready?"
        assert cell.cell.simulator is not None and cell.cell.simulator.picks_started == 0
        page.click("#done")
        page.wait_for_function("() => document.body.dataset.instruction === 'box'")
        assert page.inner_text("#done-label") == "DONE"
        assert page.inner_text("#kit") == "Kit 1 of 1"


def test_a_disconnected_screen_turns_done_off_and_says_why(
    page: Any, station: Station, tmp_path: Path
) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store) as cell:
        page.goto(cell.url + "/")
        page.wait_for_function(NEXT_INSTRUCTION, arg="")
        assert page.is_enabled("#done") and page.is_hidden("#offline")
    page.wait_for_selector("#offline", state="visible")  # the cell is gone
    assert page.is_disabled("#done")
    page.keyboard.press("Space")
    assert "disconnected" in page.inner_text("#feedback")
    banner = page.query_selector("#offline").bounding_box()
    feedback = page.query_selector("#feedback").bounding_box()
    height = page.viewport_size["height"]
    assert banner["y"] + banner["height"] <= feedback["y"] + 0.5  # above it, not over it
    assert feedback["y"] + feedback["height"] <= height  # and both in view


def test_the_highlight_stops_and_reduced_motion_has_none(
    page: Any, station: Station, tmp_path: Path
) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    animation = """() => {
      const style = getComputedStyle(document.querySelector("#rack #box.target rect"));
      return [style.animationName, style.animationIterationCount];
    }"""
    with CellThread(setup, station, store) as cell:
        page.goto(cell.url + "/")
        page.wait_for_selector("#rack #box.target")
        name, count = page.evaluate(animation)
        assert name == "pulse" and count != "infinite" and float(count) <= 8  # it stops
        page.emulate_media(reduced_motion="reduce")
        assert page.evaluate(animation)[0] == "none"  # the user's choice wins


def test_the_supervisors_gantt_is_drawn_in_the_page_from_the_plan(
    page: Any, station: Station, tmp_path: Path
) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store) as cell:
        pictures: list[str] = []
        page.on("request", lambda r: pictures.append(r.url) if "gantt.svg" in r.url else None)
        page.goto(cell.url + "/supervisor")
        page.wait_for_selector("#gantt svg rect.block.state-planned")
        page.wait_for_function("() => window.cokitGanttPaints.length >= 1")
        chart = cell.cell.coordinator.supervisor_view().chart
        planned = sorted({b.object for b in chart.blocks if b.state == "planned"})
        drawn = page.evaluate(
            "() => [...new Set([...document.querySelectorAll('#gantt rect.block.state-planned')]"
            ".map(r => r.dataset.object))].sort()"
        )
        assert drawn == planned
        paints = page.evaluate("() => window.cokitGanttPaints.length")
        assert cell.call(cell.cell.coordinator.press(PressSource.SCREEN)) == "accepted"
        page.wait_for_function("n => window.cokitGanttPaints.length > n", arg=paints)
        page.wait_for_selector("#gantt rect.block.state-done")  # the box change, done
        page.wait_for_function(
            "() => document.getElementById('link').textContent.startsWith('connected')"
        )
        assert pictures == []  # the server sent data, not pictures


LAYOUTS = {
    "phone-portrait": (390, 844),
    "phone-landscape": (844, 390),
    "tablet-portrait": (820, 1180),
    "tablet-landscape": (1180, 820),
}

#: Where the worker's screen puts its parts, and whether anything spills out of it.
WORKER_BOXES = """() => {
  const box = (id) => { const r = document.getElementById(id).getBoundingClientRect();
    return { left: r.left, right: r.right, top: r.top, bottom: r.bottom, width: r.width }; };
  return { done: box("done"), object: box("object"), verb: box("verb"), feedback: box("feedback"),
    progress: document.querySelector(".progress").getBoundingClientRect().width,
    scrollWidth: document.documentElement.scrollWidth };
}"""


def test_phone_and_tablet_layouts(
    page: Any, station: Station, tmp_path: Path, screens: Path
) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=0.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store) as cell:
        supervisor = page.context.new_page()
        supervisor.goto(cell.url + "/supervisor")
        page.goto(cell.url + "/")
        page.wait_for_function(NEXT_INSTRUCTION, arg="")
        page.click("#done")  # the box change: a pick is shown then
        page.wait_for_function("() => document.body.dataset.instruction !== 'box'")
        supervisor.wait_for_selector("#gantt svg")
        for name, (width, height) in LAYOUTS.items():
            page.set_viewport_size({"width": width, "height": height})
            page.wait_for_timeout(150)
            boxes = page.evaluate(WORKER_BOXES)
            assert boxes["scrollWidth"] <= width, name
            assert boxes["progress"] >= 0.25 * width, name  # the bar does not collapse
            for part in ("done", "verb", "feedback"):
                assert boxes[part]["top"] >= 0 and boxes[part]["bottom"] <= height, (name, part)
                assert boxes[part]["left"] >= 0 and boxes[part]["right"] <= width, (name, part)
            assert boxes["done"]["width"] >= 0.4 * width, name
            page.screenshot(path=str(screens / f"worker-{name}.png"))
            supervisor.set_viewport_size({"width": width, "height": height})
            supervisor.wait_for_timeout(150)
            wide = supervisor.evaluate("() => document.documentElement.scrollWidth")
            assert wide <= width, f"the supervisor's page overflows in {name}"
            supervisor.screenshot(path=str(screens / f"supervisor-{name}.png"), full_page=True)
        supervisor.close()
    assert len(list(screens.glob("*-portrait.png"))) >= 4


def said(supervisor: Any, verb: str) -> str:
    """The object of the worker's say ``verb`` once the supervisor's event list shows it (the
    button's object may change between reading and clicking it: the list says which)."""
    text = f"the worker {verb} "
    supervisor.wait_for_function(
        "text => document.getElementById('events').textContent.includes(text)", arg=text
    )
    events = supervisor.inner_text("#events")
    found = re.search(re.escape(text) + r"(\S+)", events)
    assert found is not None, events
    return found.group(1)


def clicked(page: Any, selector: str) -> bool:
    """Click ``selector`` if it can be clicked within a second: a button read as shown may
    be hidden or disabled by the next view before the click lands."""
    try:
        page.click(selector, timeout=1000)
    except PlaywrightTimeout:
        return False
    return True


def test_the_workers_say_on_the_screen(page: Any, station: Station, tmp_path: Path) -> None:
    """ "Robot, take it" gives the pick shown to the robot; "I'll take it" takes the robot's
    next one: each re-plans at once, and is in the store and the supervisor's events."""
    setup = cell_setup(station, Mode.ONLINE, kits=2, press_guard=0.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with CellThread(setup, station, store, speed=0.5) as cell:
        supervisor = page.context.new_page()
        supervisor.goto(cell.url + "/supervisor")
        page.goto(cell.url + "/")
        chosen: dict[str, str] = {}
        token = ""
        while len(chosen) < 2:
            page.wait_for_function(NEXT_INSTRUCTION, arg=token)
            instruction, token, _ = shown(page)
            assert instruction not in ("finished", "fault"), "no say was offered"
            # "I'll take it" first: the robot's next pick is offered only until it starts,
            # and a kit may have none left once the robot has been given a pick.
            if "human" not in chosen and page.is_visible("#take"):
                taken = page.inner_text("#take").removeprefix("I'll take ")
                if not clicked(page, "#take"):  # the robot started the pick meanwhile
                    token = ""
                    continue
                page.wait_for_function(
                    "t => { const b = document.getElementById('take');"
                    " return b.hidden || b.textContent !== `I'll take ${t}`; }",
                    arg=taken,
                )
                chosen["human"] = said(supervisor, "took")
                token = ""  # the pick shown may stay: look again at once
                continue
            if "robot" not in chosen and page.is_visible("#give"):
                given = page.inner_text("#object")
                if not clicked(page, "#give"):  # the screen changed meanwhile
                    token = ""
                    continue
                page.wait_for_function(
                    "o => document.getElementById('object').textContent !== o "
                    "|| document.body.dataset.instruction !== 'pick'",
                    arg=given,
                )
                chosen["robot"] = said(supervisor, "gave")
                continue
            if not clicked(page, "#done"):  # not to be pressed now: look again
                token = ""
        supervisor.close()
        run_id = cell.cell.coordinator.run_id or 0
    stored = store.load(run_id)
    decisions = {
        (r.event.object, r.event.agent.value)
        for r in stored.inputs
        if isinstance(r.event, WorkerChose)
    }
    assert decisions == {(chosen["robot"], "robot"), (chosen["human"], "human")}
    causes = [p.cause.value for p in stored.plans]
    assert causes.count("worker_choice") == 2
