"""Simulated perception: a diver detector and a shoulder pose estimator with noise and lag.

Both modules look at the diver through the :class:`~adroc.sim.camera.Camera`;
every figure comes from a :class:`~adroc.sim.water.WaterProfile`.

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
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adroc.sim.camera import Camera
from adroc.sim.diver import Diver
from adroc.sim.water import LagParams, ModuleParams, WaterProfile
from adroc.types import BoundingBox, Keypoint, PerceptionFrame, Shoulders

FloatArray = NDArray[np.float64]
_max_cols = np.maximum.reduce
_Box = tuple[float, float, float, float]
_SLOT_TOLERANCE_S = 1e-9


class _Stream:
    """Buffered uniform and normal draws from one Generator, a fixed block per frame."""

    __slots__ = ("_rng", "_u", "_n", "_iu", "_in")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._u: list[float] = []
        self._n: list[float] = []
        self._iu = self._in = 0  # draws still unused: the buffers' first _iu and _in

    def draw(self, n_uniform: int, n_normal: int) -> tuple[list[float], list[float]]:
        """``n_uniform`` uniforms in [0, 1) and ``n_normal`` standard normals, as lists."""
        # Off the end of each buffer's unused part; one too short is refilled, its rest lost.
        iu, i_n = self._iu - n_uniform, self._in - n_normal
        if iu < 0:
            self._u = self._rng.random(1024).tolist()
            iu = 1024 - n_uniform
        if i_n < 0:
            self._n = self._rng.standard_normal(1024).tolist()
            i_n = 1024 - n_normal
        self._iu, self._in = iu, i_n
        return self._u[iu : iu + n_uniform], self._n[i_n : i_n + n_normal]

    def uniform(self) -> float:
        """One uniform, the same as ``draw(1, 0)[0][0]``."""
        self._iu -= 1
        if self._iu < 0:
            self._u = self._rng.random(1024).tolist()
            self._iu = 1023
        return self._u[self._iu]


def _logistic2(x: float, y: float) -> float:
    """The product of two logistics (in one call: this runs on every frame)."""
    exp = math.exp
    return (1.0 / (1.0 + exp(-x if x > -50.0 else 50.0))) * (
        1.0 / (1.0 + exp(-y if y > -50.0 else 50.0))
    )


@dataclass(frozen=True, slots=True)
class DetectionRecord:
    """What the simulated detector did on one capture, with the truth (for logging)."""

    capture_s: float
    """Capture time [s]; the frame's timestamp."""
    ready_s: float | None
    """When the frame is delivered [s]; None if it was dropped."""
    boxes: tuple[BoundingBox, ...]
    """What the detector reported (true detection and false positives) [px]."""
    true_box_px: _Box | None
    """Noise-free (x_min, y_min, x_max, y_max) of the visible silhouette, None if out of view."""
    probability: float
    """Chance of detecting the diver on this capture."""
    contrast: float
    """Apparent contrast C0 exp(-c R)."""
    range_m: float
    """Camera to shoulder-midpoint distance [m]."""


@dataclass(frozen=True, slots=True)
class PoseRecord:
    """What the simulated pose estimator did on one capture, with the truth (for logging)."""

    capture_s: float
    ready_s: float | None
    shoulders: tuple[Shoulders, ...]
    true_shoulders_px: _Box | None
    """Noise-free (u_left, v_left, u_right, v_right) [px], None if either is out of view."""
    shoulder_width_px: float
    """Noise-free apparent shoulder width [px] (0 when out of view)."""
    probability: float
    contrast: float
    range_m: float


