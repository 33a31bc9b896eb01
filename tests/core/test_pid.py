from __future__ import annotations

import math

import pytest

from adroc.config import PIDConfig
from adroc.core.pid import PID


def test_proportional_term_by_hand():
    pid = PID(PIDConfig(kp=0.5), output_limit=1.0)
    assert pid.update(0.4, 0.1) == pytest.approx(0.2)
    assert pid.components.p == pytest.approx(0.2)


def test_integral_term_by_hand_and_anti_windup():
    pid = PID(PIDConfig(ki=1.0, integral_limit=0.25), output_limit=1.0)
    assert pid.update(1.0, 0.1) == pytest.approx(0.1)
    assert pid.update(1.0, 0.1) == pytest.approx(0.2)
    for _ in range(50):
        out = pid.update(1.0, 0.1)
    assert out == pytest.approx(0.25)  # clamped integral
    # After windup is clamped, a reversed error acts at once.
    assert pid.update(-1.0, 0.1) == pytest.approx(0.15)


def test_derivative_term_unfiltered_by_hand_and_no_kick_on_first_sample():
    pid = PID(PIDConfig(kd=0.1, derivative_tau_s=0.0), output_limit=1.0)
    assert pid.update(0.5, 0.1) == 0.0  # no derivative on the first sample
    assert pid.update(0.7, 0.1) == pytest.approx(0.1 * (0.2 / 0.1))


def test_derivative_filter_is_first_order_low_pass():
    pid = PID(PIDConfig(kd=1.0, derivative_tau_s=0.1), output_limit=10.0)
    pid.update(0.0, 0.1)
    # raw derivative 1.0/0.1 = 10; alpha = 0.1 / (0.1 + 0.1) = 0.5
    assert pid.update(1.0, 0.1) == pytest.approx(5.0)
    # raw derivative now 0: filtered decays by half
    assert pid.update(1.0, 0.1) == pytest.approx(2.5)


def test_deadzone_zeroes_small_errors():
    pid = PID(PIDConfig(kp=1.0, deadzone=0.05), output_limit=1.0)
    assert pid.update(0.04, 0.1) == 0.0
    assert pid.update(-0.04, 0.1) == 0.0
    assert pid.update(0.06, 0.1) == pytest.approx(0.06)


def test_sign_flips_the_output_and_the_limit_is_symmetric():
    pid = PID(PIDConfig(kp=10.0, sign=-1.0), output_limit=0.6)
    assert pid.update(1.0, 0.1) == pytest.approx(-0.6)
    assert pid.update(-1.0, 0.1) == pytest.approx(0.6)


def test_non_finite_error_or_dt_returns_zero_without_touching_state():
    pid = PID(PIDConfig(kp=1.0, ki=1.0), output_limit=1.0)
    pid.update(0.5, 0.1)
    samples = pid.samples
    assert pid.update(float("nan"), 0.1) == 0.0
    assert pid.update(0.5, float("inf")) == 0.0
    assert pid.update(0.5, -1.0) == 0.0
    assert pid.samples == samples


def test_reset_clears_state_and_repr_shows_gains():
    pid = PID(PIDConfig(kp=0.8, kd=0.04), output_limit=0.6)
    pid.update(0.3, 0.1)
    pid.reset()
    assert pid.samples == 0 and pid.components.p == 0.0
    assert repr(pid) == "PID(kp=0.8, ki=0.0, kd=0.04, sign=+1, limit=0.6)"


def test_a_zero_dt_is_a_sample_with_the_p_term_new_and_i_and_d_held():
    # The docstring's rule (issue 10: it said a non-positive dt returns 0).
    pid = PID(PIDConfig(kp=2.0, ki=0.5, kd=0.1, derivative_tau_s=0.0), output_limit=100.0)
    pid.update(1.0, 0.0)
    pid.update(2.0, 0.1)  # integral 0.2, derivative 10
    held_i, held_d = pid.components.i, pid.components.d
    out = pid.update(3.0, 0.0)
    assert out == pytest.approx(2.0 * 3.0 + held_i + held_d) and out != 0.0
    assert (pid.components.i, pid.components.d) == (held_i, held_d) and pid.samples == 3
    assert pid.update(3.0, 0.1) == pytest.approx(2.0 * 3.0 + 0.5 * 0.5 + 0.1 * 0.0)
    before = (pid.components, pid.samples)
    assert pid.update(5.0, -0.1) == 0.0 and pid.update(5.0, math.inf) == 0.0
    assert (pid.components, pid.samples) == before
