"""The simulated vehicle: a profile (data), the :class:`Vehicle` the world steps, helpers.

Frames: NED world (x north, y east, z down) [m]; body FRD (x forward, y to
starboard, z down); ZYX Euler angles (roll, pitch, yaw) [rad].  See
:mod:`adroc.sim.dynamics` for the model and :mod:`adroc.sim.thrusters` for
the chain from :class:`~adroc.types.Command` to thrust.

Profiles are TOML files in ``adroc/sim/profiles`` (``loco``, ``bluerov2``),
each citing its sources; :func:`load_vehicle_profile` reads a packaged name or
a path.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from adroc._validate import check_finite, check_in_range, check_non_negative, check_positive
from adroc.config.files import DataFiles, parse_table
from adroc.errors import ConfigError, DependencyNotInstalled, InputError
from adroc.sim import dynamics
from adroc.sim import vehicle_kernel as VK
from adroc.sim._jit import NUMBA_AVAILABLE
from adroc.sim.camera import CAMERA_TO_BODY
from adroc.sim.dynamics import FloatArray
from adroc.sim.thrusters import (
    MAX_THRUSTERS,
    Mixer,
    Saturation,
    ThrusterSpec,
    allocation_matrix,
    command_wrench,
    float_tuple,
    lag_coefficients,
    set_thrust,
    set_thrust_compiled,
)
from adroc.types import Command

MAX_DT_S = 0.02
Vector = Sequence[float] | FloatArray
"""Six numbers: a sequence or a numpy array."""

_PROFILE_KEYS = {
    "name", "mass_kg", "inertia_kg_m2", "cg_m", "cb_m", "weight_n", "buoyancy_n", "added_mass",
    "linear_damping", "quadratic_damping", "camera_position_m", "camera_rpy_deg",
    "mixer_saturation", "thrusters", "actuation",
}  # fmt: skip
_THRUSTER_KEYS = {
    "name", "position_m", "direction", "max_forward_n", "max_reverse_n", "time_constant_s",
    "mixing", "failed",
}  # fmt: skip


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
    """The ``[actuation]`` table: the ArduSub chain's figures (:mod:`adroc.sim.actuation`)."""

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
        )  # fmt: skip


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


_FILES = DataFiles(what="vehicle profile", kind="vehicle profile", package="adroc.sim",
                   folder="profiles", exclude_prefixes=("water_",), suffixes=(".toml",))


def profile_names() -> list[str]:
    """Names of the packaged vehicle profiles (the folder also holds ``water_*`` profiles)."""
    return list(_packaged_names())


@functools.cache
def _packaged_names() -> tuple[str, ...]:
    folder = resources.files("adroc.sim").joinpath("profiles")
    return tuple(sorted(
        p.name[:-5]
        for p in folder.iterdir()
        if p.name.endswith(".toml") and not p.name.startswith("water_")
    ))  # fmt: skip


def load_vehicle_profile(name_or_path: str | Path) -> VehicleProfile:
    """Load a packaged profile by name (``"loco"``, ``"bluerov2"``) or a TOML file by path."""
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text or "\\" in text:
        return vehicle_profile_from_dict(_FILES.load(Path(name_or_path)))  # `preset =` too
    if text not in _packaged_names():
        raise ConfigError(
            f"unknown vehicle profile {text!r}; available: {', '.join(profile_names())}"
        )
    return _packaged_profile(text)


@functools.cache
def _packaged_profile(name: str) -> VehicleProfile:
    """A packaged profile, parsed once per process (profiles are frozen)."""
    raw = resources.files("adroc.sim").joinpath("profiles", f"{name}.toml").read_text("utf-8")
    return vehicle_profile_from_dict(
        parse_table(raw, suffix=".toml", what="vehicle profile", where=name)
    )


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


