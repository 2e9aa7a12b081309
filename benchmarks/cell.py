"""The live cell's targets: presses, the supervisor's chart, a restart, the screens' CPU, reports.

Runs `cokit cell` on the bundled station with the robot simulator, opens the screens in
Debian's headless Chromium (Playwright) and plays the worker: each instruction is confirmed
by a click on "done" once the press guard has passed.

* Press to next instruction painted (target p95 <= 150 ms), with the worker's screen alone
  and with the supervisor's open: in the page, from the click to the first frame painted
  after the view that replaces the confirmed instruction arrived, re-planning included.
* The same with 40 viewers on the web port (a process of their own): half fetch the
  server-side chart (``/api/gantt.svg``) back to back, waiting only when told to (503,
  Retry-After), half hold the supervisor's event stream; against no viewers, side by side.
* The supervisor's Gantt chart after a new plan (target <= 100 ms): from the moment the
  plan is made (its time on the run's clock plus its solve time) to the first frame painted
  with it, the page drawing the chart from the plan's data.
* A restart of the coordinator (``kill -9`` mid-kit, then `cokit cell` again on the same
  port) back to the worker's instruction on the open screen (target <= 3 s), and what it is
  made of: the imports, the store, the replay of the run.
* Chromium's CPU over 10 s on an idle instruction (the highlight pulses a few times and
  stops), against the same page with the highlight pulsing for ever (before this change).
* `cokit report` of the live run, and the report's figures drawn as before (a layout engine
  and a tight bounding box) side by side.

The tables go into docs/benchmarks.md.

    python benchmarks/cell.py [--kits 8] [--speed 4] [--only viewers]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import itertools
import json
import os
import re
import signal
import socket
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from playwright.sync_api import BrowserContext, Page, Playwright, sync_playwright
from rich.console import Console
from rich.progress import Progress

import cokitting.report.run as report_run
from _tables import markdown_table, published
from cokitting.cell.clock import ManualTime
from cokitting.cell.coordinator import Coordinator, latest_live_run
from cokitting.cell.link import FakeRobotLink
from cokitting.cell.setup import DEFAULT_PRESS_GUARD, cell_setup
from cokitting.execution import Mode, SolverPlanner
from cokitting.report import page as report_page
from cokitting.report.run import write_run_report
from cokitting.station import load_station
from cokitting.store import OpenMode, RunStore

CHROMIUM = Path("/usr/bin/chromium")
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
COKIT = [sys.executable, "-c", "from cokitting.cli import main; main()"]
TARGET_PRESS_MS = 150.0
VIEWERS = 40
TARGET_GANTT_MS = 100.0
TARGET_RESTART_S = 3.0
CPU_SECONDS = 10.0

#: In the page: click "done", resolve with the milliseconds until the next instruction is
#: painted (the body's token changes when a new view is rendered).
PRESS = """() => new Promise((resolve) => {
  const before = document.body.dataset.token;
  const start = performance.now();
  const observer = new MutationObserver(() => {
    if (document.body.dataset.token !== before) {
      observer.disconnect();
      requestAnimationFrame(() => requestAnimationFrame(() => resolve(performance.now() - start)));
    }
  });
  observer.observe(document.body, { attributes: true, attributeFilter: ["data-token"] });
  document.getElementById("done").click();
})"""

#: Resolves once the screen shows an instruction to confirm, or the run's end.
NEXT = """() => { const b = document.body.dataset;
  return b.instruction === "finished" || b.instruction === "fault" || b.token !== ""; }"""

#: The highlight as it was before this change: pulsing for ever.
PULSING = """() => { const style = document.createElement("style");
  style.textContent = "svg.rack .slot.target rect, svg.rack .box.target rect " +
    "{ animation-iteration-count: infinite !important; }";
  document.head.appendChild(style); }"""


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start(command: list[str], pattern: str) -> tuple[subprocess.Popen[str], re.Match[str]]:
    """Start a cokit command; wait for the line of its output that matches ``pattern``."""
    process = subprocess.Popen(
        [*COKIT, *command],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert process.stdout is not None
    for line in process.stdout:
        match = re.search(pattern, line)
        if match:
            return process, match
    raise RuntimeError(f"cokit {command[0]} did not start")


def start_cell(*options: str) -> tuple[subprocess.Popen[str], str]:
    process, match = start(["cell", *options], r"worker's screen: (http://\S+)/")
    return process, match.group(1)


@contextmanager
def browser(profile: str) -> Iterator[BrowserContext]:
    """A headless Chromium with its own profile folder."""
    with sync_playwright() as p, chromium(p, profile) as context:
        yield context


@contextmanager
def chromium(playwright: Playwright, profile: str) -> Iterator[BrowserContext]:
    context = playwright.chromium.launch_persistent_context(
        profile,
        executable_path=str(CHROMIUM),
        args=CHROMIUM_ARGS,
        headless=True,
        viewport={"width": 1280, "height": 800},
    )
    try:
        yield context
    finally:
        context.close()


def press_start(page: Page) -> None:
    """The first kit waits for START."""
    page.wait_for_function(NEXT, timeout=60_000)
    if page.evaluate("() => document.body.dataset.instruction") == "start":
        page.evaluate(PRESS)


def play(page: Page, total: int, console: Console) -> list[float]:
    samples: list[float] = []
    with Progress(console=console, transient=True) as progress:
        task = progress.add_task("pressing done", total=total)
        while True:
            page.wait_for_function(NEXT, timeout=120_000)
            if page.evaluate("() => document.body.dataset.instruction") in ("finished", "fault"):
                return samples
            time.sleep(DEFAULT_PRESS_GUARD + 0.05)  # a press sooner is ignored as a bounce
            samples.append(float(page.evaluate(PRESS)))
            progress.advance(task)


def gantt_latencies(db: str, paints: list[dict[str, Any]]) -> list[float]:
    """From each plan made (its time plus its solve time) to its chart painted [ms]."""
    with RunStore(db, mode=OpenMode.READ) as store:
        [run] = store.runs()
        stored = store.load(run.id)
    epoch = stored.summary.config.epoch
    assert epoch is not None
    made = {(p.kit, p.number): epoch + p.time + p.schedule.solve_seconds for p in stored.plans}
    return [
        1000 * (paint["at"] / 1000 - made[(paint["kit"], paint["plan"])])
        for paint in paints
        if (paint["kit"], paint["plan"]) in made
    ]


def serve_viewers(url: str, count: int) -> None:
    """``count`` viewers of the cell at ``url`` until stdin closes: half fetch the chart
    drawn on the server back to back (after a 503, they wait its Retry-After), half hold the
    supervisor's event stream (asking again when it ends); then what they got, as JSON."""
    import httpx  # noqa: PLC0415

    stats: dict[str, float] = {"charts": 0, "busy": 0, "errors": 0, "events": 0}
    began = time.monotonic()

    async def chart(client: httpx.AsyncClient) -> None:
        while True:
            try:
                answer = await client.get("/api/gantt.svg")
            except httpx.HTTPError:
                stats["errors"] += 1
                await asyncio.sleep(0.1)
                continue
            if answer.status_code == 200:
                stats["charts"] += 1
                stats.setdefault("first chart", time.monotonic() - began)
            elif answer.status_code == 503:
                stats["busy"] += 1
                await asyncio.sleep(float(answer.headers.get("Retry-After", "1")))
            else:
                stats["errors"] += 1

    async def stream(client: httpx.AsyncClient) -> None:
        while True:
            try:
                async with client.stream("GET", "/api/supervisor/events") as answer:
                    async for line in answer.aiter_lines():
                        stats["events"] += line.startswith("data: ")
            except httpx.HTTPError:
                stats["errors"] += 1
            await asyncio.sleep(0.3)

    async def viewing() -> None:
        limits = httpx.Limits(max_connections=count + 4, max_keepalive_connections=count + 4)
        async with httpx.AsyncClient(base_url=url, timeout=60, limits=limits) as client:
            tasks = [asyncio.create_task(chart(client)) for _ in range(count // 2)]
            tasks += [asyncio.create_task(stream(client)) for _ in range(count - count // 2)]
            await asyncio.get_running_loop().run_in_executor(None, sys.stdin.read)
            for task in tasks:
                task.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
        stats["cpu"] = time.process_time()
        print(json.dumps(stats), flush=True)

    asyncio.run(viewing())


@contextmanager
def viewers(url: str, count: int) -> Iterator[dict[str, float]]:
    """``count`` viewers on the cell at ``url`` (a process of their own) for the block; the
    dictionary gets what they got, when it ends."""
    stats: dict[str, float] = {}
    if not count:
        yield stats
        return
    process = subprocess.Popen(
        [sys.executable, __file__, "--serve-viewers", url, "--viewers", str(count)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        yield stats
    finally:
        out, _ = process.communicate("", timeout=60)
        stats.update(json.loads(out.strip().splitlines()[-1]))


#: Numbers the live runs of one benchmark, each in its own store.
_RUN_NUMBERS = itertools.count(1)


def measure_presses(
    folder: str,
    kits: int,
    speed: float,
    supervisor: bool,
    console: Console,
    *,
    viewer_count: int = 0,
) -> tuple[list[float], list[float], list[float], str, dict[str, Any]]:
    """One live run: the presses' times, the plans' solve times and the supervisor's chart
    updates, in milliseconds; the store's URL; and what the viewers got, with the load."""
    db = f"sqlite:///{folder}/runs-{next(_RUN_NUMBERS)}.db"  # a store of its own per run
    process, url = start_cell(
        "--kits", str(kits), "--speed", str(speed), "--port", "0", "--db", db,
        "--fresh", "--exit-when-done",
    )  # fmt: skip
    gantt: list[float] = []
    extra: dict[str, Any] = {"load before": os.getloadavg()[0]}
    try:
        with sync_playwright() as p, contextlib.ExitStack() as screens:
            # the supervisor's screen in a browser of its own, as on its own device (a
            # background tab's frames would wait for the tab to be shown)
            watcher = None
            if supervisor:
                watcher = screens.enter_context(chromium(p, f"{folder}/supervisor")).new_page()
                watcher.goto(url + "/supervisor")
            worker = chromium(p, f"{folder}/worker-{int(supervisor)}")
            page = screens.enter_context(worker).new_page()
            page.goto(url + "/")
            page.wait_for_selector("#rack .slot")
            press_start(page)
            with viewers(url, viewer_count) as got:
                samples = play(page, kits * 9, console)
                extra["load after"] = os.getloadavg()[0]
            extra.update(got)
            if watcher is not None:
                gantt = gantt_latencies(db, watcher.evaluate("() => window.cokitGanttPaints"))
        process.wait(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    with RunStore(db, mode=OpenMode.READ) as store:
        [run] = store.runs()
        plans = store.load(run.id).plans
    return samples, [p.schedule.solve_seconds * 1000 for p in plans], gantt, db, extra


def chromium_cpu(profile: str) -> float:
    """CPU seconds used so far by the Chromium of ``profile``: its browser process (the one
    started with that profile) and every process under it (renderers, GPU, utilities)."""
    parents: dict[int, int] = {}
    roots: set[int] = set()
    seconds: dict[int, float] = {}
    ticks = os.sysconf("SC_CLK_TCK")
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            command = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        pid = int(entry.name)
        parents[pid] = int(fields[1])
        seconds[pid] = (int(fields[11]) + int(fields[12])) / ticks  # utime, stime
        if f"--user-data-dir={profile}".encode() in command:
            roots.add(pid)
    total = 0.0
    for pid, used in seconds.items():
        ancestor = pid
        while ancestor not in roots and ancestor in parents and ancestor > 1:
            ancestor = parents[ancestor]
        if ancestor in roots:
            total += used
    return total


def measure_cpu(folder: str, speed: float) -> list[tuple[str, float, float]]:
    """Chromium's share of a core on an idle instruction (the box change, the robot waiting
    above the box), over the CPU_SECONDS from its appearance and the CPU_SECONDS after: as
    it is, and with the highlight pulsing for ever."""
    rows: list[tuple[str, float, float]] = []
    db = f"sqlite:///{folder}/cpu.db"
    process, url = start_cell(
        "--kits", "1", "--speed", str(speed), "--port", "0", "--db", db, "--fresh"
    )
    try:
        for label, script in (("a few pulses, then still", None), ("pulsing for ever", PULSING)):
            profile = f"{folder}/cpu-{len(rows)}"
            with browser(profile) as context:
                page = context.new_page()
                page.goto(url + "/")
                page.wait_for_selector("#rack .slot")
                if not rows:
                    press_start(page)  # the box change is shown then, highlighted
                page.wait_for_selector("#rack #box.target")
                if script is not None:
                    page.evaluate(script)
                shares = []
                for _ in range(2):  # from the instruction on, then the 10 s after
                    before = chromium_cpu(profile)
                    time.sleep(CPU_SECONDS)
                    shares.append(100 * (chromium_cpu(profile) - before) / CPU_SECONDS)
                rows.append((label, *shares))
    finally:
        process.kill()
        process.wait()
    return rows


def measure_restart(folder: str, speed: float) -> tuple[float, dict[str, float]]:
    """kill -9 mid-kit, then `cokit cell` again on the same port: seconds from the start of
    the new process to the worker's instruction on the open screen; the worker's first press
    after it, as soon as the press guard lets it (the solver may still be importing); and the
    restart's parts."""
    robot, match = start(
        ["robot-sim", "--port", "0", "--speed", str(speed)], r"simulator on [\d.]+:(\d+)"
    )
    port = free_port()
    db = f"sqlite:///{folder}/restart.db"
    options = ["--robot", f"127.0.0.1:{match.group(1)}", "--port", str(port), "--db", db]
    first, url = start_cell(*options, "--fresh")
    try:
        with browser(f"{folder}/restart-profile") as context:
            page = context.new_page()
            page.goto(url + "/")
            page.wait_for_selector("#rack .slot")
            press_start(page)
            for _ in range(4):  # the box change and three picks
                page.wait_for_function(NEXT, timeout=60_000)
                time.sleep(DEFAULT_PRESS_GUARD + 0.05)
                page.evaluate(PRESS)
            page.wait_for_function(NEXT, timeout=60_000)
            shown = page.evaluate("() => document.body.dataset.instruction")
            first.send_signal(signal.SIGKILL)
            first.wait()
            page.wait_for_function("() => document.body.dataset.connected === 'false'")
            began = time.monotonic()
            second, _ = start_cell(*options)
            ready = time.monotonic() - began
            page.wait_for_function(
                "shown => document.body.dataset.connected === 'true' && "
                "document.body.dataset.instruction === shown && document.body.dataset.token !== ''",
                arg=shown,
                timeout=60_000,
            )
            back = time.monotonic() - began
            time.sleep(DEFAULT_PRESS_GUARD + 0.05)
            first_press = page.evaluate(PRESS) / 1000
        second.kill()
        second.wait()
        parts = restart_parts(db.removeprefix("sqlite:///"), folder)
        parts["process up, screen served"] = ready
        parts[
            f"the first press {DEFAULT_PRESS_GUARD + 0.05:g} s after: to the next instruction"
        ] = first_press
    finally:
        for process in (first, robot):
            if process.poll() is None:
                process.kill()
                process.wait()
    return back, parts


def restart_parts(path: str, folder: str) -> dict[str, float]:
    """What a restart is made of, measured one by one: cokit's imports (in a new Python),
    opening the store, replaying the run (on a copy of the store)."""
    imports = subprocess.run(
        [sys.executable, "-c", "import time; t = time.perf_counter(); import cokitting.cli.cell, "
         "cokitting.cell.runner; print(time.perf_counter() - t)"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    copy = f"{folder}/replay.db"
    with sqlite3.connect(path) as source, sqlite3.connect(copy) as target:
        source.backup(target)  # the write-ahead log too
    began = time.perf_counter()
    store = RunStore(f"sqlite:///{copy}")
    opened = time.perf_counter() - began
    station = load_station(None)
    run_id = latest_live_run(store, station.name)
    assert run_id is not None
    setup = cell_setup(station, Mode.ONLINE)
    coordinator = Coordinator(
        setup, FakeRobotLink(), store, SolverPlanner(), resume=run_id, time_source=ManualTime()
    )

    async def replay() -> float:
        began = time.perf_counter()
        await coordinator.start()
        took = time.perf_counter() - began
        await coordinator.close()
        return took

    replayed = asyncio.run(replay())
    inputs = len(store.load(run_id).inputs)
    store.close()
    return {
        "imports of cokit cell": float(imports.stdout),
        "open the store": opened,
        f"replay the run ({inputs} inputs)": replayed,
    }


def measure_report(db: str, folder: str) -> list[tuple[str, float]]:
    """`cokit report` of the live run, and the report in-process: as it is, and with its
    figures drawn as before (a layout engine, a tight bounding box)."""
    with RunStore(db, mode=OpenMode.READ) as store:
        [run] = store.runs()
        began = time.perf_counter()
        subprocess.run(
            [*COKIT, "report", str(run.id), "--db", db, "--out", f"{folder}/cli.html"],
            check=True,
            capture_output=True,
        )
        command = time.perf_counter() - began
        began = time.perf_counter()
        write_run_report(store, run.id, Path(folder) / "now.html")
        now = time.perf_counter() - began
        drawn_once = report_page.figure

        def as_before(fig: Any, alt: str, *, tight: bool = True) -> str:
            fig.set_layout_engine("constrained")
            return drawn_once(fig, alt, tight=True)

        report_page.figure = as_before  # type: ignore[assignment]
        report_run.figure = as_before  # type: ignore[assignment]
        began = time.perf_counter()
        write_run_report(store, run.id, Path(folder) / "before.html")
        before = time.perf_counter() - began
        report_run.figure = drawn_once  # type: ignore[assignment]
        report_page.figure = drawn_once  # type: ignore[assignment]
    return [
        ("cokit report RUN (a new process: imports, store, report)", command),
        ("the report in-process, figures drawn once", now),
        ("the report in-process, figures drawn as before", before),
    ]


def publish_viewers(folder: str, kits: int, speed: float, count: int, console: Console) -> None:
    """The presses with no viewers and with ``count``, one run after the other."""
    rows = []
    for viewer_count in (0, count):
        samples, solve_ms, _, _, got = measure_presses(
            folder, kits, speed, False, console, viewer_count=viewer_count
        )
        p95 = percentile(samples, 0.95)
        rows.append(
            (
                viewer_count,
                len(samples),
                f"{statistics.median(samples):.1f}",
                f"{p95:.1f}",
                f"{max(samples):.1f}",
                "meets" if p95 <= TARGET_PRESS_MS else "MISSES",
                f"{statistics.median(solve_ms):.1f}",
                got.get("charts", "-"),
                f"{got['first chart']:.1f}" if "first chart" in got else "-",
                got.get("busy", "-"),
                got.get("events", "-"),
                got.get("errors", "-"),
                f"{got['cpu']:.1f}" if "cpu" in got else "-",
                f"{got['load before']:.2f} / {got['load after']:.2f}",
            )
        )
    print(
        f"Live cell, {kits} kits of the bundled station, online mode, robot simulator at "
        f"{speed:g}x, the worker's screen in Chromium: press of done to the next instruction "
        f"painted, with no viewers and with {count} (a process of their own: {count // 2} "
        "fetching `/api/gantt.svg` back to back, waiting only the Retry-After of a 503; "
        f"{count - count // 2} holding the supervisor's event stream), one run after the "
        "other; the load average (1 min) at the first press and at the last.\n"
    )
    header = ["viewers", "presses", "median [ms]", "p95 [ms]", "max [ms]"]
    header += [f"p95 ≤ {TARGET_PRESS_MS:.0f} ms", "solve median [ms]", "charts served"]
    header += ["first chart after [s]"]
    header += ["charts refused (503)", "stream events", "errors", "viewers' CPU [s]", "load"]
    print(markdown_table(header, rows))
    base, loaded = (float(row[3]) for row in rows)
    print(f"\np95 with {count} viewers against none: {loaded / base:.2f}x.")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kits", type=int, default=8)
    parser.add_argument("--speed", type=float, default=4.0, help="robot simulator speed-up")
    parser.add_argument("--viewer-kits", type=int, default=4, help="kits of the viewers' runs")
    parser.add_argument("--viewers", type=int, default=VIEWERS)
    parser.add_argument("--only", choices=["viewers"], help="only this part")
    parser.add_argument("--serve-viewers", metavar="URL", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve_viewers:
        serve_viewers(args.serve_viewers, args.viewers)
        return
    console = Console(stderr=True)
    if not CHROMIUM.exists():
        sys.exit(f"{CHROMIUM} is missing: install Debian's chromium (make test does, as root)")
    with tempfile.TemporaryDirectory(prefix="cokit-bench-") as folder:
        with published("cell-viewers"):
            publish_viewers(folder, args.viewer_kits, args.speed, args.viewers, console)
        if args.only == "viewers":
            return
        runs = [measure_presses(folder, args.kits, args.speed, s, console) for s in (False, True)]
        with published("cell"):
            rows = []
            for supervisor, (samples, solve_ms, *_) in zip((False, True), runs, strict=True):
                p95 = percentile(samples, 0.95)
                rows.append(
                    (
                        "worker's and supervisor's" if supervisor else "worker's",
                        len(samples),
                        f"{statistics.median(samples):.1f}",
                        f"{p95:.1f}",
                        f"{max(samples):.1f}",
                        "meets" if p95 <= TARGET_PRESS_MS else "MISSES",
                        len(solve_ms),
                        f"{statistics.median(solve_ms):.1f}",
                        f"{percentile(solve_ms, 0.95):.1f}",
                        f"{max(solve_ms):.1f}",
                    )
                )
            print(
                f"Live cell, {args.kits} kits of the bundled station, online mode, robot "
                f"simulator at {args.speed:g}x: press of done to the next instruction painted, "
                "and the plans made meanwhile.\n"
            )
            header = ["screens open", "presses", "median [ms]", "p95 [ms]", "max [ms]"]
            header += [f"p95 ≤ {TARGET_PRESS_MS:.0f} ms", "plans", "solve median [ms]"]
            print(markdown_table([*header, "solve p95 [ms]", "solve max [ms]"], rows))
            gantt = runs[1][2]
            print(
                "\nThe supervisor's Gantt chart, drawn in the page from the plan's data: from "
                "each plan made (its time plus its solve time) to its first frame painted.\n"
            )
            p95 = percentile(gantt, 0.95)
            print(
                markdown_table(
                    ["plans drawn", "median [ms]", "p95 [ms]", "max [ms]", "p95 ≤ 100 ms"],
                    [
                        (
                            len(gantt),
                            f"{statistics.median(gantt):.1f}",
                            f"{p95:.1f}",
                            f"{max(gantt):.1f}",
                            "meets" if p95 <= TARGET_GANTT_MS else "MISSES",
                        )
                    ],
                )
            )
        with published("cell-restart"):
            back, parts = measure_restart(folder, args.speed)
            print(
                "A coordinator killed (`kill -9`) mid-kit and started again on the same port, "
                "the robot simulator a process of its own, the worker's screen left open: from "
                "the new process's start to the worker's instruction on that screen; then what "
                "it is made of, measured one by one.\n"
            )
            rows = [("kill -9, start again: back to the worker's instruction", f"{back:.2f}")]
            rows += [(name, f"{seconds:.2f}") for name, seconds in parts.items()]
            verdict = "meets" if back <= TARGET_RESTART_S else "MISSES"
            print(markdown_table(["step", "seconds"], rows))
            print(f"\nTarget ≤ {TARGET_RESTART_S:g} s: {verdict}.")
        with published("cell-cpu"):
            cpu = measure_cpu(folder, args.speed)
            print(
                "Chromium (every process of it) on an idle instruction of the worker's screen "
                "(the box change, the robot waiting above the box), 1280x800, software "
                "rendering, over the first seconds from the instruction and the seconds "
                "after.\n"
            )
            first, then = cpu[1][1], cpu[1][2]
            header = [
                "the highlight",
                f"first {CPU_SECONDS:g} s [% of a core]",
                "against pulsing for ever",
                f"next {CPU_SECONDS:g} s [% of a core]",
                "against pulsing for ever",
            ]
            print(
                markdown_table(
                    header,
                    [
                        (label, f"{a:.1f}", f"{a / first:.2f}x", f"{b:.1f}", f"{b / then:.2f}x")
                        for label, a, b in cpu
                    ],
                )
            )
        with published("cell-report"):
            report = measure_report(runs[1][3], folder)
            print(f"The report of the live run above ({args.kits} kits).\n")
            print(
                markdown_table(
                    ["what", "seconds"], [(name, f"{seconds:.2f}") for name, seconds in report]
                )
            )


if __name__ == "__main__":
    main()
