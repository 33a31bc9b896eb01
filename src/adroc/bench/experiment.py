"""Benchmark the full 162-trial pool protocol: wall time on this machine."""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from adroc.bench.report import Row, at_most
from adroc.config import load_preset
from adroc.experiments.experiment import run_experiment


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Wall time of ``adroc experiment pool --preset paper`` (no figures) in a fresh folder.

    Includes process start-up of the workers and numba's cached-kernel load in
    each; excludes figures (drawing them takes a few seconds more).
    """
    workers = getattr(args, "workers", None) or os.cpu_count() or 1
    repeats = 1 if getattr(args, "quick", False) else 2
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        outcome = run_experiment("pool", load_preset("paper"), Path(tmp), seed=0,
                                 workers=workers, repeats=repeats, progress=False,
                                 figures=False)
        wall = time.perf_counter() - start
    assert outcome.summary is not None
    trials = len(outcome.rows)
    simulated = sum(float(r["time_s"]) for r in outcome.rows)
    return {
        "benchmark": "experiment",
        "trials": trials,
        "workers": workers,
        "wall_s": wall,
        "trials_per_s": trials / wall,
        "simulated_s": simulated,
        "success_rate": outcome.summary["overall"]["success_rate"],
        "target_wall_s": 60.0,
    }


def rows(result: dict[str, Any]) -> list[Row]:
    """The human view of :func:`run`'s result."""
    return [
        at_most(f"{result['trials']} trials, {result['workers']} workers, wall time",
                result["wall_s"], result["target_wall_s"], "s"),
        Row("trials per second", result["trials_per_s"], "/s"),
        Row("success rate (a check, not a speed)", 100 * result["success_rate"], "%"),
    ]
