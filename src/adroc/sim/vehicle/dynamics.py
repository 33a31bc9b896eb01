"""Fossen's 6-DOF model of an underwater vehicle, as a kernel on plain float arrays.

Model (Fossen 2011, ch. 6-8)::

    M nu_r' + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau,    eta' = J(eta) nu

* ``eta = (x, y, z, phi, theta, psi)``: position in NED [m] (z down) and ZYX
  Euler angles roll, pitch, yaw [rad].  Angles are not wrapped: psi is
  continuous, so total rotation can be read off it.
* ``nu = (u, v, w, p, q, r)``: velocity over ground in the body frame FRD
  (x forward, y starboard, z down) [m/s] and body rates [rad/s].
* ``M = M_RB + M_A``: rigid body about the body origin with CG offset ``r_g``
  and diagonal inertia (about the body origin), plus diagonal added mass.
* ``C = C_RB + C_A``: ``C_RB`` in its linear-velocity-independent form,
  ``C_A`` the standard skew-symmetric form of a diagonal ``M_A``.
* ``D = diag(d_lin) + diag(d_quad) |nu_r|``; all coefficients are positive
  magnitudes (``d_lin[0] = -X_u``, ``d_quad[0] = -X_u|u|``, ...).
* ``g(eta)``: restoring forces from weight W at ``r_g`` and buoyancy B at ``r_b``.
* Ocean current: a constant, irrotational NED velocity ``v_c``; ``nu_c =
  (R^T v_c, 0)`` and ``nu_r = nu - nu_c``.  Because ``C_RB`` is independent of
  linear velocity, ``M_RB nu' + C_RB(nu) nu == M_RB nu_r' + C_RB(nu_r) nu_r``
  (Fossen 2011, Property 8.1), so the whole model is written in ``nu_r`` and
  ``nu' = nu_r' + nu_c'`` with ``nu_c' = -omega x nu_c`` (the current is fixed
  in NED while the body turns).  A vehicle that drifts with the current while
  turning therefore keeps drifting at ``v_c`` over ground.

Integration: classical RK4 at a fixed step; the lagged thrust is evaluated
exactly at the RK4 stage times, an external wrench is held over the step.
Pitch guard: ZYX angles are singular at theta = +-90 deg.  After every step
theta is clamped to +-:data:`PITCH_LIMIT_RAD` (89 deg) and the step reports it;
the vehicles here never pitch that far in an approach, and a looping manoeuvre
is outside the model.

Performance: :func:`step_kernel` (and the :func:`derivative` and
:func:`rk4_step` it calls) use only indexing and scalar ``math``, so numba
compiles them into their callers (``adroc.sim.vehicle.kernel``) when it is
importable, and the very same functions run as plain Python on lists otherwise.
"""

from __future__ import annotations

import math
from collections.abc import MutableSequence, Sequence

import numpy as np
from numpy.typing import NDArray

from adroc.sim._jit import NUMBA_AVAILABLE as NUMBA_AVAILABLE
from adroc.sim._jit import jitable
from adroc.sim._layout import Layout

FloatArray = NDArray[np.float64]
Buffer = MutableSequence[float] | FloatArray
"""A 1-D float container: a numpy array (numba path) or a list (Python path)."""
Rows = Sequence[MutableSequence[float]] | FloatArray
"""A 2-D float container: a numpy array or a list of lists."""


GRAVITY_M_S2 = 9.81
PITCH_LIMIT_RAD = math.radians(89.0)
"""Pitch is held within +-89 deg (ZYX Euler angles are singular at +-90 deg)."""
_COS_GUARD = 1e-6

# Layout of the state vector (eta, nu) the kernels advance (see adroc.sim._layout).
_STATE = Layout("state")
X_POS = _STATE.field("X_POS", 3)  # x, y, z NED [m]
X_ROLL = _STATE.field("X_ROLL")  # phi [rad]
X_PITCH = _STATE.field("X_PITCH")  # theta [rad]
X_YAW = _STATE.field("X_YAW")  # psi [rad]
X_U = _STATE.field("X_U")  # body velocity over ground, FRD [m/s]
X_V = _STATE.field("X_V")
X_W = _STATE.field("X_W")
X_P = _STATE.field("X_P")  # body rates [rad/s]
X_Q = _STATE.field("X_Q")
X_R = _STATE.field("X_R")
N_STATE = _STATE.size
_STATE.check(globals())

