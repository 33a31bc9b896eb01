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
    assert esc_thrust_n(0.5, P) == pytest.approx(23.14 * s**1.25)  # LoCO's T100 fit
    assert esc_thrust_n(-0.5, P) == pytest.approx(-18.14 * s**1.5)  # reverse: its own exponent
    linear = dataclasses.replace(P, curve_exponent=1.0, reverse_curve_exponent=None)
    assert esc_thrust_n(0.5, linear) == pytest.approx(23.14 * s)
    assert esc_thrust_n(-0.5, linear) == pytest.approx(-18.14 * s)  # None: the forward one


def test_the_reverse_curve_exponent_is_validated_with_its_name():
    for bad in (0.1, 5.0, math.nan, math.inf):
        with pytest.raises(ConfigError, match="actuation.reverse_curve_exponent"):
            actuation_params({**LOCO.actuation, "reverse_curve_exponent": bad})
    with pytest.raises(ConfigError, match="actuation.reverse_curve_exponent"):
        actuation_params({**LOCO.actuation, "reverse_curve_exponent": "steep"})


def test_steady_surge_speed_under_stabilize_matches_the_force_balance():
    v = settle(Command(surge=0.4), 30.0)
    thrust = 23.14 * ((160.0 - 25.0) / 375.0) ** 1.25  # each rear thruster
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
    # max_heading_error_deg ahead, so the rate demand is the target plus 6 x 20 deg (ArduSub's
    # ATC_ANG_YAW_P times ArduPilot's yaw-error clamp), the integrator sits at its limit, and
    # the steady rate r solves
    #   u = kp (demand - r) + imax,  arm (T_fwd(u) + T_rev(u)) = N_rr r^2.
    assert (P.angle_yaw_p, P.max_heading_error_deg) == (6.0, 20.0)
    demand = math.radians(200.0 / 360.0 * 45.0 * 4.5) + 6.0 * math.radians(20.0)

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


def turn_then_centre(params, turn_s: float = 3.0, after_s: float = 6.0):
    """Yaw at 0.6 for ``turn_s``, then centre the stick for ``after_s``.

    Returns the heading at release, the headings after it (one a step), and the chain's
    heading target at the end.
    """
    v = Vehicle(LOCO, 0.02)
    chain = ActuatedVehicle(v, params)
    steps = round(turn_s / 0.02)
    for k in range(steps):
        chain.apply(Command(yaw=0.6), k * 0.02)
        v.step()
    released, after = float(v.eta[5]), []
    for k in range(steps, steps + round(after_s / 0.02)):
        chain.apply(Command.zero(), k * 0.02)
        v.step()
        after.append(float(v.eta[5]))
    return released, after, chain.chain.heading_target_rad


def test_stabilize_holds_the_heading_reached_250_ms_after_the_stick_centres():
    # ArduSub (mode_stabilize.cpp): zero rate for 250 ms, the heading to hold following the
    # vehicle, then hold that heading; the heading target that ran up to 20 deg ahead is dropped.
    released, after, target = turn_then_centre(CONTINUOUS)
    # The chain is called before each step: the held heading is the one after 12 steps.
    assert target == pytest.approx(after[round(0.25 / 0.02) - 2], abs=1e-12)
    assert 0.0 < math.degrees(target - released) < 10.0  # 0.58 rad/s for 0.25 s, braking
    # Going back to the led heading target instead (heading_settle_s = 0): it stays about the
    # clamp's 20 deg past the heading at release, and the vehicle turns on further.
    b_released, b_after, b_target = turn_then_centre(
        dataclasses.replace(CONTINUOUS, heading_settle_s=0.0))
    assert b_released == released
    assert math.degrees(b_target - b_released) > 15.0
    assert max(b_after) - b_released > max(after) - released + math.radians(5.0)


def test_stabilize_entered_after_manual_holds_the_heading_it_is_entered_at():
    # A heading held in an earlier STABILIZE spell is forgotten in MANUAL: re-entered with
    # the stick centred, STABILIZE holds the heading of the moment it is entered.
    chain = ArduSubChain([t.mixing for t in LOCO.thrusters], P, 0.02)
    chain.yaw_output(0.6, "stabilize", 0.0, 0.0)
    for _ in range(20):  # stick centred: the heading at 0.0 becomes the one held
        chain.yaw_output(0.0, "stabilize", 0.0, 0.0)
    assert chain.heading_target_rad == 0.0
    chain.yaw_output(0.3, "manual", 1.0, 0.0)  # turned by hand to 1 rad
    for _ in range(20):
        out = chain.yaw_output(0.0, "stabilize", 1.0, 0.0)
    assert chain.heading_target_rad == 1.0 and abs(out) < 0.01  # (the rate integrator's rest)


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


def test_turning_in_place_on_unequal_thrusters_creeps_forward_and_a_small_reverse_cancels_it():
    # LoCO yaws on its two rear T100s, one forward and one reverse; reverse thrust is the
    # weaker (1.85 against 2.36 kgf, and s^1.5 against s^1.25), so turning in place pushes it
    # ahead. docs/sources.md#plus-control: about -0.08 of surge cancels it behind STABILIZE.
    sweep = settle(Command(yaw=0.526), 20.0)
    assert 0.3 < sweep.nu[0] < 0.4 and sweep.nu[5] > 0.5
    cancelled = settle(Command(surge=-0.08, yaw=0.526), 20.0)
    assert abs(cancelled.nu[0]) < 0.05 and cancelled.nu[5] > 0.5
    equal = dataclasses.replace(CONTINUOUS, max_reverse_n=P.max_forward_n,
                                reverse_curve_exponent=None)
    assert abs(settle(Command(yaw=0.526), 20.0, equal).nu[0]) < 1e-9  # equal thrusters: none
