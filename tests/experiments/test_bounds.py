"""The dynamic time bound: each leg flown bang-bang through the vehicle's own dynamics."""

from __future__ import annotations

import math

import pytest

from adroc.experiments.bounds import (
    DT_S,
    approach_time_dynamic_bound_s,
    bang_bang_table,
    leg_time_s,
)
from adroc.experiments.rules import approach_time_lower_bound_s
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import (
    load_vehicle_profile,
    steady_surge_speed_m_s,
    steady_yaw_rate_rad_s,
)
from adroc.types import Command

CAP = 0.6


def _fly(switch_s: float, after: Command) -> tuple[float, float]:
    """Full surge for ``switch_s``, then ``after`` until at rest: (distance, time)."""
    v = Vehicle(load_vehicle_profile("loco"), DT_S)
    v.reset([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    v.set_command(Command(surge=CAP))
    t = 0.0
    while t < switch_s - 1e-9:
        v.step()
        t += DT_S
    v.set_command(after)
    while v.nu[0] > 0.02 and t < 60.0:  # coasting never quite stops: near rest
        v.step()
        t += DT_S
    return float(v.eta[0]), t


def test_the_table_is_what_the_vehicle_does_when_flown_that_way():
    covered, times, _ = bang_bang_table("loco", CAP, "surge")
    k = 100  # switch after 2 s
    x, t = _fly(k * DT_S, Command(surge=-CAP))
    assert x == pytest.approx(covered[k], abs=0.02)
    assert t == pytest.approx(times[k], abs=2 * DT_S)


def test_braking_with_reverse_thrust_beats_coasting_to_the_same_place():
    x, t_coast = _fly(1.0, Command.zero())
    assert leg_time_s("loco", CAP, "surge", x) < t_coast - 1.0


def test_the_dynamic_bound_is_above_the_kinematic_one_and_meets_it_on_long_legs():
    profile = load_vehicle_profile("loco")
    speed, rate = steady_surge_speed_m_s(profile, CAP), steady_yaw_rate_rad_s(profile, CAP)
    ratios = []
    for distance in (3.0, 6.0, 15.0, 40.0):
        kwargs = {"initial_distance_m": distance, "ideal_distance_m": 1.5,
                  "turn_angle_rad": math.radians(45)}
        kin = approach_time_lower_bound_s(**kwargs, yaw_rate_rad_s=rate, surge_speed_m_s=speed)
        dyn = approach_time_dynamic_bound_s(vehicle="loco", cap=CAP, **kwargs)
        assert dyn > kin
        ratios.append(dyn / kin)
    assert ratios == sorted(ratios, reverse=True) and ratios[-1] < 1.05
    assert leg_time_s("loco", CAP, "surge", 0.0) == 0.0


def test_turning_is_bounded_the_same_way():
    rate = steady_yaw_rate_rad_s(load_vehicle_profile("loco"), CAP)
    quarter = leg_time_s("loco", CAP, "yaw", math.pi / 2)
    assert math.pi / 2 / rate < quarter < math.pi / 2 / rate + 2.0


@pytest.mark.parametrize(("axis", "cap"), [("sway", 0.5), ("surge", 0.0), ("yaw", math.nan)])
def test_bad_arguments_are_refused(axis, cap):
    with pytest.raises(ValueError):
        bang_bang_table("loco", cap, axis)
