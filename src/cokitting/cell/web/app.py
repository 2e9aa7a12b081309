"""The cell's web screens, served by the coordinator: the worker's and the supervisor's.

Pages are static; their content comes as JSON views pushed by server-sent events when they
change (``/api/events`` for the worker; ``/api/supervisor/events`` for the supervisor, with
the robot link on its own event), so a change reaches the screen as soon as the coordinator
makes it, without polling. The supervisor's Gantt chart is drawn in the page from the
view's data. The worker's "done" is a POST naming the token of the instruction it confirms;
their say over a pick (``/api/choose``) and the supervisor's answer about a robot pick
(``/api/supervisor/resolve``) are POSTs too.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Mapping
from importlib import resources
from typing import Any

from fastapi import FastAPI
from fastapi.responses import HTMLResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict

from cokitting.cell.coordinator import Coordinator
from cokitting.cell.hub import Hub
from cokitting.cell.rack import rack_svg
from cokitting.cell.views import LinkView, SupervisorView, WorkerView
from cokitting.model import Agent
from cokitting.store import PressResult, PressSource

#: A comment line this often keeps proxies and the browser from closing an idle stream.
KEEP_ALIVE_SECONDS = 15.0
#: How soon a browser whose stream broke (a coordinator restarted) asks again [ms].
RECONNECT_MS = 300
_STATIC = resources.files("cokitting.cell.web") / "static"


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class DonePress(_Body):
    """The worker's press: the token of the instruction on the screen when it was pressed."""

    token: int | None = None


class DoneAnswer(BaseModel):
    result: PressResult


class Choice(_Body):
    """The worker's say: ``object`` is to be picked by ``agent``."""

    object: str
    agent: Agent


class Resolution(_Body):
    """The supervisor's answer: the robot's pick of ``job`` is in the box, or not."""

    job: int
    placed: bool


class Answer(BaseModel):
    """Whether it was taken: ``problem`` says why not ("" when it was)."""

    problem: str


def _page(name: str) -> HTMLResponse:
    return HTMLResponse((_STATIC / name).read_text(encoding="utf-8"))


def create_app(cell: Coordinator) -> FastAPI:
    """The web application of one coordinator."""
    app = FastAPI(title="CoKitting cell", docs_url=None, redoc_url=None)
    app.mount("/static", StaticFiles(directory=str(_STATIC)), name="static")
    rack = rack_svg(cell.setup.rack)

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def worker_page() -> HTMLResponse:
        return _page("worker.html")

    @app.get("/supervisor", response_class=HTMLResponse, include_in_schema=False)
    async def supervisor_page() -> HTMLResponse:
        return _page("supervisor.html")

    @app.get("/api/state")
    async def state() -> WorkerView:
        return cell.worker_views.value

    @app.get("/api/supervisor")
    async def supervisor() -> SupervisorView:
        return cell.supervisor_view()

    @app.get("/api/link")
    async def link() -> LinkView:
        return cell.link_views.value

    @app.get("/api/rack.svg")
    async def rack_drawing() -> Response:
        return Response(rack, media_type="image/svg+xml")

    @app.get("/api/gantt.svg")
    async def gantt() -> Response:
        """The chart drawn on the server, for reports and tools (the page draws its own)."""
        return Response(
            await cell.gantt_svg(),
            media_type="image/svg+xml",
            headers={"Cache-Control": "no-store"},
        )

    @app.post("/api/done")
    async def done(press: DonePress) -> DoneAnswer:
        return DoneAnswer(result=await cell.press(PressSource.SCREEN, press.token))

    @app.post("/api/choose")
    async def choose(choice: Choice) -> Answer:
        return Answer(problem=await cell.choose(choice.object, choice.agent))

    @app.post("/api/supervisor/resolve")
    async def resolve(resolution: Resolution) -> Answer:
        return Answer(problem=await cell.resolve(resolution.job, resolution.placed))

    @app.get("/api/events")
    async def worker_events() -> StreamingResponse:
        return _event_stream({"message": cell.worker_views})

    @app.get("/api/supervisor/events")
    async def supervisor_events() -> StreamingResponse:
        return _event_stream({"supervisor": cell.supervisor_views, "link": cell.link_views})

    return app


def _event_stream(hubs: Mapping[str, Hub[Any]]) -> StreamingResponse:
    """Server-sent events: one event of JSON per change of each hub's view, named by its
    key ("message" is the browser's unnamed event)."""

    async def stream() -> AsyncIterator[str]:
        yield f"retry: {RECONNECT_MS}\n\n"
        seen = dict.fromkeys(hubs, -1)
        while True:
            waits = {
                asyncio.ensure_future(hub.next_after(seen[name], KEEP_ALIVE_SECONDS)): name
                for name, hub in hubs.items()
            }
            try:
                done, _ = await asyncio.wait(waits, return_when=asyncio.FIRST_COMPLETED)
            finally:
                for task in waits:
                    task.cancel()
            changes = [(waits[task], task.result()) for task in done]
            if all(change is None for _, change in changes):
                yield ": keep-alive\n\n"
            for name, change in changes:
                if change is None:
                    continue
                version, view = change
                seen[name] = version
                named = "" if name == "message" else f"event: {name}\n"
                yield f"{named}data: {view.model_dump_json()}\n\n"

    return StreamingResponse(
        stream(),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
    )
