"""A simulated vehicle's profile (data) and the steady speeds it implies.

Profiles are TOML files in ``adroc/sim/profiles/vehicles`` (``loco``,
``bluerov2``), each citing its sources; :func:`load_vehicle_profile` reads a
bundled name or a path (:mod:`adroc.sim.profile_files`).  Frames and units as in
:mod:`adroc.sim.vehicle.model`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from adroc._validate import check_non_negative, check_positive
from adroc.errors import ConfigError
from adroc.sim.profile_files import bundled_names, is_path, profile_data
from adroc.sim.vehicle import dynamics
from adroc.sim.vehicle.dynamics import FloatArray
from adroc.sim.vehicle.thrusters import (
    MAX_THRUSTERS,
    Mixer,
    Saturation,
    ThrusterSpec,
    command_wrench,
    float_tuple,
)
from adroc.types import Command

_PROFILE_KEYS = {
    "name", "mass_kg", "inertia_kg_m2", "cg_m", "cb_m", "weight_n", "buoyancy_n", "added_mass",
    "linear_damping", "quadratic_damping", "camera_position_m", "camera_rpy_deg",
    "mixer_saturation", "thrusters", "actuation",
}
_THRUSTER_KEYS = {
    "name", "position_m", "direction", "max_forward_n", "max_reverse_n", "time_constant_s",
    "mixing", "failed",
}


@dataclass(frozen=True)
class VehicleProfile:
    """Everything the simulator needs to know about one vehicle (frozen, validated).

    Body-frame quantities are FRD about the body origin.  Damping and added
    mass are positive magnitudes, in the order (surge, sway, heave, roll,
    pitch, yaw): ``added_mass[0] = -X_udot`` [kg], ``added_mass[5] = -N_rdot``
    [kg·m²]; ``linear_damping[0] = -X_u`` [N·s/m]; ``quadratic_damping[0] =
    -X_u|u|`` [N·s²/m²] (rotational axes in N·m·s/rad and N·m·s²/rad²).
    In a profile file ``weight_n`` defaults to ``mass_kg * 9.81`` and
    ``buoyancy_n`` to the weight (neutral buoyancy).
    """

    name: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    """Diagonal inertia about the body origin [kg·m²]."""
    weight_n: float
    buoyancy_n: float
    thrusters: tuple[ThrusterSpec, ...]
    cg_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Centre of gravity r_g, body frame [m] (z_g > 0: below the origin)."""
    cb_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Centre of buoyancy r_b, body frame [m]."""
    added_mass: tuple[float, ...] = (0.0,) * 6
    linear_damping: tuple[float, ...] = (0.0,) * 6
    quadratic_damping: tuple[float, ...] = (0.0,) * 6
    camera_position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Camera mount position, body frame [m]."""
    camera_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Camera mount rotation (ZYX roll, pitch, yaw) relative to the body axes [deg]."""
    mixer_saturation: Saturation = "scale"
    actuation: Mapping[str, Any] = field(default_factory=dict, compare=False, hash=False)
    """The ``[actuation]`` table: the ArduSub chain's figures (:mod:`.actuation`)."""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"name must be a non-empty string, got {self.name!r}")
        check_positive(self.mass_kg, "mass_kg")
        inertia = float_tuple(self.inertia_kg_m2, 3, "inertia_kg_m2")
        for v in inertia:
            check_positive(v, "inertia_kg_m2")
        set_ = object.__setattr__
        set_(self, "inertia_kg_m2", inertia)
        for key in ("cg_m", "cb_m", "camera_position_m", "camera_rpy_deg"):
            set_(self, key, float_tuple(getattr(self, key), 3, key))
        for key in ("added_mass", "linear_damping", "quadratic_damping"):
            values = float_tuple(getattr(self, key), 6, key)
            for v in values:
                check_non_negative(v, key)
            set_(self, key, values)
        check_positive(self.weight_n, "weight_n")
        check_non_negative(self.buoyancy_n, "buoyancy_n")
        Mixer([], self.mixer_saturation)  # validates the saturation mode
        if np.linalg.eigvalsh(self.mass_matrix).min() <= 0.0:
            raise ConfigError(
                f"inertia_kg_m2 {inertia} is too small for cg_m {self.cg_m} and mass_kg "
                f"{self.mass_kg}: the inertia about the centre of gravity must be positive"
            )
        if not 1 <= len(self.thrusters) <= MAX_THRUSTERS:
            raise ConfigError(
                f"thrusters must list 1 to {MAX_THRUSTERS} thrusters, got {len(self.thrusters)}"
            )
        set_(self, "thrusters", tuple(self.thrusters))

    @property
    def mixing_matrix(self) -> FloatArray:
        """Mixing matrix (n_thrusters, 3): rows thrusters, columns surge, yaw, pitch."""
        return np.array([t.mixing for t in self.thrusters], dtype=float)

    @property
    def mass_matrix(self) -> FloatArray:
        """``M = M_RB + M_A`` (6, 6)."""
        return dynamics.mass_matrix(self.mass_kg, self.inertia_kg_m2, self.added_mass, self.cg_m)

    def parameters(self) -> FloatArray:
        """Flat parameter vector of the dynamics kernel (``M^-1`` precomputed)."""
        return dynamics.pack_parameters(
            mass_kg=self.mass_kg, inertia_kg_m2=self.inertia_kg_m2, added_mass=self.added_mass,
            linear_damping=self.linear_damping, quadratic_damping=self.quadratic_damping,
            weight_n=self.weight_n, buoyancy_n=self.buoyancy_n,
            cg_m=self.cg_m, cb_m=self.cb_m,
        )


