"""The browser harness: the whole cell served from a thread, and Debian's headless Chromium.

Chromium is driven by Playwright (the Python package) at ``/usr/bin/chromium``, never a
browser Playwright downloads; `make test` installs it. The tests are skipped, with the
reason, where it is missing. Screenshots of the screens in each layout are the tests'
artefacts, under ``out/test-artefacts/screens`` (ignored by git; the folder is printed at
the end of the session).
"""

from __future__ import annotations

import asyncio
import os
import tempfile
import threading
from collections.abc import Coroutine, Iterator
from concurrent.futures import Future
from pathlib import Path
from typing import Any, TypeVar

import pytest
from playwright.sync_api import sync_playwright

from cokitting.cell.driver import DriverTiming
from cokitting.cell.runner import CellOptions, EmbeddedRobot, LiveCell
from cokitting.cell.setup import CellSetup, reachable
from cokitting.execution import SolverPlanner
from cokitting.station import Station
from cokitting.store import RunStore

CHROMIUM = Path("/usr/bin/chromium")
#: The flags every launch uses: headless, and nothing that reaches for the network.
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
#: Seconds a browser step may wait for the page before the test fails.
PAGE_TIMEOUT_MS = 15_000
#: Where the screenshots go.
SCREENS = Path(__file__).parents[3] / "out" / "test-artefacts" / "screens"

T = TypeVar("T")


class CellThread:
    """A `LiveCell` (coordinator, web server, simulated robot) on its own event loop."""

    def __init__(
        self, setup: CellSetup, station: Station, store: RunStore, speed: float = 4.0
    ) -> None:
        options = CellOptions(
            robot=EmbeddedRobot(reachable(station), station.rack.length, speed, 0.05),
            port=0,
            timing=DriverTiming(heartbeat=0.1, timeout=1.0, reconnect_min=0.05),
        )
        self.cell = LiveCell(setup, options, store, SolverPlanner("cpsat", 2.0))
        self.store = store
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._ready = threading.Event()
        self._failure: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="live-cell", daemon=True)

    def __enter__(self) -> CellThread:
        self._thread.start()
        self._ready.wait(30)
        if self._failure is not None:
            raise self._failure
        return self

    def __exit__(self, *_: object) -> None:
        if self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(30)

    @property
    def url(self) -> str:
        return self.cell.url

    def call(self, coroutine: Coroutine[Any, Any, T]) -> T:
        """Run ``coroutine`` on the cell's loop and wait for its result."""
        assert self._loop is not None
        future: Future[T] = asyncio.run_coroutine_threadsafe(coroutine, self._loop)
        return future.result(30)

    def _run(self) -> None:
        asyncio.run(self._main())

    async def _main(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        try:
            await self.cell.start()
        except BaseException as exc:
            self._failure = exc
            self._ready.set()
            raise
        self._ready.set()
        try:
            await self._stop.wait()
        finally:
            await self.cell.close()


@pytest.fixture(scope="module")
def browser_context() -> Iterator[Any]:
    """One headless Chromium per test module, with a fresh user data dir."""
    if not CHROMIUM.exists():
        reason = f"{CHROMIUM} is missing: `make test` installs Debian's chromium as root"
        if os.environ.get("CI"):
            pytest.fail(f"CI must test the worker's screen in a browser: {reason}")
        pytest.skip(reason)
    with tempfile.TemporaryDirectory(prefix="cokit-chromium-") as profile, sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            profile,
            executable_path=str(CHROMIUM),
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1280, "height": 800},
        )
        context.set_default_timeout(PAGE_TIMEOUT_MS)
        try:
            yield context
        finally:
            context.close()


@pytest.fixture
def page(browser_context: Any) -> Iterator[Any]:
    page = browser_context.new_page()
    try:
        yield page
    finally:
        page.close()


@pytest.fixture(scope="session")
def screens() -> Path:
    """The folder of the screenshots (made on first use)."""
    SCREENS.mkdir(parents=True, exist_ok=True)
    return SCREENS


def pytest_terminal_summary(terminalreporter: Any) -> None:
    if SCREENS.is_dir() and any(SCREENS.iterdir()):
        terminalreporter.write_line(f"screenshots of the cell's screens: {SCREENS}")
