"""The cell's web screens, served by the coordinator: the worker's and the supervisor's.

Pages are static; their content comes as JSON views pushed by server-sent events when they
change (``/api/events`` for the worker; ``/api/supervisor/events`` for the supervisor, with
the robot link on its own event), so a change reaches the screen as soon as the coordinator
makes it, without polling. The supervisor's Gantt chart is drawn in the page from the
view's data. The worker's "done" is a POST naming the token of the instruction it confirms;
their say over a pick (``/api/choose``) and the supervisor's answer about a robot pick
(``/api/supervisor/resolve``) are POSTs too.

The port is guarded (`guard`): only the cell's own host names, presses only from its own
pages, bodies of a few kB, strict payloads (a field of the wrong type, an unknown field, a
number out of range or not finite is a 422 naming the field, never echoing what was sent),
a bounded number of event streams, and the server-side chart drawn in a process of its own
(`charts`), so that viewers never slow the coordinator.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Mapping
from importlib import resources
from typing import Annotated, Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt, StrictStr
from starlette.middleware.trustedhost import TrustedHostMiddleware

from cokitting.cell.coordinator import Coordinator
from cokitting.cell.hub import Hub
from cokitting.cell.protocol import MAX_INT
from cokitting.cell.rack import rack_svg
from cokitting.cell.views import LinkView, SupervisorView, WorkerView
from cokitting.cell.web.charts import ChartDrawer
from cokitting.cell.web.guard import MAX_STREAMS, Busy, Gate, OriginCheck, WebAccess
from cokitting.model import Agent
from cokitting.store import PressResult, PressSource

#: A comment line this often keeps proxies and the browser from closing an idle stream.
KEEP_ALIVE_SECONDS = 15.0
#: How soon a browser whose stream broke (a coordinator restarted) asks again [ms].
RECONNECT_MS = 300
#: The longest object id a payload may name.
MAX_OBJECT_ID = 64
_STATIC = resources.files("cokitting.cell.web") / "static"

Token = Annotated[StrictInt, Field(ge=0, le=MAX_INT)]
Job = Annotated[StrictInt, Field(ge=1, le=MAX_INT)]
ObjectId = Annotated[StrictStr, Field(min_length=1, max_length=MAX_OBJECT_ID)]


class _Body(BaseModel):
    """A request's payload: known fields only, each of its own type (no coercion)."""

    model_config = ConfigDict(extra="forbid")


class DonePress(_Body):
    """The worker's press: the token of the instruction on the screen when it was pressed
    (a press without one could confirm whatever is shown next)."""

    token: Token


class DoneAnswer(BaseModel):
    result: PressResult


class Choice(_Body):
    """The worker's say: ``object`` is to be picked by ``agent``."""

    object: ObjectId
    agent: Agent


class Resolution(_Body):
    """The supervisor's answer: the robot's pick of ``job`` is in the box, or not."""

    job: Job
    placed: StrictBool


class Answer(BaseModel):
    """Whether it was taken: ``problem`` says why not ("" when it was)."""

    problem: str


_FIELDS = frozenset(
    name for model in (DonePress, Choice, Resolution) for name in model.model_fields
)


def _problems(error: RequestValidationError) -> list[dict[str, Any]]:
    """What was wrong with a payload, by field, without what was sent (an unknown field is
    not named: its name is the sender's)."""
    problems = []
    for e in error.errors()[:10]:
        loc = [part for part in e["loc"] if part == "body" or part in _FIELDS]
        message = "unknown field" if e["type"] == "extra_forbidden" else e["msg"]
        problems.append({"loc": loc, "msg": message})
    return problems


def _page(name: str) -> HTMLResponse:
    return HTMLResponse((_STATIC / name).read_text(encoding="utf-8"))


