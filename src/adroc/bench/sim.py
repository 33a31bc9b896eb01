"""Benchmark the closed-loop simulator: simulated seconds per wall second."""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

from adroc.bench.report import Row, at_least
from adroc.config import load_preset
from adroc.sim.closed_loop import run_adroc
from adroc.sim.scenario import Scenario


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Realtime factor of a 60 s approach with the LoCO profile (one core, no logging).

    The scenario: LoCO 9 m from a hovering diver, facing them, clear pool, paper
    preset with the stability tolerance made unreachable so that the run lasts
    the full 60 s (physics at 50 Hz, detector 15 Hz, pose 10 Hz, DRP 20 Hz,
    state machine and controller 10 Hz).  Numba's compilation is excluded by a
    warm-up run.  ``realtime_factor`` is from the fastest of the repeats (the
    least disturbed by other load on the machine); the median is reported too,
    and the same from the process's CPU time (on a shared VM, time the host
    gives to others counts in the wall time but not in the CPU time).
    """
    cfg = load_preset("paper").replace(**{"state_machine.stability.tolerance_pd": 1e-9})
    scenario = Scenario(distance_m=9.0, angle_deg=0.0, vehicle="loco", time_limit_s=60.0,
                        warmup_s=0.0, max_search_entries=None)
    run_adroc(scenario, cfg, seed=0, log=False)  # warm-up: JIT compile, caches
    repeats = 2 if getattr(args, "quick", False) else 15
    walls, cpus = [], []
    simulated = 0.0
    for k in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = run_adroc(scenario, cfg, seed=k, log=False)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - start_cpu)
        simulated = result.end_time_s
    best, median = min(walls), statistics.median(walls)
    logged_start = time.perf_counter()
    run_adroc(scenario, cfg, seed=0, log=True)
    logged = time.perf_counter() - logged_start
    from adroc.sim import _jit

    crowd = _three_divers(scenario, cfg, repeats)  # multi-sim
    return {
        "benchmark": "sim",
        "realtime_factor": simulated / best,
        "realtime_factor_median": simulated / median,
        "realtime_factor_cpu": simulated / min(cpus),
        "simulated_s": simulated,
        "wall_s": best,
        "realtime_factor_with_log": simulated / logged,
        "repeats": repeats,
        "numba": bool(_jit.NUMBA_AVAILABLE),
        "statistic": "fastest of repeats (median also given), one process",
        "target_realtime_factor": 1000.0,
        "realtime_factor_3_divers": crowd,  # multi-sim
    }


def _three_divers(scenario: Scenario, cfg: Any, repeats: int) -> float:  # multi-sim
    """Realtime factor (fastest of ``repeats``) of the same run with two more divers in view.

    The ``trio`` layout of ``adroc experiment multi-diver``: hovering 2 and 4.5 m behind the
    target, 12 and 25 deg east of its line (the several-diver env steps one physics step
    per kernel call).
    """
    from dataclasses import replace

    from adroc.experiments.multi_diver import others_for

    crowd = replace(scenario, others=others_for("trio", scenario.distance_m, 0.0))
    run_adroc(crowd, cfg, seed=0, log=False)
    best, simulated = float("inf"), 0.0
    for k in range(repeats):
        start = time.perf_counter()
        simulated = run_adroc(crowd, cfg, seed=k, log=False).end_time_s
        best = min(best, time.perf_counter() - start)
    return simulated / best


def rows(result: dict[str, Any]) -> list[Row]:
    """The human view of :func:`run`'s result."""
    return [
        at_least("realtime factor, 60 s LoCO approach (fastest)", result["realtime_factor"],
                 result["target_realtime_factor"], "x"),
        Row("same, median of the repeats", result["realtime_factor_median"], "x"),
        Row("same, from CPU time", result["realtime_factor_cpu"], "x"),
        Row("same, with the per-tick log (adroc simulate)", result["realtime_factor_with_log"],
            "x"),
        Row("same, three divers in view (multi-diver 'trio')",
            result["realtime_factor_3_divers"], "x"),  # multi-sim
        Row("compiled with numba", result["numba"]),
    ]