class _Module:
    """Rate, latency, drops and the in-order delivery queue of one perception module."""

    __slots__ = ("_lag_k", "period_s", "start_s", "slot", "next_s", "last_ready_s", "queue")

    def __init__(self, params: ModuleParams, lag: LagParams) -> None:
        self._lag_k = (params.latency_s, params.latency_jitter_s, lag.latency_min_s,
                       lag.spike_probability, lag.spike_min_s, lag.spike_max_s - lag.spike_min_s,
                       params.drop_probability)  # fmt: skip
        self.period_s = 1.0 / params.rate_hz
        self.start_s = math.nan
        self.slot = 0
        self.next_s = -math.inf
        self.last_ready_s = -math.inf
        self.queue: deque[tuple[float, float, PerceptionFrame]] = deque()

    def due(self, t_s: float) -> bool:
        """Whether the module processes the image at ``t_s``; slots are start + k period."""
        if t_s < self.next_s:
            return False
        if self.start_s != self.start_s:  # the first capture sets the phase
            self.start_s = t_s
        # Skip the slots a coarse world step missed; a nanosecond of tolerance keeps
        # a world stepping at the module's own period from slipping a step.
        while self.start_s + self.slot * self.period_s <= t_s + _SLOT_TOLERANCE_S:
            self.slot += 1
        self.next_s = self.start_s + self.slot * self.period_s - _SLOT_TOLERANCE_S
        return True

    def ready_s(self, t_s: float, u: list[float], z: float) -> float | None:
        """When a frame captured at ``t_s`` arrives [s], None if dropped (u: drop, spike, size)."""
        latency_s, jitter_s, lat_min, spike_p, spike_min, spike_span, drop_p = self._lag_k
        latency = latency_s + jitter_s * z
        latency = lat_min if latency < lat_min else latency
        if u[1] < spike_p:
            latency += spike_min + spike_span * u[2]
        if u[0] < drop_p:
            return None
        ready = t_s + latency
        ready = self.last_ready_s if ready < self.last_ready_s else ready
        self.last_ready_s = ready
        return ready


