"""One vehicle step with its scripted push, and the camera's pose, as kernels on flat arrays.

:class:`~adroc.sim.vehicle.Vehicle` owns the arrays; the closed-loop world
(:mod:`adroc.sim.world_kernel`) steps them from compiled code.  Like
:mod:`adroc.sim.dynamics`, the functions use only indexing and scalar ``math``
and run as plain Python without numba.

The auxiliary vector ``aux`` (offsets below) holds the step count, the push
in progress, the pitch-guard flag and the camera mount.
"""

from __future__ import annotations

import math

from adroc.sim._jit import jitable
from adroc.sim.dynamics import Buffer, Rows, step_kernel

A_STEPS = 0  # physics steps since reset
A_PUSH, A_PUSH_START, A_PUSH_STEPS, A_PUSH_ANGLE = 1, 2, 3, 4  # push on (1.0), its schedule
A_YAW_INERTIA, A_YAW_DLIN, A_YAW_DQUAD = 5, 6, 7
A_PITCH_LIMITED = 8  # 1.0 once the pitch guard clamped theta
A_CAM = 9  # camera position in the body frame [m] (3)
A_MOUNT = 12  # R_mount @ CAMERA_TO_BODY, row-major (9)
N_AUX = 21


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
def vehicle_step(
    state: Buffer,
    thr: Rows,
    alloc: Rows,
    ext: Buffer,
    aux: Buffer,
    cur_n: float,
    cur_e: float,
    cur_d: float,
    dt: float,
    p: Buffer,
    work: Rows,
) -> None:
    """Advance one ``dt`` [s]: the push's torque, then :func:`~adroc.sim.dynamics.step_kernel`."""
    if aux[A_PUSH] != 0.0:
        ext[5] = push_torque(aux, dt)
    if step_kernel(state, thr, alloc, ext, cur_n, cur_e, cur_d, dt, p, work):
        aux[A_PITCH_LIMITED] = 1.0
    aux[A_STEPS] += 1.0


@jitable
def camera_position(state: Buffer, aux: Buffer) -> tuple[float, float, float]:
    """Camera position in NED [m]: ``eta[:3] + R_body_to_ned @ camera offset``."""
    x, y, z, roll, pitch, yaw = state[0], state[1], state[2], state[3], state[4], state[5]
    cf, sf = math.cos(roll), math.sin(roll)
    ct, st = math.cos(pitch), math.sin(pitch)
    cp, sp = math.cos(yaw), math.sin(yaw)
    a, b, c = aux[A_CAM], aux[A_CAM + 1], aux[A_CAM + 2]
    return (
        x + cp * ct * a + (cp * st * sf - sp * cf) * b + (cp * st * cf + sp * sf) * c,
        y + sp * ct * a + (sp * st * sf + cp * cf) * b + (sp * st * cf - cp * sf) * c,
        z - st * a + ct * sf * b + ct * cf * c,
    )


@jitable
def camera_rotation(state: Buffer, aux: Buffer, out: Buffer) -> None:
    """``out`` (9, row-major): the camera-to-NED rotation.

    That is ``R_body_to_ned @ R_mount @ CAMERA_TO_BODY``, with the last two
    multiplied once in ``aux``.
    """
    cf, sf = math.cos(state[3]), math.sin(state[3])
    ct, st = math.cos(state[4]), math.sin(state[4])
    cp, sp = math.cos(state[5]), math.sin(state[5])
    r0 = (cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf)
    r1 = (sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf)
    r2 = (-st, ct * sf, ct * cf)
    m = A_MOUNT
    for j in range(3):
        a, b, c = aux[m + j], aux[m + 3 + j], aux[m + 6 + j]
        out[j] = r0[0] * a + r0[1] * b + r0[2] * c
        out[3 + j] = r1[0] * a + r1[1] * b + r1[2] * c
        out[6 + j] = r2[0] * a + r2[1] * b + r2[2] * c
