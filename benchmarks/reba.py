"""How long REBA takes for an hour of Kinect frames at 30 Hz (target for the vectorised
scorer: at most 2 s), and the whole pipeline (frames, angles, postures, REBA) on it.
Writes its table into docs/benchmarks.md."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from _tables import markdown_table, published
from cokitting.ergonomics.reach import pick_recording
from cokitting.ergonomics.reba import ANGLE_RANGES, PostureArrays, score_many
from cokitting.ergonomics.skeleton import analyse

FRAMES = 3600 * 30
TARGET_SECONDS = 2.0


def random_postures(frames: int, seed: int = 0) -> PostureArrays:
    rng = np.random.default_rng(seed)
    angles = {name: rng.uniform(low, high, frames) for name, (low, high) in ANGLE_RANGES.items()}
    flags = {
        name: rng.random(frames) < 0.3
        for name in ("legs_bilateral", "arm_abducted", "shoulder_raised", "shock")
    }
    return PostureArrays.build(
        frames,
        **angles,
        **flags,
        load_kg=rng.uniform(0, 15, frames),
        coupling=rng.integers(0, 4, frames),
    )


def best_of(runs: int, work: Callable[[], object]) -> float:
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    with published("reba"):
        postures = random_postures(FRAMES)
        scoring = best_of(5, lambda: score_many(postures))
        building = best_of(3, lambda: random_postures(FRAMES))
        heights = [float(h) for h in range(7, 200, 7)]
        recording = pick_recording(
            175, heights, frames_per_pick=FRAMES // len(heights) + 1, noise_m=0.003, seed=0
        )
        pipeline = best_of(3, lambda: analyse(recording))
        smoothed = best_of(3, lambda: analyse(recording, smooth_s=0.3))
        verdict = "meets" if scoring <= TARGET_SECONDS else "MISSES"
        rows = [
            (f"REBA, vectorised (target ≤ {TARGET_SECONDS:g} s: {verdict})", FRAMES, scoring),
            ("building and checking the posture arrays", FRAMES, building),
            (
                "Kinect pipeline: frames, angles, postures, REBA, tracking report",
                len(recording),
                pipeline,
            ),
            ("the same with the 300 ms smoothing", len(recording), smoothed),
        ]
        print(
            markdown_table(
                [
                    "work, on an hour of frames at 30 Hz",
                    "frames",
                    "seconds, best of 5 (REBA) or 3",
                    "M frames/s",
                ],
                [(w, n, f"{t:.3f}", f"{n / t / 1e6:.2f}") for w, n, t in rows],
            )
        )


if __name__ == "__main__":
    main()