# Layout of the flat parameter vector built by pack_parameters() (see adroc.sim._layout).
_PARAMS = Layout("params")
P_MASS = _PARAMS.field("P_MASS")
P_RG = _PARAMS.field("P_RG", 3)  # r_g x, y, z
P_INERTIA = _PARAMS.field("P_INERTIA", 3)  # I_x, I_y, I_z about the body origin
P_ADDED = _PARAMS.field("P_ADDED", 6)  # added mass, 6 positive values
P_DLIN = _PARAMS.field("P_DLIN", 6)  # linear damping
P_DQUAD = _PARAMS.field("P_DQUAD", 6)  # quadratic damping
P_WEIGHT = _PARAMS.field("P_WEIGHT")
P_BUOYANCY = _PARAMS.field("P_BUOYANCY")
P_RB = _PARAMS.field("P_RB", 3)  # r_b x, y, z
P_MINV = _PARAMS.field("P_MINV", 36)  # M^-1, row-major
N_PARAMS = _PARAMS.size
_PARAMS.check(globals())
WORK_ROWS = 8
"""Scratch rows: k1..k4, stage state, and the wrench at the start, midpoint and end of a step."""
WORK_COLS = N_STATE


def mass_matrix(
    mass_kg: float,
    inertia_kg_m2: Sequence[float],
    added_mass: Sequence[float],
    cg_m: Sequence[float],
) -> FloatArray:
    """``M = M_RB + M_A`` (6, 6), body frame FRD about the body origin."""
    xg, yg, zg = cg_m
    s_rg = np.array([[0.0, -zg, yg], [zg, 0.0, -xg], [-yg, xg, 0.0]])
    m = np.zeros((6, 6))
    m[:3, :3] = mass_kg * np.eye(3)
    m[:3, 3:] = -mass_kg * s_rg
    m[3:, :3] = mass_kg * s_rg
    m[3:, 3:] = np.diag(inertia_kg_m2)
    return m + np.diag(added_mass)


def pack_parameters(
    *,
    mass_kg: float,
    inertia_kg_m2: Sequence[float],
    added_mass: Sequence[float],
    linear_damping: Sequence[float],
    quadratic_damping: Sequence[float],
    weight_n: float,
    buoyancy_n: float,
    cg_m: Sequence[float],
    cb_m: Sequence[float],
) -> FloatArray:
    """The flat parameter vector of :func:`derivative`, with ``M^-1`` precomputed."""
    p = np.zeros(N_PARAMS)
    p[P_MASS] = mass_kg
    p[P_RG : P_RG + 3] = cg_m
    p[P_INERTIA : P_INERTIA + 3] = inertia_kg_m2
    p[P_ADDED : P_ADDED + 6] = added_mass
    p[P_DLIN : P_DLIN + 6] = linear_damping
    p[P_DQUAD : P_DQUAD + 6] = quadratic_damping
    p[P_WEIGHT] = weight_n
    p[P_BUOYANCY] = buoyancy_n
    p[P_RB : P_RB + 3] = cb_m
    minv = np.linalg.inv(mass_matrix(mass_kg, inertia_kg_m2, added_mass, cg_m))
    p[P_MINV : P_MINV + 36] = minv.ravel()
    return p


