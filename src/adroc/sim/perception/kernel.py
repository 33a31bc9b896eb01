"""The simulated perception model as kernels on flat float arrays (see :mod:`.model`).

:class:`~adroc.sim.perception.model.SimPerception` owns the arrays and turns what
the kernels queue into :class:`~adroc.types.PerceptionFrame` objects; the
closed-loop world (:mod:`adroc.sim.env_kernel`) calls :func:`capture` from
compiled code between two visits to Python.  The functions use only indexing
and scalar ``math``, so numba compiles them when it is importable and the
very same functions run as plain Python otherwise.

The state vector ``ps`` and the queues, the outbox and the records are laid
out in :mod:`adroc.sim.perception.state`, which also keeps the books (random
draws, slots, latency, delivery).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from adroc.sim._jit import compiled, jitable
from adroc.sim.perception.detector_kernel import detect, logistic2
from adroc.sim.perception.state import (
    ATTENUATION,
    DET,
    DET_REC,
    DET_RECORD,
    IMG,
    KK,
    LN_C0,
    M_NEXT,
    NEXT_EVENT,
    PAIR,
    POSE,
    POSE_FRAMES,
    POSE_K,
    POSE_LAG,
    POSE_N,
    POSE_Q_HEAD,
    POSE_REC,
    POSE_RECORD,
    POSE_SEQ,
    POSE_U,
    R_CAPTURE,
    R_HAS_TRUE,
    R_POSE_CONTRAST,
    R_POSE_COUNT,
    R_POSE_P,
    R_POSE_PAIR,
    R_POSE_RANGE,
    R_POSE_WIDTH,
    R_READY,
    R_TRUE,
    SCRATCH,
    STALL_END,
    STALL_I,
    STALL_START,
    X_MAP,
    X_RK,
    X_SPARE,
    CameraPose,
    DiverPose,
    PerceptionArrays,
    due,
    enqueue,
    ready_time,
    take,
)

FloatArray = NDArray[np.float64]


@jitable
def _estimate_pose(
    ps: FloatArray,
    t: float,
    mx: float,
    my: float,
    mz: float,
    ax: float,
    ay: float,
    az: float,
    ln_contrast: float,
    range_m: float,
    pose_q: FloatArray,
    rec: FloatArray,
    pose_u: FloatArray,
    pose_n: FloatArray,
) -> None:
    """Shoulders at m -+ a (camera frame [m]): resolvable, then noisy, maybe swapped."""
    k = POSE_K
    max_p, w50, w_scale, ln_c50, c_scale = ps[k], ps[k + 1], ps[k + 2], ps[k + 3], ps[k + 4]
    floor, frac, c_low, c_span, c_sigma = ps[k + 5], ps[k + 6], ps[k + 7], ps[k + 8], ps[k + 9]
    p_out, out_frac, out_conf, p_swap = ps[k + 10], ps[k + 11], ps[k + 12], ps[k + 13]
    w_img, h_img, near, f, cx, cy = (
        ps[IMG],
        ps[IMG + 1],
        ps[IMG + 2],
        ps[IMG + 3],
        ps[IMG + 4],
        ps[IMG + 5],
    )
    iu = take(ps, POSE_U, 7)  # available, outlier, side, swap, drop, spike, size
    i_n = take(ps, POSE_N, 9)
    ps[POSE_FRAMES] += 1.0
    u = pose_u[int(ps[POSE_U])]
    z = pose_n[int(ps[POSE_N])]
    lz, rz = mz - az, mz + az
    width_px = probability = 0.0
    n_pairs = 0
    rec[R_HAS_TRUE] = 0.0
    if lz >= near and rz >= near:
        ul, vl = f * (mx - ax) / lz + cx, f * (my - ay) / lz + cy
        ur, vr = f * (mx + ax) / rz + cx, f * (my + ay) / rz + cy
        in_u = 0.0 <= ul <= w_img and 0.0 <= ur <= w_img
        if in_u and 0.0 <= vl <= h_img and 0.0 <= vr <= h_img:
            rec[R_HAS_TRUE] = 1.0
            rec[R_TRUE], rec[R_TRUE + 1], rec[R_TRUE + 2], rec[R_TRUE + 3] = ul, vl, ur, vr
            width_px = math.hypot(ur - ul, vr - vl)
            quality = logistic2((width_px - w50) / w_scale, (ln_contrast - ln_c50) / c_scale)
            probability = max_p * quality
            if u[iu] < probability:
                sigma = floor + frac * width_px
                ul, vl = ul + sigma * z[i_n], vl + sigma * z[i_n + 1]
                ur, vr = ur + sigma * z[i_n + 2], vr + sigma * z[i_n + 3]
                base = c_low + c_span * quality
                conf_l, conf_r = base + c_sigma * z[i_n + 6], base + c_sigma * z[i_n + 7]
                if u[iu + 1] < p_out:  # one joint far off, reported less confidently
                    jump = out_frac * width_px
                    if u[iu + 2] < 0.5:
                        ul, vl = ul + jump * z[i_n + 4], vl + jump * z[i_n + 5]
                        conf_l = conf_l * out_conf
                    else:
                        ur, vr = ur + jump * z[i_n + 4], vr + jump * z[i_n + 5]
                        conf_r = conf_r * out_conf
                left_x, left_y = min(max(ul, 0.0), w_img), min(max(vl, 0.0), h_img)
                right_x, right_y = min(max(ur, 0.0), w_img), min(max(vr, 0.0), h_img)
                left_c, right_c = min(max(conf_l, 0.0), 1.0), min(max(conf_r, 0.0), 1.0)
                at = R_POSE_PAIR
                if u[iu + 3] < p_swap:  # reported the wrong way round
                    rec[at], rec[at + 1], rec[at + 2] = right_x, right_y, right_c
                    rec[at + 3], rec[at + 4], rec[at + 5] = left_x, left_y, left_c
                else:
                    rec[at], rec[at + 1], rec[at + 2] = left_x, left_y, left_c
                    rec[at + 3], rec[at + 4], rec[at + 5] = right_x, right_y, right_c
                n_pairs = 1
    ready = ready_time(ps, POSE, POSE_LAG, t, u[iu + 4], u[iu + 5], u[iu + 6], z[i_n + 8])
    rec[R_CAPTURE], rec[R_READY], rec[R_POSE_COUNT] = t, ready, n_pairs
    rec[R_POSE_WIDTH], rec[R_POSE_P] = width_px, probability
    rec[R_POSE_CONTRAST], rec[R_POSE_RANGE] = math.exp(ln_contrast), range_m
    ps[POSE_SEQ] += 1.0
    if ready == ready:
        enqueue(ps, pose_q, POSE_Q_HEAD, ready, t, n_pairs, PAIR, rec, R_POSE_PAIR)


@jitable
def capture(pa: PerceptionArrays, t: float, camera: CameraPose, diver: DiverPose) -> None:
    """Offer the camera image at ``t`` [s]; each module processes it when due.

    The camera's position and camera-to-NED rotation are ``camera``'s; the
    diver's shoulder midpoint, heading, posture template and leg swing are
    ``diver``'s.  The caller has checked :func:`shortage`.
    """
    ps, stalls = pa.ps, pa.stalls
    c0, c1, c2, r = camera.north_m, camera.east_m, camera.down_m, camera.rotation
    n, e, d, psi = diver.north_m, diver.east_m, diver.down_m, diver.heading_rad
    cm, sn = diver.swing_cm, diver.swing_sn
    if t < ps[NEXT_EVENT]:
        return
    while t >= ps[STALL_END]:  # stalls that ended before now
        i = int(ps[STALL_I]) + 1
        ps[STALL_I], ps[STALL_START], ps[STALL_END] = i, stalls[i, 0], stalls[i, 1]
    det_due = t >= ps[DET + M_NEXT] and due(ps, DET, t)
    pose_due = t >= ps[POSE + M_NEXT] and due(ps, POSE, t)
    nd, np_ = ps[DET + M_NEXT], ps[POSE + M_NEXT]
    next_s = nd if nd < np_ else np_
    if t >= ps[STALL_START]:  # in a stall: the slots pass unprocessed
        ps[NEXT_EVENT] = min(next_s, ps[STALL_END])
        return
    ps[NEXT_EVENT] = next_s
    if not (det_due or pose_due):
        return
    # Shoulder midpoint in the camera frame: p_cam = R^T (p - c).
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
        r[0],
        r[1],
        r[2],
        r[3],
        r[4],
        r[5],
        r[6],
        r[7],
        r[8],
    )
    dn, de, dd = n - c0, e - c1, d - c2
    mx = r00 * dn + r10 * de + r20 * dd
    my = r01 * dn + r11 * de + r21 * dd
    mz = r02 * dn + r12 * de + r22 * dd
    range_m = math.sqrt(mx * mx + my * my + mz * mz)
    ln_contrast = ps[LN_C0] - ps[ATTENUATION] * range_m
    if det_due:
        m9 = ps[SCRATCH + X_MAP : SCRATCH + X_RK]
        rk = ps[SCRATCH + X_RK : SCRATCH + X_SPARE]
        _silhouette_map(ps, r, c0, c1, c2, n, e, d, psi, cm, sn, m9, rk)
        detect(
            ps,
            t,
            diver.columns,
            diver.posture,
            mz,
            m9,
            diver.radius_m,
            ln_contrast,
            range_m,
            pa.det_q,
            ps[DET_REC : DET_REC + DET_RECORD],
            pa.det_u,
            pa.det_n,
            pa.fp_u,
        )
    if pose_due:
        half_width = diver.half_width_m
        sn_, se_ = -half_width * math.sin(psi), half_width * math.cos(psi)  # right - midpoint
        ax, ay, az = r00 * sn_ + r10 * se_, r01 * sn_ + r11 * se_, r02 * sn_ + r12 * se_
        _estimate_pose(
            ps,
            t,
            mx,
            my,
            mz,
            ax,
            ay,
            az,
            ln_contrast,
            range_m,
            pa.pose_q,
            ps[POSE_REC : POSE_REC + POSE_RECORD],
            pa.pose_u,
            pa.pose_n,
        )


@jitable
def _silhouette_map(
    ps: FloatArray,
    r: FloatArray,
    c0: float,
    c1: float,
    c2: float,
    n: float,
    e: float,
    d: float,
    psi: float,
    cm: float,
    sn: float,
    out: FloatArray,
    rk: FloatArray,
) -> None:
    """``out`` (10, 5): the map from template rows [local | A | B | 1] to pixel rows.

    NED = R(psi) (local + (cos(phi) - 1) A + sin(phi) B) + position (see
    ``adroc.sim.diver.model._leg_basis``); pixel rows = (K R^T (NED - camera)); ``rk`` (3, 5)
    is scratch.
    """
    c, s = math.cos(psi), math.sin(psi)
    for i in range(3):  # rk = R @ KK: NED offset -> pixel rows
        r0, r1, r2 = r[3 * i], r[3 * i + 1], r[3 * i + 2]
        for j in range(5):
            rk[i * 5 + j] = r0 * ps[KK + j] + r1 * ps[KK + 5 + j] + r2 * ps[KK + 10 + j]
    # FloatArray of the (10, 3) body map, each times rk.
    for j in range(5):
        x, y, z = rk[j], rk[5 + j], rk[10 + j]
        out[j] = c * x + s * y
        out[5 + j] = -s * x + c * y
        out[10 + j] = z
        out[15 + j] = cm * c * x + cm * s * y
        out[20 + j] = -cm * s * x + cm * c * y
        out[25 + j] = cm * z
        out[30 + j] = sn * c * x + sn * s * y
        out[35 + j] = -sn * s * x + sn * c * y
        out[40 + j] = sn * z
        out[45 + j] = (n - c0) * x + (e - c1) * y + (d - c2) * z


capture_compiled = compiled(capture)
""":func:`capture` compiled by numba (lazily), or the function itself without numba."""