def create_app(
    cell: Coordinator, access: WebAccess | None = None, charts: ChartDrawer | None = None
) -> FastAPI:
    """The web application of one coordinator, open to ``access`` (the loopback only by
    default); ``charts`` draws the server-side chart (its owner closes it)."""
    access = access or WebAccess()
    charts = charts or ChartDrawer()
    app = FastAPI(
        title="CoKitting cell",
        docs_url=None,
        redoc_url=None,
        openapi_url=None,
        max_body_size=access.max_body_bytes,
    )
    app.add_middleware(OriginCheck, hosts=access.hosts)
    app.add_middleware(TrustedHostMiddleware, allowed_hosts=access.hosts, www_redirect=False)
    app.mount("/static", StaticFiles(directory=str(_STATIC)), name="static")
    rack = rack_svg(cell.setup.rack)
    objects = frozenset(o.id for kit in cell.setup.kits for o in kit.objects)
    streams = Gate("event streams", MAX_STREAMS)

    @app.exception_handler(RequestValidationError)
    async def invalid(_request: Request, error: RequestValidationError) -> JSONResponse:
        return JSONResponse({"detail": _problems(error)}, status_code=422)

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def worker_page() -> HTMLResponse:
        return _page("worker.html")

    @app.get("/supervisor", response_class=HTMLResponse, include_in_schema=False)
    async def supervisor_page() -> HTMLResponse:
        return _page("supervisor.html")

    # The views as last pushed, encoded once for every request (none is made per request).
    @app.get("/api/state", response_model=WorkerView)
    async def state() -> Response:
        return _json(cell.worker_views)

    @app.get("/api/supervisor", response_model=SupervisorView)
    async def supervisor() -> Response:
        return _json(cell.supervisor_views)

    @app.get("/api/link", response_model=LinkView)
    async def link() -> Response:
        return _json(cell.link_views)

    @app.get("/api/rack.svg")
    async def rack_drawing() -> Response:
        return Response(rack, media_type="image/svg+xml")

    @app.get("/api/gantt.svg")
    async def gantt() -> Response:
        """The chart drawn on the server, for reports and tools (the page draws its own)."""
        return Response(
            await charts.svg(cell.snapshot),
            media_type="image/svg+xml",
            headers={"Cache-Control": "no-store"},
        )

    @app.post("/api/done")
    async def done(press: DonePress) -> DoneAnswer:
        return DoneAnswer(result=await cell.press(PressSource.SCREEN, press.token))

    @app.post("/api/choose")
    async def choose(choice: Choice) -> Answer:
        if choice.object not in objects:
            problem = {"type": "value_error", "loc": ("body", "object"), "input": None}
            raise RequestValidationError([{**problem, "msg": "not an object of this station"}])
        return Answer(problem=await cell.choose(choice.object, choice.agent))

    @app.post("/api/supervisor/resolve")
    async def resolve(resolution: Resolution) -> Answer:
        return Answer(problem=await cell.resolve(resolution.job, resolution.placed))

    @app.get("/api/events")
    async def worker_events() -> StreamingResponse:
        return _event_stream(streams, {"message": cell.worker_views})

    @app.get("/api/supervisor/events")
    async def supervisor_events() -> StreamingResponse:
        hubs: dict[str, Hub[Any]] = {
            "supervisor": cell.supervisor_views,
            "link": cell.link_views,
        }
        return _event_stream(streams, hubs)

    return app


def _json(hub: Hub[Any]) -> Response:
    return Response(hub.encoded(), media_type="application/json")


def _event_stream(streams: Gate, hubs: Mapping[str, Hub[Any]]) -> StreamingResponse:
    """Server-sent events: one event of JSON per change of each hub's view, named by its
    key ("message" is the browser's unnamed event). At most `MAX_STREAMS` at once (a 503
    beyond); each view is encoded once, however many streams send it."""
    if streams.full:
        raise Busy(streams.what)

    async def stream() -> AsyncIterator[str]:
        if streams.full:  # filled meanwhile: the browser asks again after its retry
            return
        async with streams.enter():
            async for chunk in _events(hubs):
                yield chunk

    return StreamingResponse(
        stream(),
        media_type="text/event-stream",
        headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"},
    )


async def _events(hubs: Mapping[str, Hub[Any]]) -> AsyncIterator[str]:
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
            version, _view = change
            seen[name] = version
            named = "" if name == "message" else f"event: {name}\n"
            yield f"{named}data: {hubs[name].encoded()}\n\n"
