"""The simulated vehicle: the :class:`Vehicle` the env steps, from its profile.

Frames: NED world (x north, y east, z down) [m]; body FRD (x forward, y to
starboard, z down); ZYX Euler angles (roll, pitch, yaw) [rad].  See
:mod:`adroc.sim.vehicle.dynamics` for the model and :mod:`adroc.sim.vehicle.thrusters` for
the chain from :class:`~adroc.types.Command` to thrust.

The profile (data) is :mod:`adroc.sim.vehicle.profile`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from adroc._validate import check_finite, check_in_range, check_positive
from adroc.errors import InputError
from adroc.sim.camera import CAMERA_TO_BODY
from adroc.sim.vehicle import dynamics
from adroc.sim.vehicle import kernel as VK
from adroc.sim.vehicle.dynamics import FloatArray
from adroc.sim.vehicle.profile import VehicleProfile
from adroc.sim.vehicle.thrusters import allocation_matrix, lag_coefficients, set_thrust_compiled
from adroc.types import Command

MAX_DT_S = 0.02
Vector = Sequence[float] | FloatArray
"""Six numbers: a sequence or a numpy array."""


class Vehicle:
    """A 6-DOF vehicle stepped at a fixed ``dt_s`` (RK4), driven through its mixer.

    The kernels are numba's (plain Python only under ``NUMBA_DISABLE_JIT=1``).
    """

    def __init__(self, profile: VehicleProfile, dt_s: float = 0.02):
        self.profile = profile
        self.dt_s = check_in_range(dt_s, "dt_s", 0.0, MAX_DT_S, low_open=True)
        n = len(profile.thrusters)
        thr = np.zeros((4, n))
        for i, t in enumerate(profile.thrusters):
            thr[2, i], thr[3, i] = lag_coefficients(t.time_constant_s, self.dt_s)
        self._state, self._thr = np.zeros(12), thr
        self._alloc, self._ext = allocation_matrix(profile.thrusters), np.zeros(6)
        self._params = profile.parameters()
        self._work = np.zeros((dynamics.WORK_ROWS, dynamics.WORK_COLS))
        r = profile.camera_rpy_deg
        mount = dynamics.rotation_body_to_ned(*(math.radians(a) for a in r))
        aux = np.zeros(VK.N_AUX)
        aux[VK.A_YAW_INERTIA] = profile.mass_matrix[5, 5]
        aux[VK.A_YAW_DLIN] = profile.linear_damping[5]
        aux[VK.A_YAW_DQUAD] = profile.quadratic_damping[5]
        aux[VK.A_CAM : VK.A_CAM + 3] = profile.camera_position_m
        aux[VK.A_MOUNT : VK.A_MOUNT + 9] = (mount @ CAMERA_TO_BODY).ravel()
        self._aux = aux
        self._mix_rows = np.array([t.mixing for t in profile.thrusters], dtype=float)
        self._limits = np.array([[t.max_forward_n, t.max_reverse_n, 0.0]
                                 for t in profile.thrusters])
        self._clip = profile.mixer_saturation == "clip"
        self._arrays = VK.VehicleArrays(self._state, self._thr, self._alloc, self._ext, self._aux,
                                        self._params, self._work)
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
        set_thrust_compiled(self._thr, self._mix_rows, self._limits, c.surge, c.yaw, c.pitch,
                         self._clip)

    def set_thrust_setpoints_n(self, thrust_n: Sequence[float]) -> None:
        """Set each thruster's thrust setpoint [N] directly, bypassing the mixer.

        For an actuation chain that computes thrust itself (:mod:`adroc.sim.vehicle.actuation`).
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
        VK.vehicle_step_compiled(self.kernel_arrays, float(cn), float(ce), float(cd), self.dt_s)

    @property
    def kernel_arrays(self) -> VK.VehicleArrays:
        """The kernel's arrays: state, thrust rows, allocation, wrench, aux, parameters, work."""
        return self._arrays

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
        x, y, z = VK.camera_position_compiled(self._state, self._aux)
        return float(x), float(y), float(z)

    def camera_to_ned(self) -> FloatArray:
        """Camera-to-NED rotation (3, 3) of the optical frame (``adroc.sim.camera``) now."""
        out = np.empty(9)
        VK.camera_rotation_compiled(self._state, self._aux, out)
        return out.reshape(3, 3)

    def camera_pose(self) -> tuple[FloatArray, FloatArray]:
        """Camera position in NED [m], and ``R_body_to_ned @ R_mount`` (3, 3).

        The rotation maps camera-mount axes (body-aligned FRD for a zero
        mount rotation) to NED; the optical-frame convention is the camera
        model's (``adroc.sim.camera.CAMERA_TO_BODY``, a permutation, so the
        product with its transpose is exact).
        """
        return np.array(self.camera_position_ned()), self.camera_to_ned() @ CAMERA_TO_BODY.T
