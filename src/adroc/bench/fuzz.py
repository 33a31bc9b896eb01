"""Fuzz the core: 10^5 hostile frames and the steps between them, counted.

The fault campaign of issue 9 as a benchmark anyone can rerun: frames with
good, late, early, future, non-finite, huge-integer and numpy-scalar stamps;
image sizes that are zero, negative, huge or numpy integers; boxes and joints
holding NaN, infinities, ``10**400``, strings and numpy floats; steps that jump
the clock both ways, go backwards by a little, or hand in NaN and nanosecond
times.  It counts every call, every rejection by reason, every exception and
every command outside the speed cap, and times the slowest call, in wall time and
in the calling thread's CPU time (the second leaves out time the operating system
gave to other processes, which on a shared machine dominates the maximum).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter
from typing import Any

import numpy as np

from adroc.bench.report import Row, at_most
from adroc.config import AdrocConfig, load_preset
from adroc.core.adroc import Adroc
from adroc.types import BoundingBox, Keypoint, PerceptionFrame, Shoulders

HOSTILE_NUMBERS: tuple[object, ...] = (
    math.nan, math.inf, -math.inf, 10**400, -(10**400), 1e308, -1e308, 5e-324, 0, -1,
    "12", None, np.float32(300.5), np.int64(200), np.float64(math.nan),
)
HOSTILE_TIMES: tuple[object, ...] = (
    math.nan, math.inf, 10**400, 1.7e18, -1e308, 1e9, -5.0, np.float32(1.0), "0.5",
)


class _Fuzzer:
    """Draws one hostile run for one preset from one seed."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.clock_s = 1.7e9 if seed % 2 else 0.0  # epoch seconds or a clock from zero
        self.last_stamp_s = -math.inf

    def _number(self, good: float, spread: float = 5.0) -> Any:
        if self.rng.random() < 0.85:
            return good + float(self.rng.normal(0.0, spread))
        return HOSTILE_NUMBERS[int(self.rng.integers(len(HOSTILE_NUMBERS)))]

    def frame(self) -> PerceptionFrame:
        """One frame: mostly plausible, sometimes hostile in any field."""
        rng = self.rng
        r = rng.random()
        if r < 0.80:  # in order, with a plausible latency
            stamp: Any = max(self.last_stamp_s, self.clock_s - float(rng.uniform(0.0, 0.3)))
            self.last_stamp_s = stamp
        elif r < 0.9:
            stamp = self.clock_s + float(rng.uniform(-3.0, 3.0))  # late, early or future
        else:
            stamp = HOSTILE_TIMES[int(rng.integers(len(HOSTILE_TIMES)))]
        size: tuple[Any, Any] = (640, 480)
        if rng.random() < 0.05:
            size = (self._number(640.0), self._number(480.0))
        cx, w = float(rng.uniform(0, 640)), float(rng.uniform(5, 150))
        boxes: Any = None
        if rng.random() < 0.6:
            n = int(rng.integers(0, 4))
            label = ("diver", "fish", "")[int(rng.integers(3))]
            boxes = tuple(
                BoundingBox(
                    self._number(cx - w), self._number(100.0), self._number(cx + w),
                    self._number(400.0), self._number(0.8, 0.05), label,
                )
                for _ in range(n)
            )
            if rng.random() < 0.01:
                boxes = 42  # not a sequence at all
        shoulders: Any = None
        if rng.random() < 0.4:
            joint = [
                Keypoint(self._number(cx + d), self._number(200.0), self._number(0.8, 0.05))
                for d in (-w / 3, w / 3)
            ]
            shoulders = (Shoulders(joint[0], joint[1]),) if rng.random() < 0.9 else ()
        return PerceptionFrame(stamp, size[0], size[1], boxes, shoulders)

    def time(self) -> Any:
        """The next time to step to: mostly forward, sometimes a jump or garbage."""
        rng = self.rng
        r = rng.random()
        if r < 0.9:
            self.clock_s += float(rng.uniform(0.0, 0.1))
            return self.clock_s
        if r < 0.95:
            return self.clock_s - float(rng.uniform(0.0, 0.5))  # a small step backwards
        if r < 0.98:
            self.clock_s += float(rng.choice([1e5, -1e5, 2.0, -2.0, 0.99]))  # clock jumps
            self.last_stamp_s = -math.inf  # the camera follows the new clock
            return self.clock_s
        return HOSTILE_TIMES[int(rng.integers(len(HOSTILE_TIMES)))]


