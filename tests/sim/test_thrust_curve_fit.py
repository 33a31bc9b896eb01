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
    assert p.curve_exponent == pytest.approx(fits[f"{thruster} forward"][0], abs=0.02)
    assert p.reverse_exponent == pytest.approx(fits[f"{thruster} reverse"][0], abs=0.02)
    assert p.esc_deadband_us == (25.0 if thruster == "T100" else 39.0)


def test_a_users_table_is_fitted_half_by_half(tmp_path: Path):
    fit = load_fit()
    pwm = np.arange(1100, 1901, 20)
    offset = pwm - 1500.0
    s = np.clip((np.abs(offset) - 30.0) / 370.0, 0.0, None)
    thrust = np.where(offset > 0, 4.0 * s**1.4, -3.0 * s**1.8)
    table = tmp_path / "thrust.csv"
    rows = "".join(f"{p},{t}\n" for p, t in zip(pwm, thrust, strict=True))
    table.write_text("pwm_us,thrust_kgf\n" + rows)
    fits = fit.fit_table(str(table), 30.0)
    assert fits["forward"][0] == pytest.approx(1.4, abs=2e-3)
    assert fits["reverse"][0] == pytest.approx(1.8, abs=2e-3)
    for bad in ("", "pwm,thrust\n1500,0\n"):
        table.write_text(bad)
        with pytest.raises(SystemExit, match="thrust.csv"):
            fit.fit_table(str(table), 30.0)
    with pytest.raises(SystemExit, match="missing.csv"):
        fit.fit_table(str(tmp_path / "missing.csv"), 30.0)