class Vehicle:
    """A 6-DOF vehicle stepped at a fixed ``dt_s`` (RK4), driven through its mixer.

    ``jit`` selects the numba kernel (default: when numba is importable) or
    the plain-Python one; both give the same trajectory to rounding.
    """

    def __init__(self, profile: VehicleProfile, dt_s: float = 0.02, *, jit: bool | None = None):
        self.profile = profile
        self.dt_s = check_in_range(dt_s, "dt_s", 0.0, MAX_DT_S, low_open=True)
        use_jit = NUMBA_AVAILABLE if jit is None else bool(jit)
        if use_jit and not NUMBA_AVAILABLE:
            raise DependencyNotInstalled("numba", "sim")
        self.jit = use_jit
        n = len(profile.thrusters)
        thr = np.zeros((4, n))
        for i, t in enumerate(profile.thrusters):
            thr[2, i], thr[3, i] = lag_coefficients(t.time_constant_s, self.dt_s)
        arrays: list[Any] = [
            np.zeros(12), thr, allocation_matrix(profile.thrusters), np.zeros(6),
            profile.parameters(), np.zeros((dynamics.WORK_ROWS, dynamics.WORK_COLS)),
        ]  # fmt: skip
        if not use_jit:  # lists of floats are several times faster than arrays in pure Python
            arrays = [a.tolist() for a in arrays]
        self._state, self._thr, self._alloc, self._ext, self._params, self._work = arrays
        r = profile.camera_rpy_deg
        mount = dynamics.rotation_body_to_ned(*(math.radians(a) for a in r))
        aux = np.zeros(VK.N_AUX)
        aux[VK.A_YAW_INERTIA] = profile.mass_matrix[5, 5]
        aux[VK.A_YAW_DLIN] = profile.linear_damping[5]
        aux[VK.A_YAW_DQUAD] = profile.quadratic_damping[5]
        aux[VK.A_CAM : VK.A_CAM + 3] = profile.camera_position_m
        aux[VK.A_MOUNT : VK.A_MOUNT + 9] = (mount @ CAMERA_TO_BODY).ravel()
        self._aux: Any = aux if use_jit else aux.tolist()
        self._step: Callable[..., None] = (
            VK.vehicle_step_compiled if use_jit else VK.vehicle_step
        )
        self._camera_position: Callable[..., tuple[float, float, float]] = (
            VK.camera_position_compiled if use_jit else VK.camera_position
        )
        self._camera_rotation: Callable[..., None] = (
            VK.camera_rotation_compiled if use_jit else VK.camera_rotation
        )
        mixing = [t.mixing for t in profile.thrusters]
        limits = [[t.max_forward_n, t.max_reverse_n, 0.0] for t in profile.thrusters]
        self._mix_rows: Any = np.array(mixing, dtype=float) if use_jit else mixing
        self._limits: Any = np.array(limits) if use_jit else limits
        self._clip = profile.mixer_saturation == "clip"
        self._set_thrust: Callable[..., None] = set_thrust_compiled if use_jit else set_thrust
        self.reset([0.0] * 6)

    def reset(self, eta: Vector, nu: Vector | None = None) -> None:
        """Place the vehicle at pose ``eta`` (NED [m], ZYX [rad]) with body velocity ``nu``.

        Thrust, command, external push and clock go to zero; thruster failures
        return to the profile's ``failed`` flags.
        """
        eta_ = self._vector(eta, 6, "eta")
        nu_ = self._vector([0.0] * 6 if nu is None else nu, 6, "nu")
        self._state[:] = [*eta_, *nu_]
        thrusters = self.profile.thrusters
        for i, t in enumerate(thrusters):
            self._limits[i][2] = 1.0 if t.failed else 0.0  # the failure flag
        for row in (0, 1):
            self._thr[row][:] = [0.0] * len(thrusters)
        self._ext[:] = [0.0] * 6
        for i in (VK.A_STEPS, VK.A_PUSH, VK.A_PITCH_LIMITED):
            self._aux[i] = 0.0
        self._command = Command.zero()
        self._apply_command()

    @staticmethod
    def _vector(values: Vector, n: int, name: str) -> list[float]:
        out = [float(v) for v in values]
        if len(out) != n or not all(math.isfinite(v) for v in out):
            raise InputError(f"{name} must be {n} finite numbers, got {values!r}")
        return out

    def set_command(self, cmd: Command) -> None:
        """Set the thrust setpoints from a normalised command via the mixer (held until changed)."""
        if cmd is not self._command and cmd != self._command:
            self._command = cmd
            self._apply_command()

    def _apply_command(self) -> None:
        c = self._command
        self._set_thrust(self._thr, self._mix_rows, self._limits, c.surge, c.yaw, c.pitch,
                         self._clip)  # fmt: skip

    def set_thrust_setpoints_n(self, thrust_n: Sequence[float]) -> None:
        """Set each thruster's thrust setpoint [N] directly, bypassing the mixer.

        For an actuation chain that computes thrust itself (:mod:`adroc.sim.actuation`).
        Failed thrusters stay at 0.  Held until the next call, or until
        :meth:`set_command` is given a command different from the last one.
        """
        setpoint, limits = self._thr[1], self._limits
        if len(thrust_n) != len(limits):
            raise InputError(f"thrust_n needs {len(limits)} values, got {len(thrust_n)}")
        for i, value in enumerate(thrust_n):
            setpoint[i] = 0.0 if limits[i][2] or not math.isfinite(value) else float(value)

    def step(self, current_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Advance one ``dt_s`` in a constant ocean current (NED velocity [m/s])."""
        cn, ce, cd = current_ned_m_s
        self._step(
            self._state, self._thr, self._alloc, self._ext, self._aux, float(cn), float(ce),
            float(cd), self.dt_s, self._params, self._work,
        )  # fmt: skip

    @property
    def kernel_arrays(self) -> VK.VehicleArrays:
        """The kernel's arrays: state, thrust rows, allocation, wrench, aux, parameters, work."""
        return VK.VehicleArrays(self._state, self._thr, self._alloc, self._ext, self._aux,
                                self._params, self._work)  # fmt: skip

    def fail_thruster(self, index: int) -> None:
        """Fail thruster ``index`` now: its thrust drops to 0 and stays there until reset."""
        n = len(self._limits)
        if not 0 <= index < n:
            raise InputError(f"thruster index must be in [0, {n}), got {index!r}")
        self._limits[index][2] = 1.0
        self._thr[0][index] = 0.0
        self._apply_command()

    def push_yaw(self, angle_rad: float, duration_s: float = 1.0) -> None:
        """Push the vehicle round by ``angle_rad`` (positive: to starboard) over ``duration_s``.

        A scripted external yaw torque, like a diver turning the vehicle by
        hand: the feedforward torque ``N(t) = I psi_d'' + d_lin psi_d' +
        d_quad |psi_d'| psi_d'`` of a smooth profile ``psi_d(t) = A (1 -
        cos(pi t / T)) / 2``.  A vehicle at rest with no thrust ends the push
        turned by ``angle_rad`` with zero yaw rate; thrusters that fight it (a
        controller) make the turn smaller, as in water.  The duration is
        rounded to whole steps.
        """
        angle = check_finite(angle_rad, "angle_rad")
        n_steps = max(1, round(check_positive(duration_s, "duration_s") / self.dt_s))
        aux = self._aux
        aux[VK.A_PUSH], aux[VK.A_PUSH_START] = 1.0, aux[VK.A_STEPS]
        aux[VK.A_PUSH_STEPS], aux[VK.A_PUSH_ANGLE] = float(n_steps), angle

    @property
    def eta(self) -> FloatArray:
        """Pose (6,): NED position [m] and ZYX roll, pitch, yaw [rad] (a copy)."""
        return np.array(self._state[:6], dtype=float)

    @property
    def nu(self) -> FloatArray:
        """Body velocity (6,): (u, v, w) [m/s] over ground, FRD, and (p, q, r) [rad/s] (a copy)."""
        return np.array(self._state[6:], dtype=float)

    @property
    def thrust_n(self) -> FloatArray:
        """Actual thrust of each thruster after the lag [N] (a copy)."""
        return np.array(self._thr[0], dtype=float)

    @property
    def wrench_n(self) -> FloatArray:
        """Body wrench (6,) at the end of the last step, thrust plus push [N, N·m], FRD."""
        return np.array(self._work[7][:6], dtype=float)

    @property
    def time_s(self) -> float:
        """Simulated time since reset [s]."""
        return int(self._aux[VK.A_STEPS]) * self.dt_s

    @property
    def command(self) -> Command:
        """The command last set."""
        return self._command

    @property
    def failed(self) -> tuple[bool, ...]:
        """Failure flag of each thruster."""
        return tuple(bool(lim[2]) for lim in self._limits)

    @property
    def pitch_limited(self) -> bool:
        """True when the pitch guard (+-89 deg) clamped theta since reset."""
        return bool(self._aux[VK.A_PITCH_LIMITED])

    def camera_position_ned(self) -> tuple[float, float, float]:
        """Camera position in NED [m] as floats (cheaper than :meth:`camera_pose`)."""
        x, y, z = self._camera_position(self._state, self._aux)
        return float(x), float(y), float(z)

    def camera_to_ned(self) -> FloatArray:
        """Camera-to-NED rotation (3, 3) of the optical frame (``adroc.sim.camera``) now."""
        out = np.empty(9)
        self._camera_rotation(self._state, self._aux, out)
        return out.reshape(3, 3)

    def camera_pose(self) -> tuple[FloatArray, FloatArray]:
        """Camera position in NED [m], and ``R_body_to_ned @ R_mount`` (3, 3).

        The rotation maps camera-mount axes (body-aligned FRD for a zero
        mount rotation) to NED; the optical-frame convention is the camera
        model's (``adroc.sim.camera.CAMERA_TO_BODY``, a permutation, so the
        product with its transpose is exact).
        """
        return np.array(self.camera_position_ned()), self.camera_to_ned() @ CAMERA_TO_BODY.T
