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

import numpy as np
from numpy.typing import NDArray

from adroc.sim.camera import Camera
from adroc.sim.diver import Diver
from adroc.sim.water import ModuleParams, WaterProfile
from adroc.types import BoundingBox, Keypoint, PerceptionFrame, Shoulders

FloatArray = NDArray[np.float64]
_max_cols = np.maximum.reduce
_SLOT_TOLERANCE_S = 1e-9


class _Stream:
    """Buffered uniform and normal draws from one Generator (cheap per scalar)."""

    __slots__ = ("_rng", "_u", "_n")

    def __init__(self, rng: np.random.Generator) -> None:
        self._rng = rng
        self._u: list[float] = []
        self._n: list[float] = []

    def uniform(self) -> float:
        if not self._u:
            self._u = self._rng.random(512).tolist()
        return self._u.pop()

    def normal(self) -> float:
        if not self._n:
            self._n = self._rng.standard_normal(512).tolist()
        return self._n.pop()

    def normals(self, k: int) -> list[float]:
        if len(self._n) < k:
            self._n = self._rng.standard_normal(512).tolist()
        out = self._n[-k:]
        del self._n[-k:]
        return out


def _clip(x: float, low: float, high: float) -> float:
    return low if x < low else high if x > high else x


@dataclass(frozen=True, slots=True)
class DetectionRecord:
    """What the simulated detector did on one capture, with the truth (for logging)."""

    capture_s: float
    """Capture time [s]; the frame's timestamp."""
    ready_s: float | None
    """When the frame is delivered [s]; None if it was dropped."""
    boxes: tuple[BoundingBox, ...]
    """What the detector reported (true detection and false positives) [px]."""
    true_box_px: tuple[float, float, float, float] | None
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
    true_shoulders_px: tuple[float, float, float, float] | None
    """Noise-free (u_left, v_left, u_right, v_right) [px], None if either is out of view."""
    shoulder_width_px: float
    """Noise-free apparent shoulder width [px] (0 when out of view)."""
    probability: float
    contrast: float
    range_m: float


