"""The ArduSub actuation chain against closed forms (adroc.sim.vehicle.actuation)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from adroc.errors import ConfigError
from adroc.sim.vehicle.actuation import (
    ActuatedVehicle,
    ArduSubChain,
    actuation_params,
    dead_zoned,
    esc_thrust_n,
)
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import load_vehicle_profile
from adroc.types import Command

LOCO = load_vehicle_profile("loco")
P = actuation_params(LOCO.actuation)
ARM_M = 0.109  # LoCO's rear thrusters at y = +-0.109 m
X_UU, N_RR = 20.6, 8.5  # LoCO's quadratic surge and yaw drag


CONTINUOUS = dataclasses.replace(P, link_rate_hz=0.0)  # closed forms: no relay sampling


def settle(command: Command, seconds: float, params=CONTINUOUS) -> Vehicle:
    v = Vehicle(LOCO, 0.02)
    chain = ActuatedVehicle(v, params)
    for k in range(round(seconds / 0.02)):
        chain.apply(command, k * 0.02)
        v.step()
    return v


def thrust_at(offset_us: float) -> float:
    return esc_thrust_n(offset_us / 400.0, P)


def test_no_thrust_inside_the_esc_deadband_and_some_just_outside():
    for offset in (0.0, 10.0, 25.0, -25.0):
        assert thrust_at(offset) == 0.0
    assert thrust_at(26.0) > 0.0 and thrust_at(-26.0) < 0.0
    v = settle(Command(surge=0.06), 5.0)  # 24 us: inside the deadband
    assert v.nu[0] == 0.0 and v.eta[0] == 0.0


def test_the_thrust_curve_and_its_forward_reverse_asymmetry():
    assert esc_thrust_n(1.0, P) == pytest.approx(23.14)  # T100: 2.36 kgf
    assert esc_thrust_n(-1.0, P) == pytest.approx(-18.14)  # T100: 1.85 kgf
    s = (200.0 - 25.0) / 375.0
    assert esc_thrust_n(0.5, P) == pytest.approx(23.14 * s**2)
    linear = dataclasses.replace(P, curve_exponent=1.0)
    assert esc_thrust_n(0.5, linear) == pytest.approx(23.14 * s)


def test_steady_surge_speed_under_stabilize_matches_the_force_balance():
    v = settle(Command(surge=0.4), 30.0)
    thrust = 23.14 * ((160.0 - 25.0) / 375.0) ** 2  # each rear thruster
    assert v.nu[0] == pytest.approx(math.sqrt(2 * thrust / X_UU), rel=1e-3)
    assert abs(v.nu[5]) < 1e-3  # heading held


def test_steady_yaw_rate_under_stabilize_is_the_stick_rate_target():
    v = settle(Command(yaw=0.15), 20.0)
    # 60 us of stick, 40 us RC dead zone: (20 / 360) x 45 deg x ACRO_YAW_P 4.5 per second.
    target = math.radians(20.0 / 360.0 * 45.0 * 4.5)
    assert v.nu[5] == pytest.approx(target, rel=0.02)
    v = settle(Command(yaw=-0.15), 20.0)
    assert v.nu[5] == pytest.approx(-target, rel=0.02)


def test_a_yaw_rate_target_beyond_reach_settles_where_the_rate_loop_balances_drag():
    v = settle(Command(yaw=0.6), 20.0)
    # 240 us of stick: a 112.5 deg/s target LoCO cannot reach.  The heading target runs
    # max_heading_error_deg ahead, so the rate demand is the target plus 4.5 x 30 deg, the
    # integrator sits at its limit, and the steady rate r solves
    #   u = kp (demand - r) + imax,  arm (T_fwd(u) + T_rev(u)) = N_rr r^2.
    demand = math.radians(200.0 / 360.0 * 45.0 * 4.5) + 4.5 * math.radians(30.0)

    def excess(r: float) -> float:
        u = min(1.0, 0.18 * (demand - r) + 0.222)
        return ARM_M * (thrust_at(400 * u) - thrust_at(-400 * u)) - N_RR * r * r

    lo, hi = 0.0, 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) > 0 else (lo, mid)
    assert v.nu[5] == pytest.approx(lo, rel=0.01)
    full = math.sqrt(ARM_M * (23.14 + 18.14) / N_RR)  # both thrusters at full: not reached
    assert lo < full


def test_a_yaw_stick_inside_the_rc_dead_zone_holds_the_heading():
    assert dead_zoned(40.0, 40.0) == 0.0 and dead_zoned(-41.0, 40.0) < 0.0
    v = settle(Command(yaw=0.1), 5.0)  # 40 us
    assert abs(v.nu[5]) < 1e-6 and abs(v.eta[5]) < 1e-6


def test_manual_passes_the_yaw_stick_scaled_by_acro_yaw_p():
    chain = ArduSubChain([t.mixing for t in LOCO.thrusters], P, 0.02)
    assert chain.yaw_output(0.25, "manual", 0.0, 0.0) == pytest.approx(0.25)
    doubled = ArduSubChain([t.mixing for t in LOCO.thrusters],
                           dataclasses.replace(P, acro_yaw_p=9.0), 0.02)
    assert doubled.yaw_output(0.25, "manual", 0.0, 0.0) == pytest.approx(0.5)
    thrust = chain.thrust_n(0.0, 0.25, 0.0, "manual", 0.0, 0.0)
    assert thrust[0] == pytest.approx(thrust_at(100.0))  # port forward: nose to starboard
    assert thrust[1] == pytest.approx(thrust_at(-100.0))
    assert thrust[2] == 0.0


def test_the_pilot_relays_at_its_own_ticks():
    v = Vehicle(LOCO, 0.02)
    chain = ActuatedVehicle(v, dataclasses.replace(P, link_rate_hz=10.0, link_phase_s=0.05))
    chain.apply(Command(surge=0.5), 0.0)
    chain.apply(Command(surge=0.5), 0.02)
    assert list(v.kernel_arrays[1][1]) == [0.0, 0.0, 0.0]  # first pilot tick at 0.05 s
    chain.apply(Command(surge=0.5), 0.06)
    assert v.kernel_arrays[1][1][0] == pytest.approx(thrust_at(200.0))
    chain.apply(Command(surge=0.0), 0.08)  # ADROC changes; the pilot relays it at 0.15 s
    assert v.kernel_arrays[1][1][0] == pytest.approx(thrust_at(200.0))
    chain.apply(Command(surge=0.0), 0.16)
    assert v.kernel_arrays[1][1][0] == 0.0


def test_latency_delays_the_pilot_input():
    v = Vehicle(LOCO, 0.02)
    chain = ActuatedVehicle(v, dataclasses.replace(P, latency_s=0.1, link_rate_hz=0.0))
    chain.apply(Command(surge=0.5), 0.0)
    assert list(v.kernel_arrays[1][1]) == [0.0, 0.0, 0.0]
    for k in range(1, 5):
        chain.apply(Command(surge=0.5), 0.02 * k)
    assert list(v.kernel_arrays[1][1]) == [0.0, 0.0, 0.0]
    chain.apply(Command(surge=0.5), 0.1)
    assert v.kernel_arrays[1][1][0] == pytest.approx(thrust_at(200.0))


def test_the_packaged_profiles_carry_valid_tables_and_bad_ones_are_refused():
    for name in ("loco", "bluerov2"):
        params = actuation_params(load_vehicle_profile(name).actuation)
        assert params.model == "ideal"  # published results use the linear map
    with pytest.raises(ConfigError, match="unknown key actuation.deadband"):
        actuation_params({"deadband": 3})
    with pytest.raises(ConfigError, match="actuation.curve_exponent"):
        actuation_params({"curve_exponent": 9.0})
    with pytest.raises(ConfigError, match="actuation.model"):
        actuation_params({"model": "real"})


def test_ideal_actuation_is_the_default_and_ardusub_changes_the_run():
    from adroc.config import load_preset
    from adroc.sim.closed_loop import run_adroc
    from adroc.sim.scenario import Scenario

    cfg = load_preset("paper")
    runs = [run_adroc(Scenario(distance_m=6.0, angle_deg=45.0, actuation=a), cfg, seed=3,
                      log=False) for a in (None, "ideal", "ardusub")]
    assert runs[0].transitions == runs[1].transitions
    assert runs[0].end_time_s == runs[1].end_time_s
    assert runs[2].end_time_s != runs[0].end_time_s
