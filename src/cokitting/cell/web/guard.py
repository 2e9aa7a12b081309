"""What keeps the cell's web port from being turned against the worker.

Whoever reaches the port can press DONE, so the port answers only requests that name one of
the cell's own host names (`allowed_hosts`: a page of another site, DNS-rebound to the
cell's address, names its own host and is refused), presses only from the cell's own pages
(`OriginCheck`), bodies only of a few kB (FastAPI's ``max_body_size``, counted while the
body is read), and slow work only a few requests at a time, refusing with 503 beyond a
short queue (`Gate`), so that no number of viewers slows the coordinator.
"""

from __future__ import annotations

import asyncio
import socket
from collections.abc import AsyncIterator, Iterable
from contextlib import asynccontextmanager
from dataclasses import dataclass, field

from starlette._utils import parse_host_header
from starlette.datastructures import Headers
from starlette.exceptions import HTTPException
from starlette.responses import PlainTextResponse
from starlette.types import ASGIApp, Receive, Scope, Send

#: The largest request body the cell takes [bytes]: its payloads are a few dozen.
MAX_BODY_BYTES = 4096
#: The names of this machine's loopback, always allowed.
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "::1")
#: Addresses that mean "every interface": not a name a browser sends.
WILDCARD_HOSTS = ("", "0.0.0.0", "::")
#: How many server-sent event streams the port serves at once (each screen holds one).
MAX_STREAMS = 64
#: How many server-side charts are drawn at once, and how many requests may wait for one.
CHART_RUNNING = 1
CHART_WAITING = 8
#: How long a chart drawn on the server is served again to whoever asks [s].
CHART_FRESH_SECONDS = 2.0
#: What a refused request is told to wait before asking again [s].
RETRY_AFTER_SECONDS = 1


@dataclass(frozen=True)
class WebAccess:
    """Who may use the cell's screens: the host names requests must name (besides the
    loopback's and the served address), and the body limit."""

    host: str = "127.0.0.1"
    extra_hosts: tuple[str, ...] = ()
    max_body_bytes: int = MAX_BODY_BYTES
    hosts: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "hosts", allowed_hosts(self.host, self.extra_hosts))


def allowed_hosts(host: str, extra: Iterable[str] = ()) -> tuple[str, ...]:
    """The host names a request may name: the loopback's, the address served (or, when
    every interface is served, this machine's name), and ``extra``."""
    names = [*LOOPBACK_HOSTS]
    names.append(socket.gethostname() if host in WILDCARD_HOSTS else host)
    names.extend(extra)
    return tuple(dict.fromkeys(name.strip().strip("[]").lower() for name in names if name))


class OriginCheck:
    """A request that changes something (not GET or HEAD) and says where its page came from
    (``Origin``, which every browser sends with a cross-site POST) is refused unless that
    page is one of the cell's own hosts."""

    def __init__(self, app: ASGIApp, hosts: Iterable[str]) -> None:
        self.app = app
        self.hosts = frozenset(hosts)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http" and scope["method"] not in ("GET", "HEAD"):
            origin = Headers(scope=scope).get("origin")
            if origin is not None and _origin_host(origin) not in self.hosts:
                response = PlainTextResponse("Forbidden origin", status_code=403)
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)


def _origin_host(origin: str) -> str | None:
    scheme, _, rest = origin.partition("://")
    if scheme not in ("http", "https") or not rest:
        return None
    parsed = parse_host_header(rest)
    return None if parsed is None else parsed.host.lower().strip("[]")


class Busy(HTTPException):
    """Too many requests of this kind at once: 503, ask again in a second."""

    def __init__(self, what: str) -> None:
        super().__init__(
            status_code=503,
            detail=f"too many {what} at once: try again",
            headers={"Retry-After": str(RETRY_AFTER_SECONDS)},
        )


class Gate:
    """At most ``running`` requests of a kind inside at once and ``waiting`` more queued;
    one more is refused (`Busy`) at once, without waiting."""

    def __init__(self, what: str, running: int, waiting: int = 0) -> None:
        self.what = what
        self.limit = running + waiting
        self.inside = 0
        self._running = asyncio.Semaphore(running)

    @property
    def full(self) -> bool:
        return self.inside >= self.limit

    @asynccontextmanager
    async def enter(self) -> AsyncIterator[None]:
        if self.full:
            raise Busy(self.what)
        self.inside += 1
        try:
            async with self._running:
                yield
        finally:
            self.inside -= 1