@jitable
def rotation_rows(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[float, ...]:
    """The entries of :func:`rotation_body_to_ned`, row by row (9 floats), for kernels."""
    cf, sf = math.cos(roll_rad), math.sin(roll_rad)
    ct, st = math.cos(pitch_rad), math.sin(pitch_rad)
    cp, sp = math.cos(yaw_rad), math.sin(yaw_rad)
    return (
        cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,
        sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,
        -st, ct * sf, ct * cf,
    )


def rotation_body_to_ned(roll_rad: float, pitch_rad: float, yaw_rad: float) -> FloatArray:
    """ZYX rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (3, 3): body FRD vectors to NED."""
    return np.array(rotation_rows(roll_rad, pitch_rad, yaw_rad)).reshape(3, 3)


@jitable
def derivative(
    x: Buffer, tau: Buffer, cur_n: float, cur_e: float, cur_d: float, p: Buffer, out: Buffer
) -> None:
    """Write ``d(eta, nu)/dt`` of state ``x`` (12,) under body wrench ``tau`` (6,) into ``out``.

    ``cur_*`` is the current's velocity in NED [m/s]; ``p`` comes from
    :func:`pack_parameters`.
    """
    m = p[P_MASS]
    xg = p[P_RG]
    yg = p[P_RG + 1]
    zg = p[P_RG + 2]
    phi = x[X_ROLL]
    th = x[X_PITCH]
    u = x[X_U]
    v = x[X_V]
    w = x[X_W]
    pr = x[X_P]
    q = x[X_Q]
    r = x[X_R]
    cf = math.cos(phi)
    sf = math.sin(phi)
    ct = math.cos(th)
    st = math.sin(th)
    cp = math.cos(x[X_YAW])
    sp = math.sin(x[X_YAW])
    # Rotation body -> NED, R = Rz(psi) Ry(theta) Rx(phi).
    r11 = cp * ct
    r12 = cp * st * sf - sp * cf
    r13 = cp * st * cf + sp * sf
    r21 = sp * ct
    r22 = sp * st * sf + cp * cf
    r23 = sp * st * cf - cp * sf
    r31 = -st
    r32 = ct * sf
    r33 = ct * cf
    out[X_POS] = r11 * u + r12 * v + r13 * w
    out[X_POS + 1] = r21 * u + r22 * v + r23 * w
    out[X_POS + 2] = r31 * u + r32 * v + r33 * w
    ctg = ct if abs(ct) > _COS_GUARD else math.copysign(_COS_GUARD, ct)
    qr = sf * q + cf * r
    out[X_ROLL] = pr + qr * st / ctg
    out[X_PITCH] = cf * q - sf * r
    out[X_YAW] = qr / ctg
    # Current in the body frame, and velocity relative to the water.
    uc = r11 * cur_n + r21 * cur_e + r31 * cur_d
    vc = r12 * cur_n + r22 * cur_e + r32 * cur_d
    wc = r13 * cur_n + r23 * cur_e + r33 * cur_d
    ur = u - uc
    vr = v - vc
    wr = w - wc
    # C_RB(nu_r) nu_r: force m [w x v_r + w x (w x r_g)], moment m r_g x (w x v_r) + w x (I w).
    ovx = q * wr - r * vr
    ovy = r * ur - pr * wr
    ovz = pr * vr - q * ur
    ogx = q * zg - r * yg
    ogy = r * xg - pr * zg
    ogz = pr * yg - q * xg
    fx = m * (ovx + q * ogz - r * ogy)
    fy = m * (ovy + r * ogx - pr * ogz)
    fz = m * (ovz + pr * ogy - q * ogx)
    iwx = p[P_INERTIA] * pr
    iwy = p[P_INERTIA + 1] * q
    iwz = p[P_INERTIA + 2] * r
    mx = m * (yg * ovz - zg * ovy) + q * iwz - r * iwy
    my = m * (zg * ovx - xg * ovz) + r * iwx - pr * iwz
    mz = m * (xg * ovy - yg * ovx) + pr * iwy - q * iwx
    # C_A(nu_r) nu_r: force w x (A1 v_r), moment v_r x (A1 v_r) + w x (A2 w).
    avx = p[P_ADDED] * ur
    avy = p[P_ADDED + 1] * vr
    avz = p[P_ADDED + 2] * wr
    awx = p[P_ADDED + 3] * pr
    awy = p[P_ADDED + 4] * q
    awz = p[P_ADDED + 5] * r
    fx += q * avz - r * avy
    fy += r * avx - pr * avz
    fz += pr * avy - q * avx
    mx += vr * avz - wr * avy + q * awz - r * awy
    my += wr * avx - ur * avz + r * awx - pr * awz
    mz += ur * avy - vr * avx + pr * awy - q * awx
    # D(nu_r) nu_r.
    fx += (p[P_DLIN] + p[P_DQUAD] * abs(ur)) * ur
    fy += (p[P_DLIN + 1] + p[P_DQUAD + 1] * abs(vr)) * vr
    fz += (p[P_DLIN + 2] + p[P_DQUAD + 2] * abs(wr)) * wr
    mx += (p[P_DLIN + 3] + p[P_DQUAD + 3] * abs(pr)) * pr
    my += (p[P_DLIN + 4] + p[P_DQUAD + 4] * abs(q)) * q
    mz += (p[P_DLIN + 5] + p[P_DQUAD + 5] * abs(r)) * r
    # g(eta) (Fossen 2011, eq. 4.6).
    wt = p[P_WEIGHT]
    bu = p[P_BUOYANCY]
    wb = wt - bu
    gx = xg * wt - p[P_RB] * bu
    gy = yg * wt - p[P_RB + 1] * bu
    gz = zg * wt - p[P_RB + 2] * bu
    fx += wb * st
    fy -= wb * ct * sf
    fz -= wb * ct * cf
    mx += -gy * ct * cf + gz * ct * sf
    my += gz * st + gx * ct * cf
    mz += -gx * ct * sf - gy * st
    b0 = tau[0] - fx
    b1 = tau[1] - fy
    b2 = tau[2] - fz
    b3 = tau[3] - mx
    b4 = tau[4] - my
    b5 = tau[5] - mz
    # nu_r' = M^-1 (tau - C nu_r - D nu_r - g);  nu' = nu_r' - w x nu_c.
    for i in range(6):
        k = P_MINV + 6 * i  # row i of M^-1
        force_part = p[k] * b0 + p[k + 1] * b1 + p[k + 2] * b2
        out[X_U + i] = force_part + p[k + 3] * b3 + p[k + 4] * b4 + p[k + 5] * b5
    out[X_U] -= q * wc - r * vc
    out[X_V] -= r * uc - pr * wc
    out[X_W] -= pr * vc - q * uc


@jitable
def rk4_step(
    state: Buffer,
    tau0: Buffer,
    tau_mid: Buffer,
    tau1: Buffer,
    cur_n: float,
    cur_e: float,
    cur_d: float,
    dt: float,
    p: Buffer,
    work: Rows,
) -> None:
    """Advance ``state`` (12,) in place by one classical RK4 step of ``dt`` [s].

    The body wrench is given at the stage times: ``tau0`` at the start,
    ``tau_mid`` at the midpoint and ``tau1`` at the end of the step (pass the
    same buffer three times for a wrench held constant).  ``work`` needs at
    least 5 rows of 12 scratch values.
    """
    k1 = work[0]
    k2 = work[1]
    k3 = work[2]
    k4 = work[3]
    xt = work[4]
    h2 = 0.5 * dt
    derivative(state, tau0, cur_n, cur_e, cur_d, p, k1)
    for i in range(N_STATE):
        xt[i] = state[i] + h2 * k1[i]
    derivative(xt, tau_mid, cur_n, cur_e, cur_d, p, k2)
    for i in range(N_STATE):
        xt[i] = state[i] + h2 * k2[i]
    derivative(xt, tau_mid, cur_n, cur_e, cur_d, p, k3)
    for i in range(N_STATE):
        xt[i] = state[i] + dt * k3[i]
    derivative(xt, tau1, cur_n, cur_e, cur_d, p, k4)
    h6 = dt / 6.0
    for i in range(N_STATE):
        state[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@jitable
def step_kernel(
    state: Buffer,
    thr: Rows,
    alloc: Rows,
    ext: Buffer,
    cur_n: float,
    cur_e: float,
    cur_d: float,
    dt: float,
    p: Buffer,
    work: Rows,
) -> int:
    """One vehicle step: thruster lag, allocation, RK4 and the pitch guard.

    Each thruster's force follows its first-order lag exactly, and RK4 sees
    it at its own stage times (start, midpoint, end), so the lag costs the
    integrator no order of accuracy.

    Parameters
    ----------
    state
        ``(eta, nu)`` (12,), advanced in place.
    thr
        (4, n) rows: thrust [N] (advanced in place), thrust setpoint [N], and
        the lag factors over half a step and a whole step (see
        :func:`adroc.sim.vehicle.thrusters.lag_coefficients`).
    alloc
        (6, n) thrust allocation matrix.
    ext
        External body wrench (6,) [N, N·m] added to the thrust, held over the step.
    cur_n, cur_e, cur_d
        Current velocity, NED [m/s].
    dt
        Step [s].
    p
        Parameters from :func:`pack_parameters`.
    work
        (:data:`WORK_ROWS`, 12) scratch; rows 5, 6, 7 hold the wrench at the
        start, midpoint and end of the step.

    Returns
    -------
    int
        1 when the pitch guard clamped theta in this step, else 0.
    """
    thrust = thr[0]
    setpoint = thr[1]
    keep_half = thr[2]
    keep = thr[3]
    tau0 = work[5]
    tau_mid = work[6]
    tau1 = work[7]
    n = len(thrust)
    for j in range(6):
        row = alloc[j]
        a0 = ext[j]
        am = ext[j]
        a1 = ext[j]
        for i in range(n):
            gap = thrust[i] - setpoint[i]
            a0 += row[i] * thrust[i]
            am += row[i] * (setpoint[i] + gap * keep_half[i])
            a1 += row[i] * (setpoint[i] + gap * keep[i])
        tau0[j] = a0
        tau_mid[j] = am
        tau1[j] = a1
    for i in range(n):
        thrust[i] = setpoint[i] + (thrust[i] - setpoint[i]) * keep[i]
    rk4_step(state, tau0, tau_mid, tau1, cur_n, cur_e, cur_d, dt, p, work)
    if state[X_PITCH] > PITCH_LIMIT_RAD:
        state[X_PITCH] = PITCH_LIMIT_RAD
        return 1
    if state[X_PITCH] < -PITCH_LIMIT_RAD:
        state[X_PITCH] = -PITCH_LIMIT_RAD
        return 1
    return 0

