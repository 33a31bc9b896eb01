"""Simulated perception: a diver detector and a shoulder pose estimator with noise and lag.

Both modules look at the diver through the :class:`~adroc.sim.camera.Camera`;
the contrast comes from a :class:`~adroc.sim.water.WaterProfile`, every other figure
from a :class:`~adroc.sim.perception.profile.PerceptionProfile`.

* Detector: the box is the extent of the projected silhouette, clipped to the
  image (open arms widen it, a side-on diver narrows it, a diver at the edge
  gives the box of the visible part).  It is found with probability
  ``max_probability x size factor x contrast factor``, with corner noise that
  grows with the box, a confidence that rises with the same two factors, and
  Poisson false positives.
* Pose: the two shoulder keypoints, projected.  Their apparent width falls out
  of the geometry (a turned diver's shoulders shrink by the cosine of the
  angle), and shoulders come only when that width and the contrast make them
  resolvable.  Joint noise, occasional outliers and left/right swaps.
* Timing: each module fires at its own rate on the world's captures, delivers
  after a latency with jitter and occasional spikes (a module's frames stay in
  order: a late frame holds up the next), loses some frames, and nothing is
  processed during system stalls.

Randomness comes from streams spawned from the Generator at :meth:`SimPerception.reset`,
one per module, each drawing a fixed count per frame, so runs are reproducible
and two profiles under one seed share their random numbers.

The model itself is :mod:`adroc.sim.perception.kernel` (its books in
:mod:`adroc.sim.perception.state`), compiled when numba is
importable; this class owns its arrays, draws the random blocks it needs and
turns delivered rows into :class:`~adroc.types.PerceptionFrame` objects.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from adroc.errors import InputError
from adroc.sim.camera import Camera
from adroc.sim.diver.model import Diver
from adroc.sim.diver.motion import D_POSTURE, leg_swing
from adroc.sim.perception import kernel as K
from adroc.sim.perception import state as S
from adroc.sim.perception.profile import LagParams, ModuleParams, PerceptionProfile
from adroc.sim.perception.records import Box, DetectionRecord, PoseRecord
from adroc.sim.perception.streams import PairStream
from adroc.sim.water import WaterProfile
from adroc.types import BoundingBox, Keypoint, PerceptionFrame, Shoulders

FloatArray = NDArray[np.float64]
_capture = K.capture_compiled
_mark_arrivals = S.mark_arrivals_compiled


_QUEUE_ROWS = 64
"""Initial rows of each delivery queue (doubled when full)."""


def _lag_constants(params: ModuleParams, lag: LagParams) -> tuple[float, ...]:
    spike_span = lag.spike_max_s - lag.spike_min_s
    return (params.latency_s, params.latency_jitter_s, lag.latency_min_s, lag.spike_probability,
            lag.spike_min_s, spike_span, params.drop_probability)


class SimPerception:
    """Simulated detector and pose estimator for one camera (see the module docstring).

    Parameters
    ----------
    camera
        The camera both modules look through.
    water
        The water: contrast over range.
    profile
        The detector's and pose estimator's figures and the lag.
    rng
        Source of all randomness; child streams are drawn from it at :meth:`reset`.
    """

    def __init__(self, camera: Camera, water: WaterProfile, profile: PerceptionProfile,
                 rng: np.random.Generator) -> None:
        self.camera = camera
        self.water = water
        self.profile = profile
        self._rng = rng
        self._constants = self._pack_constants()
        self.reset()

    def _pack_constants(self) -> FloatArray:
        """The kernel state with the model's constants filled in (see perception_state)."""
        camera, w, water = self.camera, self.profile, self.water
        d, p = w.detector, w.pose
        k = camera.width_px / w.reference_image_width_px  # pixel figures scale with the width
        ps = np.zeros(S.N_STATE)
        ps[S.DET_K : S.DET_K + 10] = (
            d.max_probability, d.size_50_px * k, d.size_scale_px * k, math.log(d.contrast_50),
            d.log_contrast_scale, d.corner_sigma_px * k, d.corner_sigma_fraction,
            d.confidence_low, d.confidence_high - d.confidence_low, d.confidence_sigma,
        )
        ps[S.POSE_K : S.POSE_K + 14] = (
            p.max_probability, p.shoulder_width_50_px * k, p.shoulder_width_scale_px * k,
            math.log(p.contrast_50), p.log_contrast_scale, p.joint_sigma_px * k,
            p.joint_sigma_fraction, p.confidence_low, p.confidence_high - p.confidence_low,
            p.confidence_sigma, p.outlier_probability, p.outlier_sigma_fraction,
            p.outlier_confidence_factor, p.swap_probability,
        )
        ps[S.FP_K : S.FP_K + 4] = (
            d.false_positive_size_min_px * k, d.false_positive_size_max_px * k,
            0.5 * d.confidence_low, d.false_positive_confidence_max,
        )
        ps[S.P_NO_FP] = math.exp(-d.false_positives_per_frame)
        ps[S.FP_MEAN] = d.false_positives_per_frame
        f, cx, cy = camera.focal_length_px, camera.cx_px, camera.cy_px
        ps[S.IMG : S.IMG + 6] = (camera.width_px, camera.height_px, camera.near_m, f, cx, cy)
        ps[S.LN_C0] = math.log(water.inherent_contrast)
        ps[S.ATTENUATION] = water.beam_attenuation_per_m
        kk = [[f, 0.0, cx], [0.0, f, cy], [-f, 0.0, -cx], [0.0, -f, -cy], [0.0, 0.0, 1.0]]
        ps[S.KK : S.KK + 15] = np.array(kk).T.ravel()  # camera (x, y, z) -> (u z, v z, -u z, ...)
        ps[S.DET_LAG : S.DET_LAG + S.LAG] = _lag_constants(d, w.lag)
        ps[S.POSE_LAG : S.POSE_LAG + S.LAG] = _lag_constants(p, w.lag)
        ps[S.DET + S.M_PERIOD] = 1.0 / d.rate_hz
        ps[S.POSE + S.M_PERIOD] = 1.0 / p.rate_hz
        return ps

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Empty the queues, restart the schedules and spawn fresh random streams."""
        if rng is not None:
            self._rng = rng
        seeds = self._rng.integers(0, 2**63 - 1, size=4).tolist()
        det, fp, pose, lag = (np.random.default_rng(s) for s in seeds)
        self._det_stream = PairStream(det, 4, 6)  # detect, drop, spike, size | corners, conf, lag
        self._pose_stream = PairStream(pose, 7, 9)
        self._fp_rng, self._lag_rng = fp, lag
        self.fp_uniforms = np.empty((0, S.BLOCK))
        ps = self._constants.copy()
        ps[S.NEXT_EVENT], ps[S.NEXT_READY] = -math.inf, math.inf
        for m in (S.DET, S.POSE):
            ps[m + S.M_START], ps[m + S.M_NEXT] = math.nan, -math.inf
            ps[m + S.M_LAST_READY] = -math.inf
        for at in (S.DET_U, S.DET_N, S.FP_U, S.POSE_U, S.POSE_N):
            ps[at] = -1.0  # no block yet
        self.state = ps
        """The kernel's state vector (offsets in :mod:`adroc.sim.perception.state`)."""
        self.det_queue = np.zeros((_QUEUE_ROWS, S.DET_ROW))
        self.pose_queue = np.zeros((_QUEUE_ROWS, S.POSE_ROW))
        self.outbox = np.zeros(_QUEUE_ROWS * (S.DET_ROW + S.POSE_ROW))
        """Arrived frames waiting for :meth:`poll` (layout in perception_state)."""
        self.det_record = ps[S.DET_REC : S.DET_REC + S.DET_RECORD]  # views into the state
        self.pose_record = ps[S.POSE_REC : S.POSE_REC + S.POSE_RECORD]
        self._lag_u = np.empty((0, S.BLOCK))
        self._lag_at = np.array([-1.0, 0.0])  # block, numbers left: as the kernel's streams
        self._stall_list: list[tuple[float, float]] = []
        self._extend_stalls(0.0)
        ps[S.STALL_START], ps[S.STALL_END] = self._stall_list[0]
        self._det_cache: tuple[float, DetectionRecord | None] = (0.0, None)
        self._pose_cache: tuple[float, PoseRecord | None] = (0.0, None)

    def _extend_stalls(self, t_s: float) -> None:
        """Lay out stalls until one starts after ``t_s`` [s] (they use only the lag stream)."""
        lag, stalls = self.profile.lag, self._stall_list
        end = stalls[-1][1] if stalls else 0.0
        while not stalls or stalls[-1][0] <= t_s:
            if self._lag_at[0] + 1.0 >= len(self._lag_u):
                self._lag_u = np.concatenate([self._lag_u, self._lag_rng.random((4, S.BLOCK))])
            i = S.take(self._lag_at, 0, 2)
            u_gap, u_len = self._lag_u[int(self._lag_at[0]), i : i + 2].tolist()
            rate = lag.stall_rate_per_s
            start = end + (-math.log(1.0 - u_gap) / rate if rate else math.inf)
            end = start + lag.stall_min_s + (lag.stall_max_s - lag.stall_min_s) * u_len
            stalls.append((start, end))
        self.stall_schedule = np.array(stalls)
        """(start, end) [s] of the stalls laid out so far, as the kernel reads them."""

    def prepare(self, t_s: float) -> None:
        """Give the kernel what it needs for one more capture at ``t_s`` [s]."""
        while code := S.shortage(self.kernel_arrays, self._det_stream.frames,
                                 self._pose_stream.frames, len(self.fp_uniforms), t_s):
            self.supply(code, t_s)

    def supply(self, code: int, t_s: float) -> None:
        """Make up the shortage ``code`` (a ``perception_state.SHORT_*``) found at ``t_s``."""
        if code == S.SHORT_DET:
            self._det_stream.drop_spent(self.state, S.DET_U, S.DET_N)
            self._det_stream.cover(self._det_stream.frames + 256)
        elif code == S.SHORT_POSE:
            self._pose_stream.drop_spent(self.state, S.POSE_U, S.POSE_N)
            self._pose_stream.cover(self._pose_stream.frames + 256)
        elif code == S.SHORT_FP:
            spent = max(0, int(self.state[S.FP_U]))  # blocks before the current one
            self.state[S.FP_U] -= spent
            self.fp_uniforms = np.concatenate([self.fp_uniforms[spent:],
                                               self._fp_rng.random((4, S.BLOCK))])
        elif code == S.SHORT_STALLS:
            self._extend_stalls(t_s + 60.0)
        elif code == S.SHORT_DET_QUEUE:
            self.det_queue = self._grown(self.det_queue, S.DET_Q_HEAD)
        elif code == S.SHORT_POSE_QUEUE:
            self.pose_queue = self._grown(self.pose_queue, S.POSE_Q_HEAD)
        elif code == S.SHORT_OUTBOX:
            self.outbox = np.concatenate([self.outbox, np.zeros_like(self.outbox)])
        else:
            raise ValueError(f"unknown shortage code {code!r}")

    def _grown(self, queue: FloatArray, head_at: int) -> FloatArray:
        """The queue in twice the rows, its entries moved to the front in order."""
        head, count = int(self.state[head_at]), int(self.state[head_at + 1])
        out = np.zeros((2 * len(queue), queue.shape[1]))
        out[:count] = np.roll(queue, -head, axis=0)[:count]
        self.state[head_at] = 0.0
        return out

    @property
    def streams(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """The random blocks the kernel reads: detector u and z, false positives, pose u and z."""
        d, p = self._det_stream, self._pose_stream
        return d.uniforms, d.normals, self.fp_uniforms, p.uniforms, p.normals

    @property
    def kernel_arrays(self) -> S.PerceptionArrays:
        """The arrays the kernels take (replaced when they grow: ask again after :meth:`supply`)."""
        return S.PerceptionArrays(self.state, self.stall_schedule, self.det_queue,
                                  self.pose_queue, self.outbox, *self.streams)

    @property
    def coverage(self) -> tuple[int, int, int]:
        """Detector frames, pose frames and false-positive blocks the random blocks cover."""
        return self._det_stream.frames, self._pose_stream.frames, len(self.fp_uniforms)

    @property
    def last_detection(self) -> DetectionRecord | None:
        """The detector's latest result (whether or not delivered yet)."""
        seq = self.state[S.DET_SEQ]
        if seq == 0.0:
            return None
        if self._det_cache[0] != seq:
            r = self.det_record.tolist()
            n = int(r[S.R_DET_COUNT])
            record = DetectionRecord(
                r[S.R_CAPTURE], None if r[S.R_READY] != r[S.R_READY] else r[S.R_READY],
                _boxes(r, S.R_DET_BOXES, n),
                _truth(r), r[S.R_DET_P], r[S.R_DET_CONTRAST], r[S.R_DET_RANGE],
            )
            self._det_cache = (seq, record)
        return self._det_cache[1]

    @property
    def last_pose(self) -> PoseRecord | None:
        """The pose estimator's latest result (whether or not delivered yet)."""
        seq = self.state[S.POSE_SEQ]
        if seq == 0.0:
            return None
        if self._pose_cache[0] != seq:
            r = self.pose_record.tolist()
            record = PoseRecord(
                r[S.R_CAPTURE], None if r[S.R_READY] != r[S.R_READY] else r[S.R_READY],
                _pairs(r, S.R_POSE_PAIR, int(r[S.R_POSE_COUNT])),
                _truth(r), r[S.R_POSE_WIDTH], r[S.R_POSE_P], r[S.R_POSE_CONTRAST],
                r[S.R_POSE_RANGE],
            )
            self._pose_cache = (seq, record)
        return self._pose_cache[1]

    @property
    def stalls(self) -> list[tuple[float, float]]:
        """(start, end) [s] of the stalls met so far."""
        return self._stall_list[: int(self.state[S.STALL_I])]

    @property
    def next_capture_s(self) -> float:
        """Earliest time at which :meth:`capture` will do anything [s].

        A world may skip computing the camera pose (and calling ``capture``)
        before then; calling it anyway is harmless.
        """
        return float(self.state[S.NEXT_EVENT])

    @property
    def pending(self) -> int:
        """Frames captured but not yet arrived (arrived ones wait for :meth:`poll`)."""
        return int(self.state[S.DET_Q_COUNT] + self.state[S.POSE_Q_COUNT])

    def capture(
        self, t_s: float, cam_pos_ned: FloatArray, r_cam_to_ned: FloatArray, diver: Diver
    ) -> None:
        """Offer the camera image at ``t_s`` [s]; each module processes it when due.

        Call at every physics step with the camera pose (position [m] in NED,
        camera-to-NED rotation) and a diver already updated to ``t_s``.

        Raises
        ------
        InputError
            For a non-finite time, or a camera pose that is not a finite (3,)
            position and (3, 3) rotation.
        """
        if not math.isfinite(t_s):
            raise InputError(f"capture time must be finite, got t_s={t_s!r}")
        if t_s < self.state[S.NEXT_EVENT]:
            return
        pos = np.asarray(cam_pos_ned, dtype=float)
        r = np.array(r_cam_to_ned, dtype=float)
        finite = np.isfinite(pos).all() and np.isfinite(r).all()
        if pos.shape != (3,) or r.shape != (3, 3) or not finite:
            raise InputError(
                f"camera pose must be a finite (3,) position and (3, 3) rotation, got "
                f"{cam_pos_ned!r} and {r_cam_to_ned!r}"
            )
        self.prepare(t_s)
        n, e, d, psi = diver.state()
        ds = diver.kernel_state
        cm, sn = leg_swing(ds)
        c0, c1, c2 = pos.tolist()
        r = r.ravel()
        seen = S.DiverPose(n, e, d, psi, int(ds[D_POSTURE]), float(cm), float(sn),
                           0.5 * diver.shoulder_width_m, diver.bounding_radius_m,
                           diver.kernel_columns)
        _capture(self.kernel_arrays, float(t_s), S.CameraPose(c0, c1, c2, r), seen)

    def poll(self, t_s: float) -> list[PerceptionFrame]:
        """Frames delivered by ``t_s`` [s], timestamped with their capture time.

        Frames come in the order they arrived; frames that arrived together
        (in one world step, or in one call) in capture order.  Within one
        module frames never overtake each other.  Across modules a frame with
        an earlier capture time can arrive after a later one of the other
        module (the two run independently).
        """
        return [frame for _, frame in self.poll_timed(t_s)]

    def poll_timed(self, t_s: float) -> list[tuple[float, PerceptionFrame]]:
        """:meth:`poll`, each frame with the time it arrived [s] (the step that found it ready)."""
        ps = self.state
        if t_s >= ps[S.NEXT_READY]:
            _mark_arrivals(self.kernel_arrays, float(t_s))
        n = int(ps[S.OUTBOX_LEN])
        if not n:
            return []
        values = self.outbox[:n].tolist()
        ps[S.OUTBOX_LEN] = 0.0
        w_img, h_img = self.camera.width_px, self.camera.height_px
        out: list[tuple[float, PerceptionFrame]] = []
        at = 0
        while at < n:
            capture_s, module = values[at + S.O_CAPTURE], values[at + S.O_MODULE]
            arrival_s, count = values[at + S.O_ARRIVAL], int(values[at + S.O_COUNT])
            at += S.O_ITEMS
            if module == 0.0:
                frame = PerceptionFrame(capture_s, w_img, h_img, _boxes(values, at, count))
                at += S.BOX * count
            else:
                frame = PerceptionFrame(capture_s, w_img, h_img, None, _pairs(values, at, count))
                at += S.PAIR * count
            out.append((arrival_s, frame))
        return out


def _boxes(v: list[float], at: int, n: int) -> tuple[BoundingBox, ...]:
    """``n`` boxes from the (x0, y0, x1, y1, confidence) quintuples at ``v[at:]``."""
    if n == 1:  # the usual case, without the generator
        return (BoundingBox(v[at], v[at + 1], v[at + 2], v[at + 3], v[at + 4]),)
    box = BoundingBox
    return tuple(
        box(v[i], v[i + 1], v[i + 2], v[i + 3], v[i + 4]) for i in range(at, at + S.BOX * n, S.BOX)
    )


def _truth(record: list[float]) -> Box | None:
    """The noise-free box or shoulder pair of a record, None if there was none."""
    if not record[S.R_HAS_TRUE]:
        return None
    a, b, c, d = record[S.R_TRUE : S.R_TRUE + 4]
    return (a, b, c, d)


def _pairs(v: list[float], at: int, n: int) -> tuple[Shoulders, ...]:
    """The shoulder pair (left x, y, confidence, right x, y, confidence) at ``v[at:]``, if any."""
    if not n:
        return ()
    return (Shoulders(Keypoint(v[at], v[at + 1], v[at + 2]),
                      Keypoint(v[at + 3], v[at + 4], v[at + 5])),)
