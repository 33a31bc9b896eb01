"""The vehicle profiles' thrust curves are the fits of the public data they cite.

``docs/results/pool-ardusub/fit_thrust_curve.py`` holds the data and the fit
(docs/sources.md#actuation-chain); a profile whose exponent drifts from its fit fails here.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from adroc.sim.vehicle.actuation import actuation_params
from adroc.sim.vehicle.profile import load_vehicle_profile

SCRIPT = Path(__file__).resolve().parents[2] / "docs/results/pool-ardusub/fit_thrust_curve.py"


def load_fit():
    spec = importlib.util.spec_from_file_location("fit_thrust_curve", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_fit_recovers_a_known_exponent():
    fit = load_fit()
    offset = np.linspace(30.0, 400.0, 40)
    thrust = 2.0 * ((offset - 25.0) / 375.0) ** 1.7
    exponent, error = fit.fit_exponent(offset, thrust, 25.0)
    assert exponent == pytest.approx(1.7, abs=1e-3) and error < 1e-3
    exponent, _ = fit.fit_exponent(-offset, -thrust, 25.0)  # a reverse half
    assert exponent == pytest.approx(1.7, abs=1e-3)


@pytest.mark.parametrize(("vehicle", "thruster"), [("loco", "T100"), ("bluerov2", "T200")])
def test_each_profile_uses_its_thrusters_fitted_exponents(vehicle: str, thruster: str):
    fits = load_fit().fits()
    p = actuation_params(load_vehicle_profile(vehicle).actuation)
    assert p.thruster == thruster
    reverse = p.curve_exponent if p.reverse_curve_exponent is None else p.reverse_curve_exponent
    assert p.curve_exponent == pytest.approx(fits[f"{thruster} forward"][0], abs=0.02)
    assert reverse == pytest.approx(fits[f"{thruster} reverse"][0], abs=0.02)
    assert p.esc_deadband_us == (25.0 if thruster == "T100" else 39.0)
