"""One vehicle step with its scripted push, and the camera's pose, as kernels on flat arrays.

:class:`~adroc.sim.vehicle.model.Vehicle` owns the arrays; the closed-loop world
(:mod:`adroc.sim.env_kernel`) steps them from compiled code.  Like
:mod:`adroc.sim.vehicle.dynamics`, the functions use only indexing and scalar ``math``
and run as plain Python without numba.

The auxiliary vector ``aux`` (offsets below) holds the step count, the push
in progress, the pitch-guard flag and the camera mount.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from adroc.sim._jit import compiled, jitable
from adroc.sim._layout import Layout
from adroc.sim.vehicle.dynamics import Buffer, Rows, rotation_rows, step_kernel

_AUX = Layout("aux")  # see adroc.sim._layout
A_STEPS = _AUX.field("A_STEPS")  # physics steps since reset
A_PUSH = _AUX.field("A_PUSH")  # push on (1.0)
A_PUSH_START = _AUX.field("A_PUSH_START")  # its schedule: first step, steps, angle [rad]
A_PUSH_STEPS = _AUX.field("A_PUSH_STEPS")
A_PUSH_ANGLE = _AUX.field("A_PUSH_ANGLE")
A_YAW_INERTIA = _AUX.field("A_YAW_INERTIA")  # yaw inertia and damping the push works against
A_YAW_DLIN = _AUX.field("A_YAW_DLIN")
A_YAW_DQUAD = _AUX.field("A_YAW_DQUAD")
A_PITCH_LIMITED = _AUX.field("A_PITCH_LIMITED")  # 1.0 once the pitch guard clamped theta
A_CAM = _AUX.field("A_CAM", 3)  # camera position in the body frame [m]
A_MOUNT = _AUX.field("A_MOUNT", 9)  # R_mount @ CAMERA_TO_BODY, row-major
N_AUX = _AUX.size
_AUX.check(globals())


class VehicleArrays(NamedTuple):
    """The vehicle's arrays, as the kernels take them (owner: ``Vehicle.kernel_arrays``)."""

    state: Buffer
    """``(eta, nu)`` (12,)."""
    thr: Rows
    """Thrust rows: thrust, setpoint, lag factors (see ``dynamics.step_kernel``)."""
    alloc: Rows
    """Thrust allocation matrix (6, n)."""
    ext: Buffer
    """External body wrench (6,)."""
    aux: Buffer
    """The auxiliary vector (offsets above)."""
    params: Buffer
    """``dynamics.pack_parameters``."""
    work: Rows
    """Scratch rows (``dynamics.WORK_ROWS``, 12)."""


@jitable
def push_torque(aux: Buffer, dt: float) -> float:
    """Yaw torque of the push in progress at this step [N·m] (see ``Vehicle.push_yaw``)."""
    k = aux[A_STEPS] - aux[A_PUSH_START]
    n_steps = aux[A_PUSH_STEPS]
    if k >= n_steps:
        aux[A_PUSH] = 0.0
        return 0.0
    period = n_steps * dt
    t = (k + 0.5) * dt
    w = math.pi / period
    angle = aux[A_PUSH_ANGLE]
    rate = 0.5 * angle * w * math.sin(w * t)
    accel = 0.5 * angle * w * w * math.cos(w * t)
    return aux[A_YAW_INERTIA] * accel + aux[A_YAW_DLIN] * rate + aux[A_YAW_DQUAD] * abs(rate) * rate


@jitable
def vehicle_step(va: VehicleArrays, cur_n: float, cur_e: float, cur_d: float, dt: float
                 ) -> None:
    """Advance one ``dt`` [s] in the current (NED [m/s]): the push's torque, then the dynamics.

    The dynamics are :func:`.dynamics.step_kernel` on the arrays of ``va``.
    """
    aux = va.aux
    if aux[A_PUSH] != 0.0:
        va.ext[5] = push_torque(aux, dt)
    if step_kernel(va.state, va.thr, va.alloc, va.ext, cur_n, cur_e, cur_d, dt, va.params,
                   va.work):
        aux[A_PITCH_LIMITED] = 1.0
    aux[A_STEPS] += 1.0


@jitable
def camera_position(state: Buffer, aux: Buffer) -> tuple[float, float, float]:
    """Camera position in NED [m]: ``eta[:3] + R_body_to_ned @ camera offset``."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_rows(state[3], state[4], state[5])
    a, b, c = aux[A_CAM], aux[A_CAM + 1], aux[A_CAM + 2]
    return (
        state[0] + r00 * a + r01 * b + r02 * c,
        state[1] + r10 * a + r11 * b + r12 * c,
        state[2] + r20 * a + r21 * b + r22 * c,
    )


@jitable
def camera_rotation(state: Buffer, aux: Buffer, out: Buffer) -> None:
    """``out`` (9, row-major): the camera-to-NED rotation.

    That is ``R_body_to_ned @ R_mount @ CAMERA_TO_BODY``, with the last two
    multiplied once in ``aux``.
    """
    r = rotation_rows(state[3], state[4], state[5])
    m = A_MOUNT
    for i in range(3):
        r0, r1, r2 = r[3 * i], r[3 * i + 1], r[3 * i + 2]
        for j in range(3):
            out[3 * i + j] = r0 * aux[m + j] + r1 * aux[m + 3 + j] + r2 * aux[m + 6 + j]


# Entry points, compiled once each (lazily, on first call) and linked into their callers.
vehicle_step_compiled = compiled(vehicle_step)
camera_position_compiled = compiled(camera_position)
camera_rotation_compiled = compiled(camera_rotation)
