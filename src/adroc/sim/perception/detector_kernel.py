"""The simulated detector as kernels: the diver's box, its chance, noise and false positives.

Called by :func:`adroc.sim.perception.kernel.capture`; laid out in
:mod:`adroc.sim.perception.state`.  Plain indexing and scalar ``math``, compiled
by numba into the caller (plain Python under ``NUMBA_DISABLE_JIT=1``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from adroc.sim._jit import jitable
from adroc.sim.perception.state import (
    BOX,
    BOX_CONF,
    DET,
    DET_FRAMES,
    DET_K,
    DET_LAG,
    DET_N,
    DET_Q_HEAD,
    DET_SEQ,
    DET_U,
    FP_K,
    FP_MEAN,
    FP_U,
    IMG,
    MAX_FALSE_POSITIVES,
    P_NO_FP,
    R_CAPTURE,
    R_DET_BOXES,
    R_DET_CONTRAST,
    R_DET_COUNT,
    R_DET_P,
    R_DET_RANGE,
    R_HAS_TRUE,
    R_READY,
    R_TRUE,
    enqueue,
    ready_time,
    take,
)

FloatArray = NDArray[np.float64]


@jitable
def logistic2(x: float, y: float) -> float:
    """The product of two logistics."""
    return (1.0 / (1.0 + math.exp(-x if x > -50.0 else 50.0))) * (
        1.0 / (1.0 + math.exp(-y if y > -50.0 else 50.0))
    )


@jitable
def detect(
    ps: FloatArray,
    t: float,
    cols: FloatArray,
    posture: int,
    mz: float,
    m9: FloatArray,
    radius: float,
    ln_contrast: float,
    range_m: float,
    det_q: FloatArray,
    rec: FloatArray,
    det_u: FloatArray,
    det_n: FloatArray,
    fp_u: FloatArray,
) -> None:
    """Detector on the silhouette: the box is its projected extent (see the module docs).

    ``m9`` is the (10, 5) map of :func:`_silhouette_map`, ``mz`` the depth of the
    shoulder midpoint [m].
    """
    k = DET_K
    max_p, s50, s_scale, ln_c50, c_scale = ps[k], ps[k + 1], ps[k + 2], ps[k + 3], ps[k + 4]
    floor, frac, c_low, c_span, c_sigma = ps[k + 5], ps[k + 6], ps[k + 7], ps[k + 8], ps[k + 9]
    w_img, h_img, near = ps[IMG], ps[IMG + 1], ps[IMG + 2]
    iu = take(ps, DET_U, 4)  # drop, spike, spike size, detect
    i_n = take(ps, DET_N, 6)  # 4 corners, confidence, latency
    ps[DET_FRAMES] += 1.0
    u = det_u[int(ps[DET_U])]
    z = det_n[int(ps[DET_N])]
    # Silhouette points in pixel rows (u z, v z, -u z, -v z, z); their extent is the box.
    filt = not (mz - radius >= near)
    seen = 0
    u1 = v1 = u0 = v0 = -math.inf
    pc = cols[posture]
    for s in range(pc.shape[1]):
        zz = 0.0
        for i in range(10):
            zz += pc[i, s] * m9[i * 5 + 4]
        if filt and not zz >= near:
            continue
        seen += 1
        a = b = c = d = 0.0
        for i in range(10):
            w = pc[i, s]
            a += w * m9[i * 5]
            b += w * m9[i * 5 + 1]
            c += w * m9[i * 5 + 2]
            d += w * m9[i * 5 + 3]
        a, b, c, d = a / zz, b / zz, c / zz, d / zz
        u1 = a if a > u1 else u1
        v1 = b if b > v1 else v1
        u0 = c if c > u0 else u0
        v0 = d if d > v0 else v0
    probability = 0.0
    n_boxes = 0
    boxes = R_DET_BOXES
    rec[R_HAS_TRUE] = 0.0
    if seen:
        x0, x1 = (0.0 if u0 > 0.0 else -u0), (w_img if u1 > w_img else u1)
        y0, y1 = (0.0 if v0 > 0.0 else -v0), (h_img if v1 > h_img else v1)
        if x1 > x0 and y1 > y0:
            rec[R_HAS_TRUE] = 1.0
            rec[R_TRUE], rec[R_TRUE + 1], rec[R_TRUE + 2], rec[R_TRUE + 3] = x0, y0, x1, y1
            bw, bh = x1 - x0, y1 - y0
            quality = logistic2(
                (math.sqrt(bw * bh) - s50) / s_scale, (ln_contrast - ln_c50) / c_scale
            )
            probability = max_p * quality
            if u[iu + 3] < probability:
                sx, sy = floor + frac * bw, floor + frac * bh
                a, b = x0 + sx * z[i_n], x1 + sx * z[i_n + 1]
                c, d = y0 + sy * z[i_n + 2], y1 + sy * z[i_n + 3]
                a, b = (a, b) if a < b else (b, a)
                c, d = (c, d) if c < d else (d, c)
                conf = c_low + c_span * quality + c_sigma * z[i_n + 4]
                rec[boxes] = 0.0 if a < 0.0 else a
                rec[boxes + 1] = 0.0 if c < 0.0 else c
                rec[boxes + 2] = w_img if b > w_img else b
                rec[boxes + 3] = h_img if d > h_img else d
                rec[boxes + 4] = 0.0 if conf < 0.0 else 1.0 if conf > 1.0 else conf
                n_boxes = 1
    i_fp = take(ps, FP_U, 1)
    u_fp = fp_u[int(ps[FP_U]), i_fp]
    if u_fp > ps[P_NO_FP]:
        n_boxes = false_positives(ps, u_fp, rec, n_boxes, fp_u)
    ready = ready_time(ps, DET, DET_LAG, t, u[iu], u[iu + 1], u[iu + 2], z[i_n + 5])
    rec[R_CAPTURE], rec[R_READY], rec[R_DET_COUNT] = t, ready, n_boxes
    rec[R_DET_P], rec[R_DET_CONTRAST], rec[R_DET_RANGE] = (
        probability,
        math.exp(ln_contrast),
        range_m,
    )
    ps[DET_SEQ] += 1.0
    if ready == ready:
        enqueue(ps, det_q, DET_Q_HEAD, ready, t, n_boxes, BOX, rec, R_DET_BOXES)


@jitable
def false_positives(
    ps: FloatArray, u: float, rec: FloatArray, n_boxes: int, fp_u: FloatArray
) -> int:
    """Append a Poisson number (k >= 1 here, by inverting the CDF at ``u``) of random boxes.

    The boxes are kept in descending confidence (a stable sort: ties keep their order).
    """
    mean = ps[FP_MEAN]
    w_img, h_img = ps[IMG], ps[IMG + 1]
    lo, hi, c_lo, c_hi = ps[FP_K], ps[FP_K + 1], ps[FP_K + 2], ps[FP_K + 3]
    k, term = 0, ps[P_NO_FP]
    cdf = term
    while u > cdf and k < MAX_FALSE_POSITIVES:
        k += 1
        term *= mean / k
        cdf += term
    for _ in range(k):
        i = take(ps, FP_U, 5)
        row = fp_u[int(ps[FP_U])]
        a, bb, c, d, e = row[i], row[i + 1], row[i + 2], row[i + 3], row[i + 4]
        bw, bh = lo * (hi / lo) ** a, lo * (hi / lo) ** bb
        x, y = c * (w_img - bw), d * (h_img - bh)
        at = R_DET_BOXES + BOX * n_boxes
        rec[at], rec[at + 1], rec[at + 2], rec[at + 3] = x, y, x + bw, y + bh
        rec[at + BOX_CONF] = c_lo + (c_hi - c_lo) * e
        n_boxes += 1
    conf = R_DET_BOXES + BOX_CONF  # the first box's confidence
    for j in range(1, n_boxes):  # insertion sort on -confidence
        while j > 0 and rec[conf + BOX * (j - 1)] < rec[conf + BOX * j]:
            lo_at, hi_at = R_DET_BOXES + BOX * (j - 1), R_DET_BOXES + BOX * j
            for q in range(BOX):
                rec[lo_at + q], rec[hi_at + q] = rec[hi_at + q], rec[lo_at + q]
            j -= 1
    return n_boxes