class SimPerception:
    """Simulated detector and pose estimator for one camera (see the module docstring).

    Parameters
    ----------
    camera
        The camera both modules look through.
    water_profile
        Water and perception figures.
    rng
        Source of all randomness; child streams are drawn from it at :meth:`reset`.
    """

    def __init__(self, camera: Camera, water_profile: WaterProfile, rng: np.random.Generator):
        self.camera = camera
        self.profile = water_profile
        w = water_profile
        d, p = w.detector, w.pose
        k = camera.width_px / w.reference_image_width_px  # pixel figures scale with the width
        self._ln_c0, self._c = math.log(w.inherent_contrast), w.beam_attenuation_per_m
        # Hot-path constants, unpacked into locals per frame (see water.py for their meaning).
        self._det_k = (
            d.max_probability, d.size_50_px * k, d.size_scale_px * k, math.log(d.contrast_50),
            d.log_contrast_scale, d.corner_sigma_px * k, d.corner_sigma_fraction,
            d.confidence_low, d.confidence_high - d.confidence_low, d.confidence_sigma,
        )  # fmt: skip
        self._pose_k = (
            p.max_probability, p.shoulder_width_50_px * k, p.shoulder_width_scale_px * k,
            math.log(p.contrast_50), p.log_contrast_scale, p.joint_sigma_px * k,
            p.joint_sigma_fraction, p.confidence_low, p.confidence_high - p.confidence_low,
            p.confidence_sigma, p.outlier_probability, p.outlier_sigma_fraction,
            p.outlier_confidence_factor, p.swap_probability,
        )  # fmt: skip
        self._p_no_fp = math.exp(-d.false_positives_per_frame)
        self._fp_k = (d.false_positive_size_min_px * k, d.false_positive_size_max_px * k,
                      0.5 * d.confidence_low, d.false_positive_confidence_max)  # fmt: skip
        f, cx, cy = camera.focal_length_px, camera.cx_px, camera.cy_px
        self._img = (camera.width_px, camera.height_px, camera.near_m, f, cx, cy)
        kk = [[f, 0.0, cx], [0.0, f, cy], [-f, 0.0, -cx], [0.0, -f, -cy], [0.0, 0.0, 1.0]]
        self._kk_t = np.array(kk).T  # camera frame (x, y, z) -> (u z, v z, -u z, -v z, z)
        self._rng = rng
        self.reset()

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Empty the queues, restart the schedules and spawn fresh random streams."""
        if rng is not None:
            self._rng = rng
        seeds = self._rng.integers(0, 2**63 - 1, size=4).tolist()
        self._det_rng, self._fp_rng, self._pose_rng, self._lag_rng = (
            _Stream(np.random.default_rng(s)) for s in seeds
        )
        self._det = _Module(self.profile.detector, self.profile.lag)
        self._pose = _Module(self.profile.pose, self.profile.lag)
        self._next_ready_s = math.inf  # earliest delivery among the queued frames
        self._stalls: list[tuple[float, float]] = []
        self._stall_start_s = self._stall_end_s = 0.0
        self._next_stall()
        self._next_event_s = -math.inf
        # The latest records are built only when read: their fields, and the record once built.
        self._det_fields: tuple[Any, ...] | None = None  # in DetectionRecord's order
        self._pose_fields: tuple[Any, ...] | None = None  # in PoseRecord's order
        self._det_record: DetectionRecord | None = None
        self._pose_record: PoseRecord | None = None

    def _next_stall(self) -> None:
        lag = self.profile.lag
        (u_gap, u_len), _ = self._lag_rng.draw(2, 0)
        gap = -math.log(1.0 - u_gap) / lag.stall_rate_per_s if lag.stall_rate_per_s else math.inf
        self._stall_start_s = self._stall_end_s + gap
        self._stall_end_s = (
            self._stall_start_s + lag.stall_min_s + (lag.stall_max_s - lag.stall_min_s) * u_len
        )

    @property
    def last_detection(self) -> DetectionRecord | None:
        """The detector's latest result (whether or not delivered yet)."""
        if self._det_record is None and self._det_fields is not None:
            self._det_record = DetectionRecord(*self._det_fields)
        return self._det_record

    @property
    def last_pose(self) -> PoseRecord | None:
        """The pose estimator's latest result (whether or not delivered yet)."""
        if self._pose_record is None and self._pose_fields is not None:
            self._pose_record = PoseRecord(*self._pose_fields)
        return self._pose_record

    @property
    def stalls(self) -> list[tuple[float, float]]:
        """(start, end) [s] of the stalls met so far."""
        return list(self._stalls)

    @property
    def next_capture_s(self) -> float:
        """Earliest time at which :meth:`capture` will do anything [s].

        A world may skip computing the camera pose (and calling ``capture``)
        before then; calling it anyway is harmless.
        """
        return self._next_event_s

    @property
    def pending(self) -> int:
        """Frames captured but not yet delivered."""
        return len(self._det.queue) + len(self._pose.queue)

    def capture(
        self, t_s: float, cam_pos_ned: FloatArray, r_cam_to_ned: FloatArray, diver: Diver
    ) -> None:
        """Offer the camera image at ``t_s`` [s]; each module processes it when due.

        Call at every physics step with the camera pose (position [m] in NED,
        camera-to-NED rotation) and a diver already updated to ``t_s``.
        """
        if t_s < self._next_event_s:
            return
        while t_s >= self._stall_end_s:  # stalls that ended before now
            self._stalls.append((self._stall_start_s, self._stall_end_s))
            self._next_stall()
        det, pose = self._det, self._pose
        det_due = t_s >= det.next_s and det.due(t_s)
        pose_due = t_s >= pose.next_s and pose.due(t_s)
        next_s = det.next_s if det.next_s < pose.next_s else pose.next_s
        if t_s >= self._stall_start_s:  # in a stall: the slots pass unprocessed
            self._next_event_s = min(next_s, self._stall_end_s)
            return
        self._next_event_s = next_s
        if not (det_due or pose_due):
            return
        # Shoulders in the camera frame, in plain floats: they sit at +-w/2 along the
        # diver's right, whatever the posture.  p_cam = R^T (p - c).
        n, e, d, psi = diver.state()
        c0, c1, c2 = cam_pos_ned.tolist()
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r_cam_to_ned.tolist()
        dn, de, dd = n - c0, e - c1, d - c2
        mx = r00 * dn + r10 * de + r20 * dd
        my = r01 * dn + r11 * de + r21 * dd
        mz = r02 * dn + r12 * de + r22 * dd
        range_m = math.sqrt(mx * mx + my * my + mz * mz)
        ln_contrast = self._ln_c0 - self._c * range_m
        if det_due:
            # Rows (u z, v z, -u z, -v z, z) in pixels: the extent is one max over columns.
            rows = diver.silhouette_columns_at(c0, c1, c2, np.dot(r_cam_to_ned, self._kk_t))
            near = self._img[2]
            if not mz - diver.bounding_radius_m >= near and not rows[4].min() >= near:
                rows = rows[:, rows[4] >= near]  # keep the points in front of the camera
            self._detect(t_s, rows, ln_contrast, range_m)
        if pose_due:
            half = 0.5 * diver.shoulder_width_m
            sn, se = -half * math.sin(psi), half * math.cos(psi)  # right shoulder - midpoint
            ax, ay, az = r00 * sn + r10 * se, r01 * sn + r11 * se, r02 * sn + r12 * se
            self._estimate_pose(t_s, mx, my, mz, ax, ay, az, ln_contrast, range_m)

    def _detect(self, t_s: float, rows: FloatArray, ln_contrast: float, range_m: float) -> None:
        """Detector on the visible silhouette as rows (u z, v z, -u z, -v z, z) (5, S) [px, m]."""
        max_p, s50, s_scale, ln_c50, c_scale, floor, frac, c_low, c_span, c_sigma = self._det_k
        w_img, h_img = self._img[0], self._img[1]
        u, z = self._det_rng.draw(4, 6)  # detect, drop, spike, spike size | 4 corners, conf, lag
        true_box: _Box | None = None
        probability = 0.0
        boxes: list[BoundingBox] = []
        if rows.shape[1]:
            u1, v1, u0, v0 = _max_cols(rows[:4] / rows[4], 1).tolist()
            x0, x1 = (0.0 if u0 > 0.0 else -u0), (w_img if u1 > w_img else u1)
            y0, y1 = (0.0 if v0 > 0.0 else -v0), (h_img if v1 > h_img else v1)
            if x1 > x0 and y1 > y0:
                true_box = (x0, y0, x1, y1)
                bw, bh = x1 - x0, y1 - y0
                quality = _logistic2(
                    (math.sqrt(bw * bh) - s50) / s_scale, (ln_contrast - ln_c50) / c_scale
                )
                probability = max_p * quality
                if u[3] < probability:
                    sx, sy = floor + frac * bw, floor + frac * bh
                    a, b = x0 + sx * z[0], x1 + sx * z[1]
                    c, d = y0 + sy * z[2], y1 + sy * z[3]
                    a, b = (a, b) if a < b else (b, a)
                    c, d = (c, d) if c < d else (d, c)
                    conf = c_low + c_span * quality + c_sigma * z[4]
                    boxes.append(BoundingBox(
                        0.0 if a < 0.0 else a, 0.0 if c < 0.0 else c,
                        w_img if b > w_img else b, h_img if d > h_img else d,
                        0.0 if conf < 0.0 else 1.0 if conf > 1.0 else conf,
                    ))  # fmt: skip
        u_fp = self._fp_rng.uniform()
        if u_fp > self._p_no_fp:
            boxes.extend(self._false_positives(u_fp))
            boxes.sort(key=lambda box: -box.confidence)
        found = tuple(boxes)
        ready = self._det.ready_s(t_s, u, z[5])
        if ready is not None:
            self._det.queue.append((ready, t_s, PerceptionFrame(t_s, w_img, h_img, found)))
            self._next_ready_s = min(self._next_ready_s, ready)
        contrast = math.exp(ln_contrast)
        self._det_fields = (t_s, ready, found, true_box, probability, contrast, range_m)
        self._det_record = None

    def _false_positives(self, u: float) -> list[BoundingBox]:
        """A Poisson number of random boxes, k >= 1 here, by inverting the CDF at ``u``."""
        mean = self.profile.detector.false_positives_per_frame
        w_img, h_img = self.camera.width_px, self.camera.height_px
        lo, hi, c_lo, c_hi = self._fp_k
        k, term = 0, self._p_no_fp
        cdf = term
        while u > cdf and k < 20:
            k += 1
            term *= mean / k
            cdf += term
        out = []
        for _ in range(k):
            (a, b, c, d, e), _ = self._fp_rng.draw(5, 0)
            bw, bh = lo * (hi / lo) ** a, lo * (hi / lo) ** b
            x, y = c * (w_img - bw), d * (h_img - bh)
            out.append(BoundingBox(x, y, x + bw, y + bh, c_lo + (c_hi - c_lo) * e))
        return out

    def _estimate_pose(
        self, t_s: float, mx: float, my: float, mz: float, ax: float, ay: float, az: float,
        ln_contrast: float, range_m: float,
    ) -> None:  # fmt: skip
        """Shoulders at m -+ a (camera frame [m]): resolvable, then noisy, maybe swapped."""
        (max_p, w50, w_scale, ln_c50, c_scale, floor, frac, c_low, c_span, c_sigma,
         p_out, out_frac, out_conf, p_swap) = self._pose_k  # fmt: skip
        w_img, h_img, near, f, cx, cy = self._img
        u, z = self._pose_rng.draw(7, 9)  # available, outlier, side, swap, drop, spike, size
        lz, rz = mz - az, mz + az
        true_px: _Box | None = None
        width_px = probability = 0.0
        found: tuple[Shoulders, ...] = ()
        if lz >= near and rz >= near:
            ul, vl = f * (mx - ax) / lz + cx, f * (my - ay) / lz + cy
            ur, vr = f * (mx + ax) / rz + cx, f * (my + ay) / rz + cy
            in_u = 0.0 <= ul <= w_img and 0.0 <= ur <= w_img
            if in_u and 0.0 <= vl <= h_img and 0.0 <= vr <= h_img:
                true_px = (ul, vl, ur, vr)
                width_px = math.hypot(ur - ul, vr - vl)
                quality = _logistic2((width_px - w50) / w_scale, (ln_contrast - ln_c50) / c_scale)
                probability = max_p * quality
                if u[0] < probability:
                    sigma = floor + frac * width_px
                    ul, vl = ul + sigma * z[0], vl + sigma * z[1]
                    ur, vr = ur + sigma * z[2], vr + sigma * z[3]
                    base = c_low + c_span * quality
                    conf_l, conf_r = base + c_sigma * z[6], base + c_sigma * z[7]
                    if u[1] < p_out:  # one joint far off, reported less confidently
                        jump = out_frac * width_px
                        if u[2] < 0.5:
                            ul, vl, conf_l = ul + jump * z[4], vl + jump * z[5], conf_l * out_conf
                        else:
                            ur, vr, conf_r = ur + jump * z[4], vr + jump * z[5], conf_r * out_conf
                    left = Keypoint(min(max(ul, 0.0), w_img), min(max(vl, 0.0), h_img),
                                    min(max(conf_l, 0.0), 1.0))  # fmt: skip
                    right = Keypoint(min(max(ur, 0.0), w_img), min(max(vr, 0.0), h_img),
                                     min(max(conf_r, 0.0), 1.0))  # fmt: skip
                    pair = Shoulders(right, left) if u[3] < p_swap else Shoulders(left, right)
                    found = (pair,)
        ready = self._pose.ready_s(t_s, u[4:], z[8])
        if ready is not None:
            self._pose.queue.append((ready, t_s, PerceptionFrame(t_s, w_img, h_img, None, found)))
            self._next_ready_s = min(self._next_ready_s, ready)
        contrast = math.exp(ln_contrast)
        self._pose_fields = (t_s, ready, found, true_px, width_px, probability, contrast, range_m)
        self._pose_record = None

    def poll(self, t_s: float) -> list[PerceptionFrame]:
        """Frames delivered by ``t_s`` [s], timestamped with their capture time, in capture order.

        Within one module frames never overtake each other.  Across modules a
        frame with an earlier capture time can arrive after a later one of the
        other module (the two run independently).
        """
        if t_s < self._next_ready_s:
            return []
        det_q, pose_q = self._det.queue, self._pose.queue
        out: list[tuple[float, int, PerceptionFrame]] = []
        for order, q in ((0, det_q), (1, pose_q)):
            while q and q[0][0] <= t_s:
                _, capture_s, frame = q.popleft()
                out.append((capture_s, order, frame))
        det_s, pose_s = det_q[0][0] if det_q else math.inf, pose_q[0][0] if pose_q else math.inf
        self._next_ready_s = det_s if det_s < pose_s else pose_s
        if len(out) > 1:
            out.sort(key=lambda item: (item[0], item[1]))
        return [frame for _, _, frame in out]
