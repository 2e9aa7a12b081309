"""The live cell's latency: from a press of "done" to the next instruction on the screen.

Runs `cokit cell` on the bundled station with the embedded robot simulator, opens the
worker's screen in Debian's headless Chromium (Playwright), and plays the worker: each
instruction is confirmed by a click on "done" once the press guard has passed. The time
of a press runs, in the page, from the click to the first frame painted after the view
that replaces the confirmed instruction arrived, re-planning included. Target: p95 <= 150 ms.
Measured twice, with the worker's screen alone and with the supervisor's open as well; the
table goes into docs/benchmarks.md.

    python benchmarks/cell.py [--kits 8] [--speed 4]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import Page, sync_playwright
from rich.console import Console
from rich.progress import Progress

from _tables import markdown_table, published
from cokitting.cell.setup import DEFAULT_PRESS_GUARD
from cokitting.store import RunStore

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
TARGET_P95_MS = 150.0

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


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))]


def start_cell(kits: int, speed: float, db: str) -> tuple[subprocess.Popen[str], str]:
    command = [
        sys.executable, "-c", "from cokitting.cli import main; main()", "cell",
        "--kits", str(kits), "--speed", str(speed), "--port", "0", "--db", db,
        "--fresh", "--exit-when-done",
    ]  # fmt: skip
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert process.stdout is not None
    for line in process.stdout:
        match = re.search(r"worker's screen: (http://\S+)/", line)
        if match:
            return process, match.group(1)
    raise RuntimeError("cokit cell did not start")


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


def measure(
    kits: int, speed: float, supervisor: bool, console: Console
) -> tuple[list[float], list[float]]:
    """One live run: the presses' times and the plans' solve times, in milliseconds."""
    with tempfile.TemporaryDirectory(prefix="cokit-bench-") as folder:
        db = f"sqlite:///{folder}/runs.db"
        process, url = start_cell(kits, speed, db)
        try:
            with sync_playwright() as p:
                context = p.chromium.launch_persistent_context(
                    f"{folder}/profile",
                    executable_path=str(CHROMIUM),
                    args=CHROMIUM_ARGS,
                    headless=True,
                    viewport={"width": 1280, "height": 800},
                )
                if supervisor:
                    context.new_page().goto(url + "/supervisor")
                page = context.new_page()
                page.goto(url + "/")
                page.wait_for_selector("#rack .slot")
                samples = play(page, kits * 9, console)
                context.close()
            process.wait(timeout=60)
        finally:
            if process.poll() is None:
                process.kill()
        with RunStore(db) as store:
            [run] = store.runs()
            plans = store.load(run.id).plans
    return samples, [p.schedule.solve_seconds * 1000 for p in plans]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kits", type=int, default=8)
    parser.add_argument("--speed", type=float, default=4.0, help="robot simulator speed-up")
    args = parser.parse_args()
    console = Console(stderr=True)
    if not CHROMIUM.exists():
        sys.exit(f"{CHROMIUM} is missing: install Debian's chromium (make test does, as root)")
    with published("cell"):
        rows = []
        for supervisor in (False, True):
            samples, solve_ms = measure(args.kits, args.speed, supervisor, console)
            p95 = percentile(samples, 0.95)
            rows.append(
                (
                    "worker's and supervisor's" if supervisor else "worker's",
                    len(samples),
                    f"{statistics.median(samples):.1f}",
                    f"{p95:.1f}",
                    f"{max(samples):.1f}",
                    "meets" if p95 <= TARGET_P95_MS else "MISSES",
                    len(solve_ms),
                    f"{statistics.median(solve_ms):.1f}",
                    f"{percentile(solve_ms, 0.95):.1f}",
                    f"{max(solve_ms):.1f}",
                )
            )
        print(
            f"Live cell, {args.kits} kits of the bundled station, online mode, robot simulator "
            f"at {args.speed:g}x: press of done to the next instruction painted, and the plans "
            "made meanwhile.\n"
        )
        header = ["screens open", "presses", "median [ms]", "p95 [ms]", "max [ms]"]
        header += [f"p95 ≤ {TARGET_P95_MS:.0f} ms", "plans", "solve median [ms]"]
        print(markdown_table([*header, "solve p95 [ms]", "solve max [ms]"], rows))


if __name__ == "__main__":
    main()
