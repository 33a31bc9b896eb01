"""Benchmark one full ADROC tick: DRP estimate + state machine + controller."""

from __future__ import annotations

import argparse
import time
from typing import Any

from adroc.bench.report import Row, at_most
from adroc.config import load_preset
from adroc.core.adroc import Adroc
from adroc.types import BoundingBox, Keypoint, PerceptionFrame, Shoulders


def _frames(n: int, rate_hz: float) -> list[PerceptionFrame]:
    frames = []
    for k in range(n):
        t = k / rate_hz
        dx = 40.0 * ((k % 20) - 10) / 10.0
        box = BoundingBox(280.0 + dx, 160.0, 380.0 + dx, 420.0, 0.9)
        pose = Shoulders(Keypoint(300.0 + dx, 200.0, 0.9), Keypoint(360.0 + dx, 202.0, 0.9))
        frames.append(PerceptionFrame(t, 640, 480, (box,), (pose,)))
    return frames


HELD_IN_APPROACH = {
    "state_machine.stability.tolerance_pd": 1e-9,
    "state_machine.stability.tolerance_x": 1e-9,
}
"""Stability tolerances no DRP meets, so the state machine stays in APPROACH."""


def _fastest_s(preset: str, frames: list[PerceptionFrame], repeats: int) -> float:
    """Wall time of the fastest of ``repeats`` runs of the frames through a fresh runner."""
    cfg = load_preset(preset).replace(**HELD_IN_APPROACH)
    best = float("inf")
    for _ in range(repeats):
        adroc = Adroc(cfg)
        start = time.perf_counter()
        for f in frames:
            adroc.observe(f)
            adroc.step(f.timestamp_s)
        best = min(best, time.perf_counter() - start)
    return best


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Mean wall time of one tick at the highest component rate, in microseconds.

    A tick is one ``observe`` of a frame with a box and a pose followed by one
    ``step`` at 20 Hz, so every step runs a DRP estimate and, on alternate
    steps, the state machine and the controller; the state machine is held in
    APPROACH (stability tolerance made unreachable) so every part does its work.
    Timed for ``paper`` and for ``adroc-plus`` (the Kalman filter, the online
    calibration and the ADROC+ controller and search on).
    """
    n = 2_000 if getattr(args, "quick", False) else 20_000
    frames = _frames(n, 20.0)
    repeats = 2 if getattr(args, "quick", False) else 5
    return {
        "benchmark": "core",
        "tick_us": _fastest_s("paper", frames, repeats) / n * 1e6,
        "tick_us_adroc_plus": _fastest_s("adroc-plus", frames, repeats) / n * 1e6,
        "ticks": n,
        "repeats": repeats,
        "statistic": "mean over ticks of the fastest repeat",
        "target_tick_us": 50.0,
    }


def rows(result: dict[str, Any]) -> list[Row]:
    """The human view of :func:`run`'s result."""
    return [
        at_most("one tick (DRP + state machine + controller)", result["tick_us"],
                result["target_tick_us"], "µs"),
        at_most("same, preset adroc-plus", result["tick_us_adroc_plus"],
                result["target_tick_us"], "µs"),
        Row("ticks timed in each repeat", result["ticks"]),
        Row("repeats (the fastest counts)", result["repeats"]),
    ]
