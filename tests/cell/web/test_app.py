"""The web application over HTTP: pages, views, the "done" press and the event stream."""

from __future__ import annotations

import json
import time
from pathlib import Path

import httpx
import pytest

from cokitting.cell.setup import cell_setup
from cokitting.cell.views import LinkView, SupervisorView, WorkerView
from cokitting.execution import Mode
from cokitting.station import Station
from cokitting.store import RunStore

from .conftest import CellThread


@pytest.mark.slow
def test_pages_views_and_presses(station: Station, tmp_path: Path) -> None:
    setup = cell_setup(station, Mode.ONLINE, kits=1, press_guard=60.0, autostart=True)
    store = RunStore(f"sqlite:///{tmp_path / 'runs.db'}")
    with (
        CellThread(setup, station, store, speed=4.0) as cell,
        httpx.Client(base_url=cell.url, timeout=10) as client,
    ):
        worker = client.get("/")
        assert worker.status_code == 200
        assert 'id="done"' in worker.text
        assert client.get("/supervisor").status_code == 200
        assert client.get("/static/cell.css").headers["content-type"].startswith("text/css")
        rack = client.get("/api/rack.svg")
        assert rack.headers["content-type"] == "image/svg+xml"
        for obj in station.objects:
            assert f'id="slot-{obj.id}"' in rack.text
        view = WorkerView.model_validate(client.get("/api/state").json())
        assert view.kits == 1
        deadline = time.monotonic() + 60  # the first plan comes after the screens are up
        while view.token is None and time.monotonic() < deadline:
            time.sleep(0.05)
            view = WorkerView.model_validate(client.get("/api/state").json())
        SupervisorView.model_validate(client.get("/api/supervisor").json())
        # drawn in a process of its own, at a lower priority: the first is slow on a loaded machine
        assert client.get("/api/gantt.svg", timeout=120).text.startswith("<svg")

        assert client.post("/api/done", json={"token": "soon"}).status_code == 422
        assert client.post("/api/done", json={"token": 1, "extra": 2}).status_code == 422
        assert client.post("/api/done", content=b"not json").status_code == 422
        answer = client.post("/api/done", json={"token": view.token})
        assert answer.status_code == 200, answer.text
        assert answer.json()["result"] in ("too_soon", "nothing_to_confirm")
        assert client.post("/api/done", json={}).status_code == 422  # a press names its token

        with client.stream("GET", "/api/events") as events:
            assert events.headers["content-type"].startswith("text/event-stream")
            for line in events.iter_lines():
                if line.startswith("data: "):
                    pushed = WorkerView.model_validate(json.loads(line.removeprefix("data: ")))
                    assert pushed.run == cell.cell.coordinator.run_id
                    break
        with client.stream("GET", "/api/supervisor/events") as events:
            named: dict[str, str] = {}
            kind = ""
            for line in events.iter_lines():
                if line.startswith("event: "):
                    kind = line.removeprefix("event: ")
                elif line.startswith("data: "):
                    named[kind] = line.removeprefix("data: ")
                if {"supervisor", "link"} <= set(named):
                    break
            pushed_sv = SupervisorView.model_validate_json(named["supervisor"])
            assert pushed_sv.station == station.name and pushed_sv.chart.blocks
            assert LinkView.model_validate_json(named["link"]).connected
        assert LinkView.model_validate(client.get("/api/link").json()).connected
