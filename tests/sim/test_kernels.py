"""The compiled kernels: one explicit signature each, compiled up front, announced when cold."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from adroc.config import load_preset
from adroc.sim import _jit
from adroc.sim.closed_loop import run_adroc
from adroc.sim.env import DiverApproachEnv
from adroc.sim.kernels import ANNOUNCEMENT, ENTRY_POINTS, prepare_kernels
from adroc.sim.scenario import Scenario
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import load_vehicle_profile

needs_numba = pytest.mark.skipif(not _jit.NUMBA_AVAILABLE, reason="numba is not installed")


@needs_numba
def test_each_kernel_has_one_specialisation_the_one_the_simulator_calls():
    prepare_kernels(progress=False)
    run_adroc(Scenario(distance_m=6, angle_deg=45), load_preset("paper"), seed=1, log=True)
    Vehicle(load_vehicle_profile("loco")).step()
    env = DiverApproachEnv(Scenario())
    env.reset(seed=1)
    env.perception.poll(5.0)
    counts = {e.name: len(e.dispatcher().signatures) for e in ENTRY_POINTS}
    assert counts == {e.name: 1 for e in ENTRY_POINTS}


def test_argument_types_refuse_an_unknown_token():
    if not _jit.NUMBA_AVAILABLE:
        pytest.skip("numba is not installed")
    assert len(_jit.argument_types("a1 a2 r3 f i b")) == 6
    with pytest.raises(ValueError, match="unknown argument type 'x9'"):
        _jit.argument_types("a1 x9")


def test_argument_types_name_the_bundles_of_arrays():
    if not _jit.NUMBA_AVAILABLE:
        pytest.skip("numba is not installed")
    import numba
    import numpy as np

    from adroc.sim.kernels import bundles
    from adroc.sim.perception.state import CameraPose

    (pose,) = _jit.argument_types("CameraPose(f f f a1)", bundles())
    assert pose == numba.typeof(CameraPose(0.0, 1.0, 2.0, np.zeros(9)))
    assert len(_jit.argument_types("a1 CameraPose(f f f a1) f", bundles())) == 3
    for bad, message in (("CameraPose(f f", "unclosed"), ("f )", "unbalanced"),
                         ("Nope(f)", "unknown argument type 'Nope'")):
        with pytest.raises(ValueError, match=message):
            _jit.argument_types(bad, bundles())


_PROBE = "from adroc.sim.kernels import prepare_kernels; print(prepare_kernels(progress=True))"


@needs_numba
@pytest.mark.slow
def test_a_first_run_announces_the_compile_and_a_second_is_quiet(tmp_path):
    env = {**os.environ, "ADROC_CACHE_DIR": str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                           text=True, check=True, timeout=600) for _ in range(2)]
    cold, warm = runs
    assert ANNOUNCEMENT in cold.stderr and "100%" in cold.stderr
    assert float(cold.stdout) > 0  # seconds spent compiling
    assert ANNOUNCEMENT not in warm.stderr and warm.stdout.strip() == "None"
