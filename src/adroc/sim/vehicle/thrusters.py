"""Thrusters, the command mixer and the thrust allocation of a simulated vehicle.

Frames: positions and directions are in the body frame FRD (x forward, y to
starboard, z down) [m], relative to the body origin (the origin of the
dynamics, see :mod:`adroc.sim.vehicle.dynamics`).

The chain from a controller's :class:`~adroc.types.Command` to the wrench on
the hull is

1. **mixer** -- ``s = M_mix @ (surge, yaw, pitch)``, one normalised setpoint
   per thruster (rows of ``M_mix`` = thrusters, columns = surge, yaw, pitch),
   saturated to [-1, 1] (see :class:`Mixer`);
2. **setpoint to force** -- ``s * max_forward_n`` for ``s >= 0``,
   ``s * max_reverse_n`` for ``s < 0``; a failed thruster gives 0;
3. **lag** -- each thruster's force follows its setpoint through a first-order
   lag with time constant ``time_constant_s`` (solved exactly, see
   :func:`lag_coefficients`);
4. **allocation** -- ``tau = B @ thrust``, with column ``i`` of ``B`` equal to
   ``[d_i; r_i x d_i]`` (:func:`allocation_matrix`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from adroc._validate import check_finite, check_non_negative, check_positive
from adroc.errors import ConfigError
from adroc.sim._jit import compiled, jitable
from adroc.sim.vehicle.dynamics import Buffer, Rows
from adroc.types import Command

FloatArray = NDArray[np.float64]
Saturation = Literal["scale", "clip"]

MAX_THRUSTERS = 12
"""Most thrusters a profile may have (the dynamics kernel's scratch rows are 12 long)."""


def float_tuple(value: object, n: int, name: str) -> tuple[float, ...]:
    """``value`` as a tuple of ``n`` finite floats, or a ConfigError naming ``name``."""
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != n:
        raise ConfigError(f"{name} must be a list of {n} numbers, got {value!r}")
    return tuple(check_finite(v, name) for v in value)


def _vector3(value: object, name: str) -> tuple[float, float, float]:
    x, y, z = float_tuple(value, 3, name)
    return (x, y, z)


@dataclass(frozen=True)
class ThrusterSpec:
    """One thruster: where it sits, which way it pushes, how hard and how fast.

    Positive thrust pushes the hull along ``direction`` (body frame FRD, a unit
    vector; normalised on construction).  ``mixing`` is this thruster's row of
    the mixing matrix: its normalised setpoint per unit of (surge, yaw, pitch)
    command.
    """

    name: str
    position_m: tuple[float, float, float]
    """Point of application, body frame FRD [m]."""
    direction: tuple[float, float, float]
    """Direction of positive thrust, body frame FRD (unit vector)."""
    max_forward_n: float
    """Thrust at setpoint +1 [N]."""
    max_reverse_n: float
    """Magnitude of the thrust at setpoint -1 [N] (a positive number)."""
    time_constant_s: float
    """First-order lag from setpoint to thrust [s]; 0 means instantaneous."""
    mixing: tuple[float, float, float]
    """Setpoint per unit (surge, yaw, pitch) command."""
    failed: bool = False
    """A failed thruster produces no thrust."""

    def __post_init__(self) -> None:
        where = f"thruster {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"thruster name must be a non-empty string, got {self.name!r}")
        object.__setattr__(self, "position_m", _vector3(self.position_m, f"{where}.position_m"))
        d = _vector3(self.direction, f"{where}.direction")
        norm = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
        if norm < 1e-9:
            raise ConfigError(f"{where}.direction must be non-zero, got {self.direction!r}")
        object.__setattr__(self, "direction", (d[0] / norm, d[1] / norm, d[2] / norm))
        check_positive(self.max_forward_n, f"{where}.max_forward_n")
        check_positive(self.max_reverse_n, f"{where}.max_reverse_n")
        check_non_negative(self.time_constant_s, f"{where}.time_constant_s")
        object.__setattr__(self, "mixing", _vector3(self.mixing, f"{where}.mixing"))
        if not isinstance(self.failed, bool):
            raise ConfigError(f"{where}.failed must be true or false, got {self.failed!r}")

    def force_n(self, setpoint: float) -> float:
        """Steady thrust [N] for a normalised setpoint in [-1, 1] (0 when failed)."""
        if self.failed:
            return 0.0
        s = max(-1.0, min(1.0, setpoint))
        return s * (self.max_forward_n if s >= 0.0 else self.max_reverse_n)


def allocation_matrix(thrusters: Sequence[ThrusterSpec]) -> FloatArray:
    """Thrust allocation ``B`` (6, n): ``tau = B @ thrust_n``, body frame FRD.

    Column ``i`` is ``[d_i; r_i x d_i]``: force [N] and moment about the body
    origin [N·m] per newton of thrust ``i``.
    """
    b = np.zeros((6, len(thrusters)))
    for i, t in enumerate(thrusters):
        d = np.array(t.direction)
        r = np.array(t.position_m)
        b[:3, i] = d
        b[3:, i] = np.cross(r, d)
    return b


def lag_coefficients(time_constant_s: float, dt_s: float) -> tuple[float, float]:
    """Exact factors of a first-order lag over half a step and over a whole step.

    With a setpoint ``u`` held from a thrust ``T0``, the thrust after a time
    ``s`` is ``u + (T0 - u) * exp(-s / tau)``; the dynamics kernel evaluates it
    at the RK4 stage times ``s = dt/2`` and ``s = dt``.

    Returns
    -------
    keep_half, keep
        ``exp(-dt / (2 tau))`` and ``exp(-dt / tau)``; both 0 for tau = 0
        (the thrust jumps to its setpoint).
    """
    if time_constant_s <= 0.0:
        return 0.0, 0.0
    return math.exp(-0.5 * dt_s / time_constant_s), math.exp(-dt_s / time_constant_s)


class Mixer:
    """Maps a normalised :class:`Command` to per-thruster normalised setpoints.

    ``saturation`` decides what happens when a setpoint would leave [-1, 1]:

    * ``"scale"`` (default) divides all setpoints by the largest magnitude, so
      the ratio between axes is kept (a full surge plus a yaw command still
      turns, at a lower speed);
    * ``"clip"`` clips each setpoint on its own (more thrust, distorted ratio).
    """

    def __init__(self, mixing: Sequence[Sequence[float]], saturation: Saturation = "scale"):
        if saturation not in ("scale", "clip"):
            raise ConfigError(f"mixer_saturation must be 'scale' or 'clip', got {saturation!r}")
        self._rows = [(float(r[0]), float(r[1]), float(r[2])) for r in mixing]
        self.saturation: Saturation = saturation

    @property
    def matrix(self) -> FloatArray:
        """The mixing matrix (n_thrusters, 3): columns surge, yaw, pitch."""
        return np.array(self._rows, dtype=float).reshape(len(self._rows), 3)

    def setpoints(self, cmd: Command) -> list[float]:
        """Normalised setpoint of each thruster, in [-1, 1]."""
        out = [0.0] * len(self._rows)
        mix(self._rows, cmd.surge, cmd.yaw, cmd.pitch, self.saturation == "clip", out)
        return out


@jitable
def mix(
    rows: Sequence[Sequence[float]] | FloatArray, surge: float, yaw: float, pitch: float,
    clip: bool, out: Buffer,
) -> None:
    """``out``: each thruster's normalised setpoint for a command, saturated (see :class:`Mixer`).

    ``rows`` holds each thruster's mixing (surge, yaw, pitch) weights.
    """
    peak = 0.0
    for i in range(len(rows)):
        row = rows[i]
        s = row[0] * surge + row[1] * yaw + row[2] * pitch
        out[i] = s
        peak = abs(s) if abs(s) > peak else peak
    if peak <= 1.0:
        return
    for i in range(len(rows)):
        out[i] = max(-1.0, min(1.0, out[i])) if clip else out[i] / peak


@jitable
def set_thrust(thr: Rows, rows: Rows, limits: Rows, surge: float, yaw: float, pitch: float,
               clip: bool) -> None:
    """``thr[1]``: each thruster's thrust setpoint [N] for a command (0 for a failed one).

    ``limits`` rows are (forward thrust [N], reverse thrust [N], 1.0 if failed).
    """
    setpoint = thr[1]
    mix(rows, surge, yaw, pitch, clip, setpoint)
    for i in range(len(rows)):
        s = setpoint[i]
        lim = limits[i]
        setpoint[i] = 0.0 if lim[2] != 0.0 else s * (lim[0] if s >= 0.0 else lim[1])


def command_wrench(thrusters: Sequence[ThrusterSpec], mixer: Mixer, cmd: Command) -> FloatArray:
    """Steady body wrench (6,) [N, N·m] that a constant command produces, after the lag.

    Failed thrusters (``ThrusterSpec.failed``) contribute nothing.
    """
    forces = np.array([t.force_n(s) for t, s in zip(thrusters, mixer.setpoints(cmd), strict=True)])
    wrench: FloatArray = allocation_matrix(thrusters) @ forces
    return wrench


set_thrust_compiled = compiled(set_thrust)
""":func:`set_thrust` compiled by numba (lazily), or the function itself without numba."""
