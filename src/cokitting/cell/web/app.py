"""The cell's web screens, served by the coordinator: the worker's and the supervisor's.

Pages are static; their content comes as JSON views pushed by server-sent events
(``/api/events`` for the worker, ``/api/supervisor/events`` for the supervisor), so a
change reaches the screen as soon as the coordinator makes it, without polling. The
worker's "done" is a POST naming the token of the instruction it confirms.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from importlib import resources

from fastapi import FastAPI
from fastapi.responses import HTMLResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict

from cokitting.cell.coordinator import Coordinator
from cokitting.cell.rack import rack_svg
from cokitting.cell.views import SupervisorView, WorkerView
from cokitting.store import PressResult, PressSource

#: A comment line this often keeps proxies and the browser from closing an idle stream.
KEEP_ALIVE_SECONDS = 15.0
_STATIC = resources.files("cokitting.cell.web") / "static"


class DonePress(BaseModel):
    """The worker's press: the token of the instruction on the screen when it was pressed."""

    model_config = ConfigDict(extra="forbid")

    token: int | None = None


class DoneAnswer(BaseModel):
    result: PressResult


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

    @app.get("/api/rack.svg")
    async def rack_drawing() -> Response:
        return Response(rack, media_type="image/svg+xml")

    @app.get("/api/gantt.svg")
    async def gantt() -> Response:
        return Response(
            await cell.gantt_svg(),
            media_type="image/svg+xml",
            headers={"Cache-Control": "no-store"},
        )

    @app.post("/api/done")
    async def done(press: DonePress) -> DoneAnswer:
        return DoneAnswer(result=await cell.press(PressSource.SCREEN, press.token))

    @app.get("/api/events")
    async def worker_events() -> StreamingResponse:
        return _event_stream(cell, lambda view: view.model_dump_json())

    @app.get("/api/supervisor/events")
    async def supervisor_events() -> StreamingResponse:
        return _event_stream(cell, lambda _view: cell.supervisor_view().model_dump_json())

    return app


def _event_stream(cell: Coordinator, render: Callable[[WorkerView], str]) -> StreamingResponse:
    """Server-sent events: one ``data`` line of JSON per change of the worker's view."""

    async def stream() -> AsyncIterator[str]:
        seen = -1
        while True:
            change = await cell.worker_views.next_after(seen, KEEP_ALIVE_SECONDS)
            if change is None:
                yield ": keep-alive\n\n"
                continue
            seen, view = change
            yield f"id: {seen}\ndata: {render(view)}\n\n"

    return StreamingResponse(
        stream(),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
    )
