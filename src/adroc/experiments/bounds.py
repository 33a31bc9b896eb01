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
table of each leg is grown once per vehicle and cap, as far as the legs asked need, and
cached (the whole surge table takes about half a second).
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


class _Manoeuvres:
    """The rest-to-rest manoeuvres of one axis, tabulated by switch step, grown on demand.

    ``covered[k]`` [m or rad] and ``times[k]`` [s] are those of the manoeuvre that switches
    from the full command (``cap`` on ``axis``) to its reverse after ``k`` steps and ends
    when the velocity reaches zero (``covered`` kept non-decreasing).  A table is grown
    only as far as the legs asked of it: a pool run needs half of it.
    """

    def __init__(self, vehicle: str, cap: float, axis: str) -> None:
        if axis not in ("surge", "yaw"):
            raise ValueError(f"axis must be 'surge' or 'yaw', got {axis!r}")
        if not (math.isfinite(cap) and 0.0 < cap <= 1.0):
            raise ValueError(f"cap must be in (0, 1], got {cap!r}")
        self._axis = axis
        self._reverse = Command(surge=-cap) if axis == "surge" else Command(yaw=-cap)
        self._vehicle = Vehicle(load_vehicle_profile(vehicle), DT_S)
        self._vehicle.reset([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
        self._vehicle.set_command(Command(surge=cap) if axis == "surge" else Command(yaw=cap))
        self.covered, self.times = [0.0], [0.0]
        self._last_k = int(round(LONGEST_LEG_S / DT_S))

    @property
    def complete(self) -> bool:
        """Whether every switch step up to :data:`LONGEST_LEG_S` is in the table."""
        return len(self.covered) > self._last_k

    def grow_past(self, goal: float) -> None:
        """Add manoeuvres until one covers more than ``goal``, or the table is complete."""
        axis = self._axis
        while self.covered[-1] <= goal and not self.complete:
            self._vehicle.step()
            braking = copy.deepcopy(self._vehicle)
            braking.set_command(self._reverse)
            steps = 0
            while _axis_value(braking, axis)[1] > 0.0 and steps * DT_S < _STOP_S:
                braking.step()
                steps += 1
            self.covered.append(max(self.covered[-1], _axis_value(braking, axis)[0]))
            self.times.append((len(self.times) + steps) * DT_S)

    @property
    def steady(self) -> float:
        """The velocity at the end of the full command phase (the table complete)."""
        return _axis_value(self._vehicle, self._axis)[1]


@lru_cache(maxsize=16)
def _manoeuvres(vehicle: str, cap: float, axis: str) -> _Manoeuvres:
    return _Manoeuvres(vehicle, cap, axis)


def bang_bang_table(vehicle: str, cap: float, axis: str
                    ) -> tuple[np.ndarray, np.ndarray, float]:
    """The whole table of one axis: (covered, time, steady velocity); see :class:`_Manoeuvres`."""
    table = _manoeuvres(vehicle, cap, axis)
    table.grow_past(math.inf)
    return np.array(table.covered), np.array(table.times), table.steady


def leg_time_s(vehicle: str, cap: float, axis: str, goal: float) -> float:
    """The shortest rest-to-rest time [s] to cover ``goal`` (>= 0) [m or rad] on ``axis``."""
    if goal <= 0.0:
        return 0.0
    table = _manoeuvres(vehicle, cap, axis)
    table.grow_past(goal)
    if goal <= table.covered[-1]:
        return float(np.interp(goal, table.covered, table.times))
    return float(table.times[-1] + (goal - table.covered[-1]) / table.steady)


def approach_time_dynamic_bound_s(*, vehicle: str, cap: float, initial_distance_m: float,
                                  ideal_distance_m: float, turn_angle_rad: float) -> float:
    """Turn in place, then travel to the ideal distance, each leg time-optimally [s]."""
    travel_m = max(0.0, initial_distance_m - ideal_distance_m)
    return (leg_time_s(vehicle, cap, "yaw", abs(turn_angle_rad))
            + leg_time_s(vehicle, cap, "surge", travel_m))