class _Module:
    """Rate, latency, drops and the in-order delivery queue of one perception module."""

    __slots__ = ("params", "period_s", "start_s", "slot", "next_s", "last_ready_s", "queue")

    def __init__(self, params: ModuleParams) -> None:
        self.params = params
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
        self._px_scale = camera.width_px / water_profile.reference_image_width_px
        self._p_no_fp = math.exp(-water_profile.detector.false_positives_per_frame)
        f, cx, cy = camera.focal_length_px, camera.cx_px, camera.cy_px
        kk = [[f, 0.0, cx], [0.0, f, cy], [-f, 0.0, -cx], [0.0, -f, -cy], [0.0, 0.0, 1.0]]
        self._kk_t = np.array(kk).T  # camera frame (x, y, z) -> (u z, v z, -u z, -v z, z)
        self._rng = rng
        self.last_detection: DetectionRecord | None = None
        """The detector's latest result (whether or not delivered yet)."""
        self.last_pose: PoseRecord | None = None
        """The pose estimator's latest result (whether or not delivered yet)."""
        self.reset()

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Empty the queues, restart the schedules and spawn fresh random streams."""
        if rng is not None:
            self._rng = rng
        seeds = self._rng.integers(0, 2**63 - 1, size=4).tolist()
        self._det_rng, self._fp_rng, self._pose_rng, self._lag_rng = (
            _Stream(np.random.default_rng(s)) for s in seeds
        )
        self._det = _Module(self.profile.detector)
        self._pose = _Module(self.profile.pose)
        self._stall_start_s = self._next_stall_gap()
        self._stall_end_s = self._stall_start_s + self._stall_length()
        self._next_event_s = -math.inf
        self.last_detection = None
        self.last_pose = None
        self._stalls: list[tuple[float, float]] = []

    def _next_stall_gap(self) -> float:
        rate = self.profile.lag.stall_rate_per_s
        return math.inf if rate == 0.0 else -math.log(1.0 - self._lag_rng.uniform()) / rate

    def _stall_length(self) -> float:
        lag = self.profile.lag
        return lag.stall_min_s + (lag.stall_max_s - lag.stall_min_s) * self._lag_rng.uniform()

    @property
    def stalls(self) -> list[tuple[float, float]]:
        """(start, end) [s] of the stalls met so far."""
        return list(self._stalls)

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
            self._stall_start_s = self._stall_end_s + self._next_stall_gap()
            self._stall_end_s = self._stall_start_s + self._stall_length()
        det_due, pose_due = self._det.due(t_s), self._pose.due(t_s)
        self._next_event_s = min(self._det.next_s, self._pose.next_s)
        if t_s >= self._stall_start_s:  # in a stall: the slots pass unprocessed
            self._next_event_s = min(self._next_event_s, self._stall_end_s)
            return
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
        half = 0.5 * diver.shoulder_width_m
        sn, se = -half * math.sin(psi), half * math.cos(psi)  # right shoulder minus midpoint
        ax, ay, az = r00 * sn + r10 * se, r01 * sn + r11 * se, r02 * sn + r12 * se
        range_m = math.sqrt(mx * mx + my * my + mz * mz)
        contrast = self.profile.contrast(range_m)
        if det_due:
            all_in_front = mz - diver.bounding_radius_m >= self.camera.near_m
            # Rows (u z, v z, -u z, -v z, z) in pixels: the extent is one max over columns.
            rows = diver.silhouette_columns_in_frame(cam_pos_ned, np.dot(r_cam_to_ned, self._kk_t))
            self._detect(t_s, rows, all_in_front, contrast, range_m)
        if pose_due:
            left, right = (mx - ax, my - ay, mz - az), (mx + ax, my + ay, mz + az)
            self._estimate_pose(t_s, left + right, contrast, range_m)

    def _deliver(
        self, module: _Module, rng: _Stream, t_s: float, frame: PerceptionFrame
    ) -> float | None:
        """Draw drop and latency for a frame; queue it.  Returns its delivery time or None."""
        p, lag = module.params, self.profile.lag
        u_drop, u_spike, u_size, z = rng.uniform(), rng.uniform(), rng.uniform(), rng.normal()
        latency = max(lag.latency_min_s, p.latency_s + p.latency_jitter_s * z)
        if u_spike < lag.spike_probability:
            latency += lag.spike_min_s + (lag.spike_max_s - lag.spike_min_s) * u_size
        if u_drop < p.drop_probability:
            return None
        ready = max(t_s + latency, module.last_ready_s)
        module.last_ready_s = ready
        module.queue.append((ready, t_s, frame))
        return ready

    def _detect(
        self, t_s: float, rows: FloatArray, all_in_front: bool, contrast: float, range_m: float
    ) -> None:
        """Detector on the silhouette as rows (u z, v z, -u z, -v z, z) (5, S) [px, m]."""
        cam, p, rng = self.camera, self.profile.detector, self._det_rng
        w_img, h_img = cam.width_px, cam.height_px
        u_det = rng.uniform()
        z0, z1, z2, z3, z_conf = rng.normals(5)
        if not all_in_front:
            rows = rows[:, rows[4] >= cam.near_m]
        true_box: tuple[float, float, float, float] | None = None
        probability = 0.0
        boxes: list[BoundingBox] = []
        if rows.shape[1]:
            u1, v1, u0, v0 = _max_cols(rows[:4] / rows[4], 1).tolist()
            x0, x1 = max(0.0, -u0), min(float(w_img), u1)
            y0, y1 = max(0.0, -v0), min(float(h_img), v1)
            if x1 > x0 and y1 > y0:
                true_box = (x0, y0, x1, y1)
                bw, bh = x1 - x0, y1 - y0
                size = math.sqrt(bw * bh) / self._px_scale
                quality = p.quality(size, contrast)
                probability = p.max_probability * quality
                if u_det < probability:
                    floor = p.corner_sigma_px * self._px_scale
                    sx, sy = (
                        floor + p.corner_sigma_fraction * bw,
                        floor + p.corner_sigma_fraction * bh,
                    )
                    a, b = _clip(x0 + sx * z0, 0.0, w_img), _clip(x1 + sx * z1, 0.0, w_img)
                    c, d = _clip(y0 + sy * z2, 0.0, h_img), _clip(y1 + sy * z3, 0.0, h_img)
                    conf = p.confidence_low + (p.confidence_high - p.confidence_low) * quality
                    conf = _clip(conf + p.confidence_sigma * z_conf, 0.0, 1.0)
                    boxes.append(BoundingBox(min(a, b), min(c, d), max(a, b), max(c, d), conf))
        if self._fp_rng.uniform() > self._p_no_fp:
            boxes.extend(self._false_positives())
            boxes.sort(key=lambda box: -box.confidence)
        frame = PerceptionFrame(t_s, w_img, h_img, boxes=tuple(boxes))
        ready = self._deliver(self._det, rng, t_s, frame)
        self.last_detection = DetectionRecord(
            t_s, ready, frame.boxes or (), true_box, probability, contrast, range_m
        )

    def _false_positives(self) -> list[BoundingBox]:
        """At least one random box: a Poisson count given that it is not zero (by inversion)."""
        rng, p = self._fp_rng, self.profile.detector
        w_img, h_img = self.camera.width_px, self.camera.height_px
        mean = p.false_positives_per_frame
        u = self._p_no_fp + (1.0 - self._p_no_fp) * rng.uniform()
        k, term = 0, self._p_no_fp
        cdf = term
        while u > cdf and k < 20:
            k += 1
            term *= mean / k
            cdf += term
        out = []
        lo, hi = (
            p.false_positive_size_min_px * self._px_scale,
            p.false_positive_size_max_px * self._px_scale,
        )
        for _ in range(k):
            bw = lo * (hi / lo) ** rng.uniform()
            bh = lo * (hi / lo) ** rng.uniform()
            x, y = rng.uniform() * (w_img - bw), rng.uniform() * (h_img - bh)
            c_low = 0.5 * p.confidence_low
            conf = c_low + (p.false_positive_confidence_max - c_low) * rng.uniform()
            out.append(BoundingBox(x, y, x + bw, y + bh, conf))
        return out

    def _estimate_pose(
        self, t_s: float, shoulders_cam: tuple[float, ...], contrast: float, range_m: float
    ) -> None:
        cam, p, rng = self.camera, self.profile.pose, self._pose_rng
        w_img, h_img = cam.width_px, cam.height_px
        u_av, u_out, u_side, u_swap = rng.uniform(), rng.uniform(), rng.uniform(), rng.uniform()
        z = rng.normals(8)  # 4 joint noise, 2 outlier, 2 confidence
        lx, ly, lz, rx, ry, rz = shoulders_cam
        true_px: tuple[float, float, float, float] | None = None
        width_px = probability = quality = 0.0
        found: tuple[Shoulders, ...] = ()
        if lz >= cam.near_m and rz >= cam.near_m:
            f, cx, cy = cam.focal_length_px, 0.5 * w_img, 0.5 * h_img
            ul, vl, ur, vr = f * lx / lz + cx, f * ly / lz + cy, f * rx / rz + cx, f * ry / rz + cy
            if (
                0.0 <= min(ul, ur)
                and max(ul, ur) <= w_img
                and 0.0 <= min(vl, vr)
                and max(vl, vr) <= h_img
            ):
                true_px = (ul, vl, ur, vr)
                width_px = math.hypot(ur - ul, vr - vl)
                quality = p.quality(width_px / self._px_scale, contrast)
                probability = p.max_probability * quality
        if true_px is not None and u_av < probability:
            ul, vl, ur, vr = true_px
            sigma = p.joint_sigma_px * self._px_scale + p.joint_sigma_fraction * width_px
            ul, vl, ur, vr = (
                ul + sigma * z[0],
                vl + sigma * z[1],
                ur + sigma * z[2],
                vr + sigma * z[3],
            )
            base = p.confidence_low + (p.confidence_high - p.confidence_low) * quality
            conf_l = _clip(base + p.confidence_sigma * z[6], 0.0, 1.0)
            conf_r = _clip(base + p.confidence_sigma * z[7], 0.0, 1.0)
            if u_out < p.outlier_probability:
                jump = p.outlier_sigma_fraction * width_px
                if u_side < 0.5:
                    ul, vl, conf_l = (
                        ul + jump * z[4],
                        vl + jump * z[5],
                        conf_l * p.outlier_confidence_factor,
                    )
                else:
                    ur, vr, conf_r = (
                        ur + jump * z[4],
                        vr + jump * z[5],
                        conf_r * p.outlier_confidence_factor,
                    )
            left = Keypoint(_clip(ul, 0.0, w_img), _clip(vl, 0.0, h_img), conf_l)
            right = Keypoint(_clip(ur, 0.0, w_img), _clip(vr, 0.0, h_img), conf_r)
            found = (
                (Shoulders(right, left),)
                if u_swap < p.swap_probability
                else (Shoulders(left, right),)
            )
        frame = PerceptionFrame(t_s, w_img, h_img, shoulders=found)
        ready = self._deliver(self._pose, rng, t_s, frame)
        self.last_pose = PoseRecord(
            t_s, ready, found, true_px, width_px, probability, contrast, range_m
        )

    def poll(self, t_s: float) -> list[PerceptionFrame]:
        """Frames delivered by ``t_s`` [s], timestamped with their capture time, in capture order.

        Within one module frames never overtake each other.  Across modules a
        frame with an earlier capture time can arrive after a later one of the
        other module (the two run independently).
        """
        det_q, pose_q = self._det.queue, self._pose.queue
        if not ((det_q and det_q[0][0] <= t_s) or (pose_q and pose_q[0][0] <= t_s)):
            return []
        out: list[tuple[float, int, PerceptionFrame]] = []
        for order, q in ((0, det_q), (1, pose_q)):
            while q and q[0][0] <= t_s:
                _, capture_s, frame = q.popleft()
                out.append((capture_s, order, frame))
        out.sort(key=lambda item: (item[0], item[1]))
        return [frame for _, _, frame in out]