def fuzz_preset(preset: str, frames: int, seed: int, progress: bool,
                config: AdrocConfig | None = None) -> dict[str, Any]:
    """One hostile run of ``frames`` frames against ``preset``, drawn from ``seed``; its counts.

    ``config``, if given, is fuzzed instead of the preset (``preset`` then only names it).
    """
    config = load_preset(preset) if config is None else config
    cap = config.controller.speed_cap
    fuzzer = _Fuzzer(seed)
    adroc = Adroc(config)
    exceptions: Counter[str] = Counter()
    out_of_cap = 0
    max_step_ns = max_observe_ns = max_step_cpu_ns = 0
    steps = 0
    for k in range(frames):
        frame = fuzzer.frame()
        received = fuzzer.clock_s if fuzzer.rng.random() < 0.8 else None  # arrival, mostly known
        start = time.perf_counter_ns()
        try:
            adroc.observe(frame, received)
        except Exception as exc:  # noqa: BLE001 - counting them is the point
            exceptions[type(exc).__name__] += 1
        max_observe_ns = max(max_observe_ns, time.perf_counter_ns() - start)
        if fuzzer.rng.random() < 0.7:
            t = fuzzer.time()
            start, cpu_start = time.perf_counter_ns(), time.thread_time_ns()
            try:
                cmd = adroc.step(t)
            except Exception as exc:  # noqa: BLE001
                exceptions[type(exc).__name__] += 1
            else:
                values = (cmd.surge, cmd.yaw, cmd.pitch)
                if not all(type(v) is float and math.isfinite(v) and abs(v) <= cap for v in values):
                    out_of_cap += 1
            max_step_ns = max(max_step_ns, time.perf_counter_ns() - start)
            max_step_cpu_ns = max(max_step_cpu_ns, time.thread_time_ns() - cpu_start)
            steps += 1
        if progress and (k + 1) % 20_000 == 0:
            print(f"fuzz {preset}: {k + 1}/{frames} frames", file=sys.stderr, flush=True)
    return {
        "frames": frames,
        "steps": steps,
        "calls": frames + steps,
        "exceptions": sum(exceptions.values()),
        "exception_types": dict(exceptions),
        "out_of_cap_commands": out_of_cap,
        "max_step_ms": round(max_step_ns / 1e6, 3),
        "max_step_cpu_ms": round(max_step_cpu_ns / 1e6, 3),
        "max_observe_ms": round(max_observe_ns / 1e6, 3),
        "rejected_frames": adroc.estimator.rejections.by_reason(),
        "rejected_or_faulted_steps": adroc.faults.by_reason(),
        "frames_accepted": adroc.estimator.frames_accepted,
    }


FUZZED_PRESETS = ("paper", "released-code", "adroc-plus")
"""adroc-plus too: its tracker, filter and calibration see the same hostile inputs."""


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Fuzz the three presets with 10^5 frames each (10^4 with ``--quick``)."""
    frames = 10_000 if getattr(args, "quick", False) else 100_000
    progress = not getattr(args, "json", False)
    results = {
        preset: fuzz_preset(preset, frames, seed, progress)
        for seed, preset in enumerate(FUZZED_PRESETS)
    }
    return {
        "benchmark": "fuzz",
        "presets": results,
        "exceptions": sum(r["exceptions"] for r in results.values()),
        "out_of_cap_commands": sum(r["out_of_cap_commands"] for r in results.values()),
        "max_step_ms": max(r["max_step_ms"] for r in results.values()),
        "max_step_cpu_ms": max(r["max_step_cpu_ms"] for r in results.values()),
        "target_max_step_ms": 1.0,
        "statistic": "slowest single call: wall time (includes preemption by other processes "
        "on a shared machine) and this thread's CPU time",
        "seeds": list(range(len(FUZZED_PRESETS))),
    }


def rows(result: dict[str, Any]) -> list[Row]:
    """The human view of :func:`run`'s result."""
    out = [
        at_most("exceptions", result["exceptions"], 0, ""),
        at_most("commands outside the cap", result["out_of_cap_commands"], 0, ""),
        at_most("slowest step, CPU time", result["max_step_cpu_ms"], result["target_max_step_ms"],
                "ms"),
        Row("slowest step, wall time (includes preemption)", result["max_step_ms"], "ms"),
    ]
    for preset, r in result["presets"].items():
        rejected = sum(r["rejected_frames"].values())
        faults = sum(r["rejected_or_faulted_steps"].values())
        out.append(Row(f"{preset}: calls (frames + steps)", r["calls"]))
        out.append(Row(f"{preset}: frames rejected, by reason in --json", rejected))
        out.append(Row(f"{preset}: steps rejected or clock faults", faults))
    return out
