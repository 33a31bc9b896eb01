"""A dynamic lower bound on the approach time: what the vehicle's own thrust allows.

:func:`adroc.experiments.rules.approach_time_lower_bound_s` is kinematic: it turns at
the capped steady yaw rate and travels at the capped steady speed from the first
instant, so no vehicle meets it.  This bound keeps its shape (turn in place, then
travel straight) but flies each leg time-optimally through the simulated vehicle's
own dynamics: the full capped command until the switch, then the full reverse
command until the vehicle is at rest, the switch chosen so that it stops exactly at
the goal (bang-bang, the time-optimal control of a one-axis system with bounded
thrust: docs/sources.md#time-bounds).  It is what a perfect controller with perfect,
instant perception could do on that path, so the time it leaves to ADROC is the cost of
its perception and its decisions, not of the hull.

The legs are flown with the ideal actuation (the linear map), from rest, level; the
table of each leg is computed once per vehicle and cap (about a second) and cached.
"""

from __future__ import annotations

import copy
import math
from functools import lru_cache

import numpy as np

from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import load_vehicle_profile
from adroc.types import Command

DT_S = 0.02
"""Step of the manoeuvres [s] (the simulator's physics step)."""
LONGEST_LEG_S = 16.0
"""Longest full-command phase tabulated [s]; beyond it a leg goes on at the steady speed."""
_STOP_S = 30.0
"""Longest braking phase [s] (a guard: the vehicles here stop in 1-3 s)."""


def _axis_value(vehicle: Vehicle, axis: str) -> tuple[float, float]:
    """(position, velocity) of the vehicle on ``axis``: surge (x, u) or yaw (yaw, r)."""
    eta, nu = vehicle.eta, vehicle.nu
    return (float(eta[0]), float(nu[0])) if axis == "surge" else (float(eta[5]), float(nu[5]))


@lru_cache(maxsize=16)
def bang_bang_table(vehicle: str, cap: float, axis: str
                    ) -> tuple[np.ndarray, np.ndarray, float]:
    """Rest-to-rest manoeuvres on one axis: (covered, time, steady velocity).

    ``covered[k]`` [m or rad] and ``time[k]`` [s] are those of the manoeuvre that
    switches from the full command (``cap`` on ``axis``) to its reverse after ``k``
    steps and ends when the velocity reaches zero.
    """
    if axis not in ("surge", "yaw"):
        raise ValueError(f"axis must be 'surge' or 'yaw', got {axis!r}")
    if not (math.isfinite(cap) and 0.0 < cap <= 1.0):
        raise ValueError(f"cap must be in (0, 1], got {cap!r}")
    forward = Command(surge=cap) if axis == "surge" else Command(yaw=cap)
    reverse = Command(surge=-cap) if axis == "surge" else Command(yaw=-cap)
    v = Vehicle(load_vehicle_profile(vehicle), DT_S)
    v.reset([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    v.set_command(forward)
    covered, times = [0.0], [0.0]
    for k in range(1, int(round(LONGEST_LEG_S / DT_S)) + 1):
        v.step()
        braking = copy.deepcopy(v)
        braking.set_command(reverse)
        steps = 0
        while _axis_value(braking, axis)[1] > 0.0 and steps * DT_S < _STOP_S:
            braking.step()
            steps += 1
        covered.append(_axis_value(braking, axis)[0])
        times.append((k + steps) * DT_S)
    steady = _axis_value(v, axis)[1]
    return np.maximum.accumulate(np.array(covered)), np.array(times), steady


def leg_time_s(vehicle: str, cap: float, axis: str, goal: float) -> float:
    """The shortest rest-to-rest time [s] to cover ``goal`` (>= 0) [m or rad] on ``axis``."""
    if goal <= 0.0:
        return 0.0
    covered, times, steady = bang_bang_table(vehicle, cap, axis)
    if goal <= covered[-1]:
        return float(np.interp(goal, covered, times))
    return float(times[-1] + (goal - covered[-1]) / steady)


def approach_time_dynamic_bound_s(*, vehicle: str, cap: float, initial_distance_m: float,
                                  ideal_distance_m: float, turn_angle_rad: float) -> float:
    """Turn in place, then travel to the ideal distance, each leg time-optimally [s]."""
    travel_m = max(0.0, initial_distance_m - ideal_distance_m)
    return (leg_time_s(vehicle, cap, "yaw", abs(turn_angle_rad))
            + leg_time_s(vehicle, cap, "surge", travel_m))
