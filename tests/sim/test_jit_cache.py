"""A damaged numba cache is detected, wiped and rebuilt, with one line on stderr."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

pytest.importorskip("numba")

# One small kernel, compiled (or loaded from the cache) in a fresh process.
SCRIPT = """\
import numpy as np
from adroc.sim.vehicle import kernel as VK
from adroc.sim._jit import NUMBA_AVAILABLE, cache_dir, jit_compile
assert NUMBA_AVAILABLE
position = jit_compile(VK.camera_position)
state, aux = np.zeros(12), np.zeros(VK.A_CAM + 3)
state[:3], aux[VK.A_CAM : VK.A_CAM + 3] = (1.0, 2.0, 3.0), (0.5, 0.0, 0.0)
print(position(state, aux), cache_dir())
"""


def _run(cache: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "ADROC_CACHE_DIR": cache}
    env.pop("NUMBA_DISABLE_JIT", None)
    return subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                          text=True, timeout=300)


@pytest.mark.slow
@pytest.mark.parametrize("damage", ["index", "data"])
def test_a_corrupt_kernel_cache_is_wiped_rebuilt_and_reported(tmp_path, damage):
    first = _run(str(tmp_path))
    assert first.returncode == 0, first.stderr
    files = sorted(p for p in tmp_path.rglob("*") if p.suffix in (".nbi", ".nbc"))
    assert files, "the first run must have written the cache"
    for f in files:
        if f.suffix == (".nbi" if damage == "index" else ".nbc"):
            f.write_bytes(f.read_bytes()[:20])  # truncated, as by a full disk or a kill
    second = _run(str(tmp_path))
    assert second.returncode == 0, second.stderr
    assert second.stdout == first.stdout
    lines = [line for line in second.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "could not be read" in lines[0] and "recompiling" in lines[0]
    assert "Traceback" not in second.stderr
    third = _run(str(tmp_path))  # rebuilt: loads silently
    assert third.returncode == 0 and third.stdout == first.stdout and not third.stderr.strip()


_IMPORT_ONLY = """\
from adroc.sim import _jit
calls = []
real = _jit.kernel_fingerprint
_jit.kernel_fingerprint = lambda: calls.append(1) or real()
import adroc.sim.closed_loop, adroc.sim.kernels  # every kernel module
from adroc.sim import env_kernel
print(len(calls), len(env_kernel.run_ticks_compiled.signatures))
"""


def test_importing_the_simulator_hashes_and_compiles_nothing() -> None:
    # The decorator only wraps: the kernel sources are hashed (to name the cache) and the
    # kernels compiled on their first call, not when their modules are imported.
    out = subprocess.run([sys.executable, "-c", _IMPORT_ONLY], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.split() == ["0", "0"]
