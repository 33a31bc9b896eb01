"""The simulated perception's state vector, queues and random streams, and their kernels.

The layout (offsets into the state vector ``ps``, the rows of the delivery
queues, the outbox and the records) is shared by the model
(:mod:`adroc.sim.perception.kernel`), the closed-loop world
(:mod:`adroc.sim.env_kernel`) and the owner of the arrays
(:class:`~adroc.sim.perception.model.SimPerception`).  The kernels here keep the
books: random draws, module slots, latency, the in-order queues, arrival
into the outbox, and what the arrays lack before the next capture.

Random numbers come in blocks of :data:`BLOCK` (rows of a 2-D array per
stream).  A draw takes its numbers off the end of the current block's unused
part; when too few are left the next block is started and the rest is lost.
The owner appends blocks before the kernels need them (:func:`shortage`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from adroc.sim._jit import compiled, jitable
from adroc.sim._layout import Layout

FloatArray = NDArray[np.float64]

BLOCK = 1024
"""Random numbers per block."""
MAX_BOXES = 21
"""Boxes one detector frame can hold: the diver and up to 20 false positives."""
MAX_FALSE_POSITIVES = MAX_BOXES - 1
SLOT_TOLERANCE_S = 1e-9

# -- Layouts (see adroc.sim._layout): every offset below is declared once, in order. --------
# One item of a frame: a detector box, a pose estimator's shoulder pair.
_BOX = Layout("box")
BOX_X0 = _BOX.field("BOX_X0")
BOX_Y0 = _BOX.field("BOX_Y0")
BOX_X1 = _BOX.field("BOX_X1")
BOX_Y1 = _BOX.field("BOX_Y1")
BOX_CONF = _BOX.field("BOX_CONF")
BOX = _BOX.size
_PAIR = Layout("shoulder pair")
PAIR_LEFT = _PAIR.field("PAIR_LEFT", 3)  # x, y, confidence
PAIR_RIGHT = _PAIR.field("PAIR_RIGHT", 3)
PAIR = _PAIR.size

# A module's schedule: period, phase start, slot, next slot, last ready time.
_MODULE = Layout("module")
M_PERIOD = _MODULE.field("M_PERIOD")
M_START = _MODULE.field("M_START")
M_SLOT = _MODULE.field("M_SLOT")
M_NEXT = _MODULE.field("M_NEXT")
M_LAST_READY = _MODULE.field("M_LAST_READY")
MODULE = _MODULE.size
# A module's latency: latency, jitter, latency floor, spike p, spike min, spike span, drop p.
_LAG = Layout("lag")
L_LATENCY = _LAG.field("L_LATENCY")
L_JITTER = _LAG.field("L_JITTER")
L_FLOOR = _LAG.field("L_FLOOR")
L_SPIKE_P = _LAG.field("L_SPIKE_P")
L_SPIKE_MIN = _LAG.field("L_SPIKE_MIN")
L_SPIKE_SPAN = _LAG.field("L_SPIKE_SPAN")
L_DROP_P = _LAG.field("L_DROP_P")
LAG = _LAG.size
# A random stream: the current block and the count of unused numbers left in it.
_STREAM = Layout("stream")
STREAM_BLOCK = _STREAM.field("STREAM_BLOCK")
STREAM_LEFT = _STREAM.field("STREAM_LEFT")
STREAM = _STREAM.size

# Queue rows: ready, capture time, item count, then the items (boxes or one pair).
_Q_ROW = Layout("queue row")
Q_READY = _Q_ROW.field("Q_READY")
Q_CAPTURE = _Q_ROW.field("Q_CAPTURE")
Q_COUNT = _Q_ROW.field("Q_COUNT")
Q_BOXES = _Q_ROW.size  # the items start here
DET_ROW = Q_BOXES + BOX * MAX_BOXES
POSE_ROW = Q_BOXES + PAIR
# Outbox entries, in delivery order: capture time, module (0 detector, 1 pose), arrival
# time, item count, then the items.
_OUT = Layout("outbox entry")
O_CAPTURE = _OUT.field("O_CAPTURE")
O_MODULE = _OUT.field("O_MODULE")
O_ARRIVAL = _OUT.field("O_ARRIVAL")
O_COUNT = _OUT.field("O_COUNT")
O_ITEMS = _OUT.size  # the items start here

# Records: the latest result of each module, delivered or not, with the truth.  Both start
# with capture, ready (NaN: dropped), has truth, true box or shoulders (4).
_RECORD = Layout("record")
R_CAPTURE = _RECORD.field("R_CAPTURE")
R_READY = _RECORD.field("R_READY")
R_HAS_TRUE = _RECORD.field("R_HAS_TRUE")
R_TRUE = _RECORD.field("R_TRUE", 4)
# Detector: then probability, contrast, range, box count, boxes.
_DET_RECORD = Layout("detector record", base=_RECORD)
R_DET_P = _DET_RECORD.field("R_DET_P")
R_DET_CONTRAST = _DET_RECORD.field("R_DET_CONTRAST")
R_DET_RANGE = _DET_RECORD.field("R_DET_RANGE")
R_DET_COUNT = _DET_RECORD.field("R_DET_COUNT")
R_DET_BOXES = _DET_RECORD.field("R_DET_BOXES", BOX * MAX_BOXES)
DET_RECORD = _DET_RECORD.size
# Pose: then shoulder width, probability, contrast, range, pair count, the pair.
_POSE_RECORD = Layout("pose record", base=_RECORD)
R_POSE_WIDTH = _POSE_RECORD.field("R_POSE_WIDTH")
R_POSE_P = _POSE_RECORD.field("R_POSE_P")
R_POSE_CONTRAST = _POSE_RECORD.field("R_POSE_CONTRAST")
R_POSE_RANGE = _POSE_RECORD.field("R_POSE_RANGE")
R_POSE_COUNT = _POSE_RECORD.field("R_POSE_COUNT")
R_POSE_PAIR = _POSE_RECORD.field("R_POSE_PAIR", PAIR)
POSE_RECORD = _POSE_RECORD.size

# The kernels' scratch: the silhouette map (10, 5) and its (3, 5) factor, and 5 spare.
_SCRATCH = Layout("scratch")
X_MAP = _SCRATCH.field("X_MAP", 50)
X_RK = _SCRATCH.field("X_RK", 15)
X_SPARE = _SCRATCH.field("X_SPARE", 5)

# The state vector ``ps``.
_PS = Layout("ps")
NEXT_EVENT = _PS.field("NEXT_EVENT")  # earliest time capture() does anything [s]
NEXT_READY = _PS.field("NEXT_READY")  # earliest ready time among queued frames not yet arrived [s]
STALL_I = _PS.field("STALL_I")  # index of the current stall in the schedule
STALL_START = _PS.field("STALL_START")
STALL_END = _PS.field("STALL_END")
DET = _PS.field("DET", MODULE)
POSE = _PS.field("POSE", MODULE)
DET_LAG = _PS.field("DET_LAG", LAG)
POSE_LAG = _PS.field("POSE_LAG", LAG)
DET_K = _PS.field("DET_K", 10)  # detector constants (see SimPerception)
POSE_K = _PS.field("POSE_K", 14)  # pose constants
FP_K = _PS.field("FP_K", 4)  # false-positive size low, high, confidence low, high
P_NO_FP = _PS.field("P_NO_FP")
FP_MEAN = _PS.field("FP_MEAN")
IMG = _PS.field("IMG", 6)  # width, height, near, focal length, cx, cy
LN_C0 = _PS.field("LN_C0")
ATTENUATION = _PS.field("ATTENUATION")
KK = _PS.field("KK", 15)  # (3, 5) camera (x, y, z) -> (u z, v z, -u z, -v z, z), row-major
DET_U = _PS.field("DET_U", STREAM)  # random streams
DET_N = _PS.field("DET_N", STREAM)
FP_U = _PS.field("FP_U", STREAM)
POSE_U = _PS.field("POSE_U", STREAM)
POSE_N = _PS.field("POSE_N", STREAM)
DET_FRAMES = _PS.field("DET_FRAMES")  # frames drawn for
POSE_FRAMES = _PS.field("POSE_FRAMES")
# Each queue's head, then its count (the kernels read the count at head + 1).
DET_Q_HEAD = _PS.field("DET_Q_HEAD")
DET_Q_COUNT = _PS.field("DET_Q_COUNT")
POSE_Q_HEAD = _PS.field("POSE_Q_HEAD")
POSE_Q_COUNT = _PS.field("POSE_Q_COUNT")
DET_SEQ = _PS.field("DET_SEQ")  # counts of records written
POSE_SEQ = _PS.field("POSE_SEQ")
OUTBOX_LEN = _PS.field("OUTBOX_LEN")  # numbers in the outbox: arrived frames waiting for the owner
DET_REC = _PS.field("DET_REC", DET_RECORD)
POSE_REC = _PS.field("POSE_REC", POSE_RECORD)
SCRATCH = _PS.field("SCRATCH", _SCRATCH.size)
N_STATE = _PS.size

LAYOUTS = (_BOX, _PAIR, _MODULE, _LAG, _STREAM, _Q_ROW, _OUT, _RECORD, _DET_RECORD,
           _POSE_RECORD, _SCRATCH, _PS)
"""Every layout declared here (each checked against this module's names at import)."""
for _layout in LAYOUTS:
    _layout.check(globals())


class PerceptionArrays(NamedTuple):
    """The simulated perception's arrays, as the kernels take them (owner: ``SimPerception``)."""

    ps: FloatArray
    """The state vector (layout above)."""
    stalls: FloatArray
    """(start, end) [s] of the stalls laid out so far."""
    det_q: FloatArray
    """Detector queue, rows of ``DET_ROW``."""
    pose_q: FloatArray
    """Pose queue, rows of ``POSE_ROW``."""
    outbox: FloatArray
    """Arrived frames waiting for the owner (entries laid out above)."""
    det_u: FloatArray
    """Random blocks: detector uniforms and normals, false-positive uniforms, pose ones."""
    det_n: FloatArray
    fp_u: FloatArray
    pose_u: FloatArray
    pose_n: FloatArray


class CameraPose(NamedTuple):
    """Where the camera is when it takes an image."""

    north_m: float
    east_m: float
    down_m: float
    rotation: FloatArray
    """Camera-to-NED rotation, row-major (9)."""


class DiverPose(NamedTuple):
    """The diver in the image: shoulder midpoint, heading, posture, leg swing and shape."""

    north_m: float
    east_m: float
    down_m: float
    heading_rad: float
    posture: int
    """Index of the posture template."""
    swing_cm: float
    """Leg swing ``cos(phi) - 1``."""
    swing_sn: float
    """Leg swing ``sin(phi)``."""
    half_width_m: float
    """Half the shoulder width."""
    radius_m: float
    """The diver's reach (bounding radius)."""
    columns: FloatArray
    """The posture templates' silhouette columns (``Diver.kernel_columns``)."""


# Shortage codes of :func:`shortage` (0: none).
SHORT_DET, SHORT_POSE, SHORT_FP, SHORT_STALLS, SHORT_DET_QUEUE, SHORT_POSE_QUEUE = 1, 2, 3, 4, 5, 6
SHORT_OUTBOX = 7


@jitable
def take(ps: FloatArray, at: int, k: int) -> int:
    """Start index of ``k`` numbers in the current block of the stream at ``ps[at]``."""
    left = ps[at + STREAM_LEFT] - k
    if left < 0.0:
        ps[at + STREAM_BLOCK] += 1.0
        left = BLOCK - k
    ps[at + STREAM_LEFT] = left
    return int(left)


@jitable
def due(ps: FloatArray, m: int, t: float) -> bool:
    """Whether module ``m`` processes the image at ``t``; slots are start + k period."""
    if t < ps[m + M_NEXT]:
        return False
    if ps[m + M_START] != ps[m + M_START]:  # the first capture sets the phase
        ps[m + M_START] = t
    start, period = ps[m + M_START], ps[m + M_PERIOD]
    slot = ps[m + M_SLOT]
    # Skip the slots a coarse world step missed (a long gap in one jump, to a slot
    # short of the answer); a nanosecond of tolerance keeps a world stepping at the
    # module's own period from slipping a step.
    jump = math.floor((t + SLOT_TOLERANCE_S - start) / period) - 1.0
    slot = jump if jump > slot else slot
    while start + slot * period <= t + SLOT_TOLERANCE_S:
        slot += 1.0
    ps[m + M_SLOT] = slot
    ps[m + M_NEXT] = start + slot * period - SLOT_TOLERANCE_S
    return True


@jitable
def ready_time(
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
    latency = ps[lag + L_LATENCY] + ps[lag + L_JITTER] * z
    latency = ps[lag + L_FLOOR] if latency < ps[lag + L_FLOOR] else latency
    if u_spike < ps[lag + L_SPIKE_P]:
        latency += ps[lag + L_SPIKE_MIN] + ps[lag + L_SPIKE_SPAN] * u_size
    if u_drop < ps[lag + L_DROP_P]:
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
) -> None:
    """Move the head frame of queue ``q`` (``width`` numbers per item) to the outbox at ``t``."""
    head = int(ps[head_at])
    row = q[head]
    n = int(row[Q_COUNT])
    at = int(ps[OUTBOX_LEN])
    outbox[at + O_CAPTURE], outbox[at + O_MODULE] = row[Q_CAPTURE], module
    outbox[at + O_ARRIVAL], outbox[at + O_COUNT] = t, n
    for j in range(width * n):
        outbox[at + O_ITEMS + j] = row[Q_BOXES + j]
    ps[OUTBOX_LEN] = at + O_ITEMS + width * n
    ps[head_at] = (head + 1) % len(q)
    ps[head_at + 1] -= 1.0


@jitable
def mark_arrivals(pa: PerceptionArrays, t: float) -> None:
    """Frames ready by ``t`` [s] arrive: they move to the outbox, in capture order.

    Frames of one module never overtake each other; frames that arrive
    together are ordered by capture time (the detector's first on a tie), and
    after every frame that arrived before.  ``ps[NEXT_READY]`` becomes the
    ready time of the next frame on its way.
    """
    ps, det_q, pose_q, outbox = pa.ps, pa.det_q, pa.pose_q, pa.outbox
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
            _move_to_outbox(ps, det_q, DET_Q_HEAD, 0, BOX, outbox, t)
        else:
            _move_to_outbox(ps, pose_q, POSE_Q_HEAD, 1, PAIR, outbox, t)
    a = det_q[int(ps[DET_Q_HEAD]), Q_READY] if ps[DET_Q_COUNT] > 0.0 else math.inf
    b = pose_q[int(ps[POSE_Q_HEAD]), Q_READY] if ps[POSE_Q_COUNT] > 0.0 else math.inf
    ps[NEXT_READY] = a if a < b else b


@jitable
def enqueue(
    ps: FloatArray, q: FloatArray, head_at: int, ready: float, t: float, n: int, width: int,
    values: FloatArray, at: int,
) -> None:
    """Queue a frame captured at ``t`` that is ready at ``ready``; updates the next arrival.

    The frame holds ``n`` items of ``width`` numbers, copied from ``values[at:]``.
    """
    count = int(ps[head_at + 1])
    row = q[(int(ps[head_at]) + count) % len(q)]
    ps[head_at + 1] = count + 1
    if ready < ps[NEXT_READY]:
        ps[NEXT_READY] = ready
    row[Q_READY], row[Q_CAPTURE], row[Q_COUNT] = ready, t, n
    for j in range(width * n):
        row[Q_BOXES + j] = values[at + j]


@jitable
def shortage(pa: PerceptionArrays, det_covered: int, pose_covered: int, n_fp_blocks: int,
             t: float) -> int:
    """What the arrays lack for one more capture at ``t`` (a SHORT_* code), 0 if nothing.

    ``det_covered`` and ``pose_covered`` are the frames the random blocks drawn so far
    cover, ``n_fp_blocks`` the false-positive blocks drawn.
    """
    ps, stalls, det_q, pose_q, outbox = pa.ps, pa.stalls, pa.det_q, pa.pose_q, pa.outbox
    n_stalls = len(stalls)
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
    worst = (ps[DET_Q_COUNT] + 1.0) * (O_ITEMS + BOX * MAX_BOXES) + (ps[POSE_Q_COUNT] + 1.0) * (
        O_ITEMS + PAIR
    )
    if ps[OUTBOX_LEN] + worst > len(outbox):  # every queued frame could arrive now
        return SHORT_OUTBOX
    return 0


mark_arrivals_compiled = compiled(mark_arrivals)
""":func:`mark_arrivals` compiled by numba (lazily), or the function itself without numba."""