def vehicle_profile_from_dict(data: Mapping[str, Any]) -> VehicleProfile:
    """Build and validate a profile from plain data (as read from TOML)."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"a vehicle profile must be a table, got {data!r}")
    for key, value in data.items():
        if key not in _PROFILE_KEYS:
            raise ConfigError(
                f"unknown profile key {key!r} (value {value!r}); "
                f"known: {', '.join(sorted(_PROFILE_KEYS))}"
            )
    raw_thrusters = data.get("thrusters")
    if not isinstance(raw_thrusters, list) or not raw_thrusters:
        raise ConfigError(f"thrusters must be a non-empty list of tables, got {raw_thrusters!r}")
    thrusters = []
    for i, t in enumerate(raw_thrusters):
        if not isinstance(t, Mapping):
            raise ConfigError(f"thrusters[{i}] must be a table, got {t!r}")
        for key, value in t.items():
            if key not in _THRUSTER_KEYS:
                raise ConfigError(
                    f"unknown key thrusters[{i}].{key} (value {value!r}); "
                    f"known: {', '.join(sorted(_THRUSTER_KEYS))}"
                )
        missing = _THRUSTER_KEYS - {"failed"} - set(t)
        if missing:
            raise ConfigError(f"thrusters[{i}] is missing {', '.join(sorted(missing))}")
        thrusters.append(ThrusterSpec(**t))
    missing = {"name", "mass_kg", "inertia_kg_m2"} - set(data)
    if missing:
        raise ConfigError(f"vehicle profile is missing {', '.join(sorted(missing))}")
    fields = {k: v for k, v in data.items() if k != "thrusters"}
    if "weight_n" not in fields:
        fields["weight_n"] = check_positive(fields["mass_kg"], "mass_kg") * dynamics.GRAVITY_M_S2
    fields.setdefault("buoyancy_n", fields["weight_n"])
    return VehicleProfile(thrusters=tuple(thrusters), **fields)


def profile_names() -> list[str]:
    """Names of the bundled vehicle profiles (``loco``, ``bluerov2``)."""
    return list(bundled_names("vehicle"))


def load_vehicle_profile(name_or_path: str | Path) -> VehicleProfile:
    """Load a bundled profile by name (``"loco"``, ``"bluerov2"``) or a TOML file by path."""
    if not is_path(name_or_path):
        return _bundled_profile(str(name_or_path))
    data, _ = profile_data("vehicle", name_or_path)
    return vehicle_profile_from_dict(data)


@functools.cache
def _bundled_profile(name: str) -> VehicleProfile:
    """A bundled profile, parsed once per process (profiles are frozen)."""
    data, _ = profile_data("vehicle", name)
    return vehicle_profile_from_dict(data)


def _balance(linear: float, quadratic: float, load: float) -> float:
    """Solve ``linear * x + quadratic * |x| x = load`` for x (stable form)."""
    if load == 0.0:
        return 0.0
    denom = linear + math.sqrt(linear * linear + 4.0 * quadratic * abs(load))
    if denom == 0.0:
        return math.copysign(math.inf, load)
    return 2.0 * load / denom


def steady_surge_speed_m_s(profile: VehicleProfile, command: float) -> float:
    """Forward speed [m/s] at a constant surge command, from the surge force balance.

    Solves ``X_thrust = d_lin u + d_quad |u| u`` with the steady thrust of
    ``Command(surge=command)`` through the profile's mixer (failed thrusters
    give nothing).  Pitch and heave coupling are ignored.
    """
    return _steady(profile, Command(surge=command), 0)


def steady_yaw_rate_rad_s(profile: VehicleProfile, command: float) -> float:
    """Turn-in-place yaw rate [rad/s] at a constant yaw command, from the yaw torque balance.

    Positive is a turn to starboard (nose right).  Any surge or sway force the
    command also makes (asymmetric forward/reverse thrust) is ignored.
    """
    return _steady(profile, Command(yaw=command), 5)


def _steady(profile: VehicleProfile, command: Command, axis: int) -> float:
    """Steady velocity on body ``axis`` where the command's thrust balances that axis' drag."""
    mixer = Mixer([t.mixing for t in profile.thrusters], profile.mixer_saturation)
    load = float(command_wrench(profile.thrusters, mixer, command)[axis])
    return _balance(profile.linear_damping[axis], profile.quadratic_damping[axis], load)
