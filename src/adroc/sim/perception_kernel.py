"""The simulated perception model as kernels on flat float arrays (see :mod:`adroc.sim.perception`).

:class:`~adroc.sim.perception.SimPerception` owns the arrays and turns what
the kernels queue into :class:`~adroc.types.PerceptionFrame` objects; the
closed-loop world (:mod:`adroc.sim.world_kernel`) calls :func:`capture` from
compiled code between two visits to Python.  The functions use only indexing
and scalar ``math``, so numba compiles them when it is importable and the
very same functions run as plain Python otherwise.

State vector ``ps`` (offsets below): the schedule (next event, next delivery,
the current stall), each module's slots, the random streams' positions, the
two delivery queues' heads and counts, and the model's constants.

Random numbers come in blocks of :data:`BLOCK` (rows of a 2-D array per
stream).  A draw takes its numbers off the end of the current block's unused
part; when too few are left the next block is started and the rest is lost.
The owner appends blocks before the kernels need them (:func:`shortage`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from adroc.sim._jit import jitable

FloatArray = NDArray[np.float64]

BLOCK = 1024
"""Random numbers per block."""
MAX_BOXES = 21
"""Boxes one detector frame can hold: the diver and up to 20 false positives."""
MAX_FALSE_POSITIVES = MAX_BOXES - 1
SLOT_TOLERANCE_S = 1e-9

# -- ps offsets -------------------------------------------------------------------------
NEXT_EVENT = 0  # earliest time capture() does anything [s]
NEXT_READY = 1  # earliest ready time among queued frames not yet arrived [s]
STALL_I = 2  # index of the current stall in the schedule
STALL_START = 3
STALL_END = 4
DET = 5  # detector module: period, start, slot, next, last ready (5)
POSE = 10  # pose module, the same five
M_PERIOD, M_START, M_SLOT, M_NEXT, M_LAST_READY = 0, 1, 2, 3, 4
DET_LAG = 15  # latency, jitter, latency floor, spike p, spike min, spike span, drop p (7)
POSE_LAG = 22
DET_K = 29  # detector constants (10, see SimPerception)
POSE_K = 39  # pose constants (14)
FP_K = 53  # false-positive size low, high, confidence low, high (4)
P_NO_FP = 57
FP_MEAN = 58
IMG = 59  # width, height, near, focal length, cx, cy (6)
LN_C0 = 65
ATTENUATION = 66
KK = 67  # (3, 5) map camera (x, y, z) -> (u z, v z, -u z, -v z, z), row-major (15)
# Random streams: the block and the count of unused numbers left in it.
DET_U, DET_N, FP_U, POSE_U, POSE_N = 82, 84, 86, 88, 90
DET_FRAMES, POSE_FRAMES = 92, 93  # frames each module has drawn for
DET_Q_HEAD, DET_Q_COUNT, POSE_Q_HEAD, POSE_Q_COUNT = 94, 95, 96, 97
DET_SEQ, POSE_SEQ = 98, 99  # counts of records written
OUTBOX_LEN = 100  # numbers in the outbox: arrived frames waiting for the owner
DET_REC = 101  # the records (layouts below) and the kernels' scratch follow

# Queue rows.  Detector: ready, capture time, box count, then boxes (x0, y0, x1, y1, conf).
Q_READY, Q_CAPTURE, Q_COUNT, Q_BOXES = 0, 1, 2, 3
DET_ROW = Q_BOXES + 5 * MAX_BOXES
# Pose: ready, capture, pair count (0 or 1), then left x, y, conf, right x, y, conf.
POSE_ROW = Q_BOXES + 6
# Outbox entries, in delivery order: capture time, module (0 detector, 1 pose), arrival time,
# count, values.
# Records (the latest result of each module, delivered or not, with the truth).
# Detector: capture, ready (NaN: dropped), has truth, true box (4), probability, contrast,
# range, box count, boxes.
R_CAPTURE, R_READY, R_HAS_TRUE, R_TRUE = 0, 1, 2, 3
R_DET_P, R_DET_CONTRAST, R_DET_RANGE, R_DET_COUNT, R_DET_BOXES = 7, 8, 9, 10, 11
DET_RECORD = R_DET_BOXES + 5 * MAX_BOXES
# Pose: capture, ready, has truth, true shoulders (4), width, probability, contrast, range,
# pair count, left x, y, conf, right x, y, conf.
R_POSE_WIDTH, R_POSE_P, R_POSE_CONTRAST, R_POSE_RANGE, R_POSE_COUNT, R_POSE_PAIR = (
    7,
    8,
    9,
    10,
    11,
    12,
)
POSE_RECORD = R_POSE_PAIR + 6
POSE_REC = DET_REC + DET_RECORD
SCRATCH = POSE_REC + POSE_RECORD
N_STATE = SCRATCH + 70

# Shortage codes of :func:`shortage` (0: none).
SHORT_DET, SHORT_POSE, SHORT_FP, SHORT_STALLS, SHORT_DET_QUEUE, SHORT_POSE_QUEUE = 1, 2, 3, 4, 5, 6
SHORT_OUTBOX = 7


@jitable
def _take(ps: FloatArray, at: int, k: int) -> int:
    """Start index of ``k`` numbers in the current block of the stream at ``ps[at]``."""
    left = ps[at + 1] - k
    if left < 0.0:
        ps[at] += 1.0
        left = BLOCK - k
    ps[at + 1] = left
    return int(left)


@jitable
def _logistic2(x: float, y: float) -> float:
    """The product of two logistics."""
    return (1.0 / (1.0 + math.exp(-x if x > -50.0 else 50.0))) * (
        1.0 / (1.0 + math.exp(-y if y > -50.0 else 50.0))
    )


@jitable
def _due(ps: FloatArray, m: int, t: float) -> bool:
    """Whether module ``m`` processes the image at ``t``; slots are start + k period."""
    if t < ps[m + M_NEXT]:
        return False
    if ps[m + M_START] != ps[m + M_START]:  # the first capture sets the phase
        ps[m + M_START] = t
    start, period = ps[m + M_START], ps[m + M_PERIOD]
    slot = ps[m + M_SLOT]
    # Skip the slots a coarse world step missed; a nanosecond of tolerance keeps a
    # world stepping at the module's own period from slipping a step.
    while start + slot * period <= t + SLOT_TOLERANCE_S:
        slot += 1.0
    ps[m + M_SLOT] = slot
    ps[m + M_NEXT] = start + slot * period - SLOT_TOLERANCE_S
    return True


@jitable
def _ready(
    ps: FloatArray,
    m: int,
    lag: int,
    t: float,
    u_drop: float,
    u_spike: float,
    u_size: float,
    z: float,
) -> float:
    """When a frame captured at ``t`` arrives [s]; NaN if it is dropped."""
    latency = ps[lag] + ps[lag + 1] * z
    latency = ps[lag + 2] if latency < ps[lag + 2] else latency
    if u_spike < ps[lag + 3]:
        latency += ps[lag + 4] + ps[lag + 5] * u_size
    if u_drop < ps[lag + 6]:
        return math.nan
    ready = t + latency
    last: float = ps[m + M_LAST_READY]
    ready = last if ready < last else ready
    ps[m + M_LAST_READY] = ready
    return ready


@jitable
def _move_to_outbox(
    ps: FloatArray, q: FloatArray, head_at: int, module: int, width: int, outbox: FloatArray,
    t: float,
) -> None:  # fmt: skip
    """Move the head frame of queue ``q`` (``width`` numbers per item) to the outbox at ``t``."""
    head = int(ps[head_at])
    row = q[head]
    n = int(row[Q_COUNT])
    at = int(ps[OUTBOX_LEN])
    outbox[at], outbox[at + 1], outbox[at + 2], outbox[at + 3] = row[Q_CAPTURE], module, t, n
    for j in range(width * n):
        outbox[at + 4 + j] = row[Q_BOXES + j]
    ps[OUTBOX_LEN] = at + 4 + width * n
    ps[head_at] = (head + 1) % len(q)
    ps[head_at + 1] -= 1.0


@jitable
def mark_arrivals(
    ps: FloatArray, det_q: FloatArray, pose_q: FloatArray, outbox: FloatArray, t: float
) -> None:
    """Frames ready by ``t`` [s] arrive: they move to the outbox, in capture order.

    Frames of one module never overtake each other; frames that arrive
    together are ordered by capture time (the detector's first on a tie), and
    after every frame that arrived before.  ``ps[NEXT_READY]`` becomes the
    ready time of the next frame on its way.
    """
    while True:
        d_ok = ps[DET_Q_COUNT] > 0.0 and det_q[int(ps[DET_Q_HEAD]), Q_READY] <= t
        p_ok = ps[POSE_Q_COUNT] > 0.0 and pose_q[int(ps[POSE_Q_HEAD]), Q_READY] <= t
        if d_ok and p_ok:
            d_first = (
                det_q[int(ps[DET_Q_HEAD]), Q_CAPTURE] <= pose_q[int(ps[POSE_Q_HEAD]), Q_CAPTURE]
            )
        elif d_ok or p_ok:
            d_first = d_ok
        else:
            break
        if d_first:
            _move_to_outbox(ps, det_q, DET_Q_HEAD, 0, 5, outbox, t)
        else:
            _move_to_outbox(ps, pose_q, POSE_Q_HEAD, 1, 6, outbox, t)
    a = det_q[int(ps[DET_Q_HEAD]), Q_READY] if ps[DET_Q_COUNT] > 0.0 else math.inf
    b = pose_q[int(ps[POSE_Q_HEAD]), Q_READY] if ps[POSE_Q_COUNT] > 0.0 else math.inf
    ps[NEXT_READY] = a if a < b else b


@jitable
def _enqueue(ps: FloatArray, q: FloatArray, head_at: int, ready: float) -> int:
    """Row index of a new entry at the back of queue ``q``; updates the next arrival."""
    cap = len(q)
    count = int(ps[head_at + 1])
    row = (int(ps[head_at]) + count) % cap
    ps[head_at + 1] = count + 1
    if ready < ps[NEXT_READY]:
        ps[NEXT_READY] = ready
    return row


@jitable
def _detect(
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
    iu = _take(ps, DET_U, 4)  # drop, spike, spike size, detect
    i_n = _take(ps, DET_N, 6)  # 4 corners, confidence, latency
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
            quality = _logistic2(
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
    i_fp = _take(ps, FP_U, 1)
    u_fp = fp_u[int(ps[FP_U]), i_fp]
    if u_fp > ps[P_NO_FP]:
        n_boxes = _false_positives(ps, u_fp, rec, n_boxes, fp_u)
    ready = _ready(ps, DET, DET_LAG, t, u[iu], u[iu + 1], u[iu + 2], z[i_n + 5])
    rec[R_CAPTURE], rec[R_READY], rec[R_DET_COUNT] = t, ready, n_boxes
    rec[R_DET_P], rec[R_DET_CONTRAST], rec[R_DET_RANGE] = (
        probability,
        math.exp(ln_contrast),
        range_m,
    )
    ps[DET_SEQ] += 1.0
    if ready == ready:
        row = det_q[_enqueue(ps, det_q, DET_Q_HEAD, ready)]
        row[Q_READY], row[Q_CAPTURE], row[Q_COUNT] = ready, t, n_boxes
        for j in range(5 * n_boxes):
            row[Q_BOXES + j] = rec[R_DET_BOXES + j]


@jitable
def _false_positives(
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
        i = _take(ps, FP_U, 5)
        row = fp_u[int(ps[FP_U])]
        a, bb, c, d, e = row[i], row[i + 1], row[i + 2], row[i + 3], row[i + 4]
        bw, bh = lo * (hi / lo) ** a, lo * (hi / lo) ** bb
        x, y = c * (w_img - bw), d * (h_img - bh)
        at = R_DET_BOXES + 5 * n_boxes
        rec[at], rec[at + 1], rec[at + 2], rec[at + 3] = x, y, x + bw, y + bh
        rec[at + 4] = c_lo + (c_hi - c_lo) * e
        n_boxes += 1
    for j in range(1, n_boxes):  # insertion sort on -confidence
        while j > 0 and rec[R_DET_BOXES + 5 * (j - 1) + 4] < rec[R_DET_BOXES + 5 * j + 4]:
            lo_at, hi_at = R_DET_BOXES + 5 * (j - 1), R_DET_BOXES + 5 * j
            for q in range(5):
                rec[lo_at + q], rec[hi_at + q] = rec[hi_at + q], rec[lo_at + q]
            j -= 1
    return n_boxes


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
    iu = _take(ps, POSE_U, 7)  # available, outlier, side, swap, drop, spike, size
    i_n = _take(ps, POSE_N, 9)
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
            quality = _logistic2((width_px - w50) / w_scale, (ln_contrast - ln_c50) / c_scale)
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
    ready = _ready(ps, POSE, POSE_LAG, t, u[iu + 4], u[iu + 5], u[iu + 6], z[i_n + 8])
    rec[R_CAPTURE], rec[R_READY], rec[R_POSE_COUNT] = t, ready, n_pairs
    rec[R_POSE_WIDTH], rec[R_POSE_P] = width_px, probability
    rec[R_POSE_CONTRAST], rec[R_POSE_RANGE] = math.exp(ln_contrast), range_m
    ps[POSE_SEQ] += 1.0
    if ready == ready:
        row = pose_q[_enqueue(ps, pose_q, POSE_Q_HEAD, ready)]
        row[Q_READY], row[Q_CAPTURE], row[Q_COUNT] = ready, t, n_pairs
        for j in range(6 * n_pairs):
            row[Q_BOXES + j] = rec[R_POSE_PAIR + j]


@jitable
def shortage(
    ps: FloatArray,
    stalls: FloatArray,
    n_stalls: int,
    det_q: FloatArray,
    pose_q: FloatArray,
    outbox: FloatArray,
    det_covered: int,
    pose_covered: int,
    n_fp_blocks: int,
    t: float,
) -> int:
    """What the arrays lack for one more capture at ``t`` (a SHORT_* code), 0 if nothing."""
    if ps[DET_FRAMES] + 1.0 > det_covered:
        return SHORT_DET
    if ps[POSE_FRAMES] + 1.0 > pose_covered:
        return SHORT_POSE
    if ps[FP_U] + 1.0 >= n_fp_blocks:  # a frame draws at most 101 numbers: one block change
        return SHORT_FP
    if not stalls[n_stalls - 1, 0] > t:
        return SHORT_STALLS
    if ps[DET_Q_COUNT] >= len(det_q):
        return SHORT_DET_QUEUE
    if ps[POSE_Q_COUNT] >= len(pose_q):
        return SHORT_POSE_QUEUE
    worst = (ps[DET_Q_COUNT] + 1.0) * (4 + 5 * MAX_BOXES) + (ps[POSE_Q_COUNT] + 1.0) * 10
    if ps[OUTBOX_LEN] + worst > len(outbox):  # every queued frame could arrive now
        return SHORT_OUTBOX
    return 0


@jitable
def capture(
    ps: FloatArray,
    t: float,
    c0: float,
    c1: float,
    c2: float,
    r: FloatArray,
    n: float,
    e: float,
    d: float,
    psi: float,
    posture: int,
    cm: float,
    sn: float,
    half_width: float,
    radius: float,
    cols: FloatArray,
    stalls: FloatArray,
    det_q: FloatArray,
    pose_q: FloatArray,
    det_u: FloatArray,
    det_n: FloatArray,
    fp_u: FloatArray,
    pose_u: FloatArray,
    pose_n: FloatArray,
) -> None:
    """Offer the camera image at ``t`` [s]; each module processes it when due.

    The camera sits at (c0, c1, c2) NED [m] with camera-to-NED rotation ``r``
    (row-major, 9); the
    diver's shoulder midpoint is at (n, e, d) with heading ``psi``, in template
    ``posture`` whose leg swing gives (cm, sn) = (cos phi - 1, sin phi).  The
    caller has checked :func:`shortage`.
    """
    if t < ps[NEXT_EVENT]:
        return
    while t >= ps[STALL_END]:  # stalls that ended before now
        i = int(ps[STALL_I]) + 1
        ps[STALL_I], ps[STALL_START], ps[STALL_END] = i, stalls[i, 0], stalls[i, 1]
    det_due = t >= ps[DET + M_NEXT] and _due(ps, DET, t)
    pose_due = t >= ps[POSE + M_NEXT] and _due(ps, POSE, t)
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
        m9 = ps[SCRATCH : SCRATCH + 50]
        _silhouette_map(
            ps, r, c0, c1, c2, n, e, d, psi, cm, sn, m9, ps[SCRATCH + 50 : SCRATCH + 65]
        )
        _detect(
            ps,
            t,
            cols,
            posture,
            mz,
            m9,
            radius,
            ln_contrast,
            range_m,
            det_q,
            ps[DET_REC : DET_REC + DET_RECORD],
            det_u,
            det_n,
            fp_u,
        )
    if pose_due:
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
            pose_q,
            ps[POSE_REC : POSE_REC + POSE_RECORD],
            pose_u,
            pose_n,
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
    ``adroc.sim.diver._leg_basis``); pixel rows = (K R^T (NED - camera)); ``rk`` (3, 5)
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
