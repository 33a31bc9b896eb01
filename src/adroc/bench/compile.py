"""Benchmark the first-run compile of the simulator's kernels (numba), cold and cached.

Each measurement is a fresh Python process, so nothing is compiled in
memory beforehand: ``cold_s`` with an empty cache directory
(``ADROC_CACHE_DIR`` pointed at a new temporary folder), ``cached_s`` a
second process on the cache the first one wrote.  Both time
:func:`adroc.sim.kernels.compile_kernels` alone; ``process_s`` is the whole
cold process, Python and numba imports included.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from typing import Any

from adroc.bench.report import Row, Stages, at_most

_PROBE = (
    "import json, sys; from adroc.sim import _jit; from adroc.sim.kernels import compile_kernels; "
    "json.dump({'seconds': compile_kernels(), 'numba': _jit.NUMBA_AVAILABLE}, sys.stdout)"
)


def _probe(cache: str) -> tuple[dict[str, Any], float]:
    env = {**os.environ, "ADROC_CACHE_DIR": cache}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", _PROBE], env=env, check=True,
                          capture_output=True, text=True, timeout=900)
    return json.loads(done.stdout), time.perf_counter() - start


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Cold and cached compile times: the fastest of the repeats of each."""
    repeats = 1 if getattr(args, "quick", False) else 2
    cold, cached, process = [], [], []
    numba = False
    stages = Stages(2 * repeats, "bench compile", enabled=bool(getattr(args, "progress", True)))
    try:
        for _ in range(repeats):
            with tempfile.TemporaryDirectory(prefix="adroc-bench-cache-") as tmp:
                stages.start("empty cache")
                first, wall = _probe(tmp)
                stages.advance()
                stages.start("cached")
                second, _ = _probe(tmp)
                stages.advance()
            numba = bool(first["numba"])
            cold.append(first["seconds"])
            cached.append(second["seconds"])
            process.append(wall)
    finally:
        stages.close()
    return {
        "benchmark": "compile",
        "numba": numba,
        "cold_s": min(cold),
        "cached_s": min(cached),
        "process_s": min(process),
        "repeats": repeats,
        "statistic": "fastest of repeats, each a fresh process",
        "target_cold_s": 10.0,
    }


def rows(result: dict[str, Any]) -> list[Row]:
    """The human view of :func:`run`'s result."""
    if not result["numba"]:
        return [Row("numba not installed: the kernels run as plain Python, nothing compiles",
                    None)]
    return [
        at_most("first run, empty cache: compile every kernel", result["cold_s"],
                result["target_cold_s"], "s"),
        Row("later runs: load them from the cache", result["cached_s"], "s"),
        Row("whole first-run process (imports included)", result["process_s"], "s"),
    ]
