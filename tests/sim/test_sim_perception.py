"""Simulated perception: geometry of boxes and shoulders, availability, noise, timing, determinism.

Rates are measured over many seeded samples and compared with binomial margins.
The detector and pose draw from their own streams a fixed count per frame, so
two runs under one seed that differ only in distance or water share their
random numbers (the comparisons are paired, hence tight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pytest

from adroc.sim.camera import Camera, camera_to_ned
from adroc.sim.diver.model import Diver
from adroc.sim.perception.model import SimPerception
from adroc.sim.perception.profile import (
    DetectorParams,
    LagParams,
    PerceptionProfile,
    PoseParams,
    load_perception_profile,
)
from adroc.sim.perception.records import DetectionRecord, PoseRecord
from adroc.sim.water import load_water_profile
from adroc.types import PerceptionFrame

CAM = Camera.from_hfov()
PORT_CAM = Camera.behind_flat_port()  # the world's default camera, the profiles' reference
LOOK_NORTH = camera_to_ned(np.eye(3))
ORIGIN = np.zeros(3)


@dataclass(frozen=True)
class Pool:
    """A water profile and the perception profile it names: what a scenario's pool chooses."""

    water: Pool
    profile: PerceptionProfile

    @property
    def detector(self) -> DetectorParams:
        return self.profile.detector

    @property
    def pose(self) -> PoseParams:
        return self.profile.pose

    @property
    def lag(self) -> LagParams:
        return self.profile.lag

    def contrast(self, range_m: float) -> float:
        return self.water.contrast(range_m)


def pool(name: str) -> Pool:
    water = load_water_profile(name)
    return Pool(water, load_perception_profile(water.perception))


def perception(camera: Camera, water: Pool, rng: np.random.Generator) -> SimPerception:
    return SimPerception(camera, water.water, water.profile, rng)


CLEAR, CLOUDY = pool("clear"), pool("cloudy")


Changes = dict[str, Any] | None


def quiet(
    water: Pool, *, detector: Changes = None, pose: Changes = None, lag: Changes = None
) -> Pool:
    """The profile without drops, false positives, spikes and stalls (plus any changes)."""
    det = replace(water.detector, drop_probability=0.0, false_positives_per_frame=0.0)
    pos = replace(water.pose, drop_probability=0.0)
    lags = replace(water.lag, spike_probability=0.0, stall_rate_per_s=0.0)
    return replace(water, profile=replace(
        water.profile,
        detector=replace(det, **(detector or {})),
        pose=replace(pos, **(pose or {})),
        lag=replace(lags, **(lag or {})),
    ))


def facing(
    distance_m: float, turn_rad: float = 0.0, bearing_rad: float = 0.0, **kw: object
) -> Diver:
    """A still diver ``distance_m`` ahead of a north-looking camera at the origin, facing it."""
    pos = (distance_m * math.cos(bearing_rad), distance_m * math.sin(bearing_rad), 0.0)
    return Diver(pos, math.pi + bearing_rad + turn_rad, drift=None, **kw)  # type: ignore[arg-type]


def detections(water: Pool, diver: Diver, n: int, seed: int = 1,
               camera: Camera = CAM) -> list[DetectionRecord]:
    sp = perception(camera, water, np.random.default_rng(seed))
    out = []
    for k in range(n):
        t = k / water.detector.rate_hz
        sp.capture(t, ORIGIN, LOOK_NORTH, diver)
        rec = sp.last_detection
        assert rec is not None and rec.capture_s == t
        out.append(rec)
    return out


def poses(water: Pool, diver: Diver, n: int, seed: int = 1,
          camera: Camera = CAM) -> list[PoseRecord]:
    sp = perception(camera, water, np.random.default_rng(seed))
    out = []
    for k in range(n):
        t = k / water.pose.rate_hz
        sp.capture(t, ORIGIN, LOOK_NORTH, diver)
        rec = sp.last_pose
        assert rec is not None and rec.capture_s == t
        out.append(rec)
    return out


def hit_rate(records: list[DetectionRecord] | list[PoseRecord]) -> float:
    found = [
        bool(r.boxes) if isinstance(r, DetectionRecord) else bool(r.shoulders) for r in records
    ]
    return sum(found) / len(found)


def margin(p: float, n: int, k: float = 4.0) -> float:
    """k binomial standard errors (at least one count)."""
    return max(k * math.sqrt(max(p * (1.0 - p), 0.25 / n) / n), 1.0 / n)


def run(water: Pool, diver: Diver, duration_s: float, dt_s: float, seed: int = 3
        ) -> tuple[SimPerception, list[tuple[float, PerceptionFrame]]]:
    """Step a world at ``dt_s``; return the perception and (arrival time, frame) pairs."""
    sp = perception(CAM, water, np.random.default_rng(seed))
    diver.reset(np.random.default_rng(seed + 1))
    got = []
    for k in range(round(duration_s / dt_s)):
        t = k * dt_s
        diver.update(t)
        sp.capture(t, ORIGIN, LOOK_NORTH, diver)
        got += [(t, f) for f in sp.poll(t)]
    return sp, got


# Geometry ---------------------------------------------------------------------------------------


def test_the_box_is_the_projected_silhouette_clipped_to_the_image() -> None:
    diver = facing(6.0)  # whole diver in view
    rec = detections(quiet(CLEAR), diver, 1)[0]
    uv, _ = CAM.project(diver.silhouette_ned(), ORIGIN, LOOK_NORTH)
    expected = (uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max())
    assert rec.true_box_px == pytest.approx(expected)
    near = detections(quiet(CLEAR), facing(1.2), 1)[0].true_box_px
    assert near is not None and near[3] == 480.0  # the fins are below the view


def test_open_arms_widen_the_box_and_a_side_on_diver_narrows_it() -> None:
    def width(diver: Diver) -> float:
        box = detections(quiet(CLEAR), diver, 1)[0].true_box_px
        assert box is not None
        return box[2] - box[0]

    base = width(facing(5.0))
    assert width(facing(5.0, posture="arms_open")) > 2.5 * base
    assert width(facing(5.0, turn_rad=math.pi / 2)) < 0.7 * base


def test_scuba_gear_widens_the_box_but_not_the_shoulders() -> None:
    plain, gear = facing(4.0), facing(4.0, scuba=True)
    box_plain, box_gear = (detections(quiet(CLEAR), d, 1)[0].true_box_px for d in (plain, gear))
    assert box_plain is not None and box_gear is not None
    assert box_gear[2] - box_gear[0] > box_plain[2] - box_plain[0] + 5.0
    w_plain, w_gear = (poses(quiet(CLEAR), d, 1)[0].shoulder_width_px for d in (plain, gear))
    assert w_gear == pytest.approx(w_plain)


def test_turning_shrinks_the_apparent_shoulder_width_by_the_cosine() -> None:
    w0 = poses(quiet(CLEAR), facing(3.0), 1)[0].shoulder_width_px
    assert w0 == pytest.approx(CAM.focal_length_px * 0.40 / 3.0, rel=1e-3)
    for deg in (30.0, 60.0, 80.0):
        w = poses(quiet(CLEAR), facing(3.0, turn_rad=math.radians(deg)), 1)[0].shoulder_width_px
        assert w / w0 == pytest.approx(math.cos(math.radians(deg)), rel=0.01)


def test_a_diver_behind_or_beside_the_camera_is_not_seen() -> None:
    for diver in (facing(-4.0), facing(4.0, bearing_rad=math.radians(70.0))):
        rec = detections(quiet(CLEAR), diver, 1)[0]
        assert rec.boxes == () and rec.true_box_px is None and rec.probability == 0.0
        pose = poses(quiet(CLEAR), diver, 1)[0]
        assert pose.shoulders == () and pose.true_shoulders_px is None


def test_a_diver_at_the_image_edge_gives_the_box_of_its_visible_part() -> None:
    diver = facing(4.0, bearing_rad=math.radians(40.0))  # shoulder midpoint on the right edge
    box = detections(quiet(CLEAR), diver, 1)[0].true_box_px
    uv, _ = CAM.project(diver.silhouette_ned(), ORIGIN, LOOK_NORTH)
    assert box is not None and box[2] == 640.0 and uv[:, 0].max() > 660.0
    assert box[0] == pytest.approx(uv[:, 0].min())
    assert poses(quiet(CLEAR), diver, 1)[0].shoulders == ()  # the right shoulder is outside


# Availability -----------------------------------------------------------------------------------

DISTANCES_M = (2.0, 5.0, 9.0, 13.0, 17.0, 21.0, 26.0)


@pytest.mark.parametrize("water", [CLEAR, CLOUDY], ids=["clear", "cloudy"])
def test_detection_rate_falls_monotonically_with_distance(water: Pool) -> None:
    n = 400
    rates = [hit_rate(detections(quiet(water), facing(d), n)) for d in DISTANCES_M]
    for near, far in zip(rates, rates[1:], strict=False):
        assert far <= near + margin(near, n)
    assert rates[0] >= 0.9 and rates[-1] <= 0.3 and rates[0] - rates[-1] > 0.6


def test_measured_detection_rate_matches_the_modelled_probability() -> None:
    n = 1500
    for d in (9.0, 18.0, 22.0):
        recs = detections(quiet(CLEAR), facing(d), n, seed=11)
        p = recs[0].probability
        assert hit_rate(recs) == pytest.approx(p, abs=margin(p, n))


def test_the_modelled_probabilities_are_the_profile_curves() -> None:
    for water in (CLEAR, CLOUDY):
        for d in (3.0, 7.0, 15.0):
            rec = detections(quiet(water), facing(d, turn_rad=0.4), 1)[0]
            assert rec.true_box_px is not None
            x0, y0, x1, y1 = rec.true_box_px
            assert rec.contrast == pytest.approx(water.contrast(d))
            q = water.detector.quality(math.sqrt((x1 - x0) * (y1 - y0)), rec.contrast)
            assert rec.probability == pytest.approx(water.detector.max_probability * q)
            pose = poses(quiet(water), facing(d, turn_rad=0.4), 1)[0]
            q = water.pose.quality(pose.shoulder_width_px, pose.contrast)
            assert pose.probability == pytest.approx(water.pose.max_probability * q)


def test_turbid_water_detects_less_at_the_same_distance() -> None:
    n = 400
    for d in DISTANCES_M:
        clear = hit_rate(detections(quiet(CLEAR), facing(d), n))
        cloudy = hit_rate(detections(quiet(CLOUDY), facing(d), n))
        assert cloudy <= clear + margin(clear, n)
    at_9 = [hit_rate(detections(quiet(w), facing(9.0), n)) for w in (CLEAR, CLOUDY)]
    assert at_9[0] >= 0.9 and at_9[1] <= 0.6


def test_pose_is_available_within_about_5_m_for_040_m_shoulders_in_clear_water() -> None:
    n = 1000
    rate = {d: hit_rate(poses(quiet(CLEAR), facing(d), n, camera=PORT_CAM))
            for d in (3.0, 4.0, 5.0, 6.0, 7.0)}
    assert rate[3.0] >= 0.9 and rate[4.0] >= 0.9
    assert 0.3 <= rate[5.0] <= 0.7
    assert rate[6.0] <= 0.1 and rate[7.0] <= 0.02


def test_narrow_shoulders_and_cloudy_water_lose_pose_sooner() -> None:
    n = 600
    wide = hit_rate(poses(quiet(CLEAR), facing(4.5), n, camera=PORT_CAM))
    narrow = hit_rate(poses(quiet(CLEAR), facing(4.5, shoulder_width_m=0.33), n, camera=PORT_CAM))
    cloudy = hit_rate(poses(quiet(CLOUDY), facing(4.5), n, camera=PORT_CAM))
    assert narrow < wide - 0.3 and cloudy < wide - 0.2


def test_pixel_thresholds_scale_with_the_image_width() -> None:
    big = Camera.behind_flat_port(80.0, 1280, 960)
    n = 600
    assert hit_rate(poses(quiet(CLEAR), facing(4.0), n, camera=big)) >= 0.9
    assert hit_rate(poses(quiet(CLEAR), facing(6.0), n, camera=big)) <= 0.1


def test_confidence_rises_with_apparent_size_and_contrast() -> None:
    def mean_conf(water: Pool, d: float) -> float:
        confs = [r.boxes[0].confidence for r in detections(quiet(water), facing(d), 300) if r.boxes]
        return sum(confs) / len(confs)

    assert mean_conf(CLEAR, 3.0) > mean_conf(CLEAR, 16.0) + 0.05
    assert mean_conf(CLEAR, 8.0) > mean_conf(CLOUDY, 8.0) + 0.05


# Noise ------------------------------------------------------------------------------------------


def test_corner_noise_matches_its_configured_sigma() -> None:
    water = quiet(CLEAR)
    recs = [r for r in detections(water, facing(4.0), 3000, seed=5) if r.boxes]
    truth = recs[0].true_box_px
    assert truth is not None
    det = water.detector
    sx = det.corner_sigma_px + det.corner_sigma_fraction * (truth[2] - truth[0])
    sy = det.corner_sigma_px + det.corner_sigma_fraction * (truth[3] - truth[1])
    boxes = np.array([[b.x_min, b.y_min, b.x_max, b.y_max] for r in recs for b in r.boxes])
    err = boxes - np.array(truth)
    sigma = np.array([sx, sy, sx, sy])
    tol = 4.0 / math.sqrt(2.0 * len(boxes))  # relative standard error of a standard deviation
    assert err.std(axis=0) / sigma == pytest.approx(np.ones(4), abs=tol)
    assert (np.abs(err.mean(axis=0)) < 4.0 * sigma / math.sqrt(len(boxes))).all()


def test_joint_noise_matches_its_configured_sigma() -> None:
    water = quiet(CLEAR, pose={"outlier_probability": 0.0, "swap_probability": 0.0})
    recs = [r for r in poses(water, facing(2.5), 3000, seed=6) if r.shoulders]
    truth = recs[0].true_shoulders_px
    assert truth is not None
    sigma = water.pose.joint_sigma_px + water.pose.joint_sigma_fraction * recs[0].shoulder_width_px
    joints = np.array([[s.left.x_px, s.left.y_px, s.right.x_px, s.right.y_px]
                       for r in recs for s in r.shoulders])
    err = joints - np.array(truth)
    tol = 4.0 / math.sqrt(2.0 * len(joints))
    assert err.std(axis=0) / sigma == pytest.approx(np.ones(4), abs=tol)


def test_outliers_and_left_right_swaps_occur_at_their_configured_rates() -> None:
    water = quiet(CLEAR, pose={"outlier_probability": 0.2, "swap_probability": 0.3})
    recs = [r for r in poses(water, facing(2.5), 2000, seed=7) if r.shoulders]
    n = len(recs)
    # Facing the camera, the diver's own left shoulder is on the image's right.
    swapped = [r.shoulders[0].left.x_px < r.shoulders[0].right.x_px for r in recs]
    assert sum(swapped) / n == pytest.approx(0.3, abs=margin(0.3, n))
    sigma = water.pose.joint_sigma_px + water.pose.joint_sigma_fraction * recs[0].shoulder_width_px
    far = 0
    for r, swap in zip(recs, swapped, strict=True):
        s, t = r.shoulders[0], r.true_shoulders_px
        assert t is not None
        left, right = (s.right, s.left) if swap else (s.left, s.right)
        err = max(math.hypot(left.x_px - t[0], left.y_px - t[1]),
                  math.hypot(right.x_px - t[2], right.y_px - t[3]))
        far += err > 6.0 * sigma
        assert 0.0 <= left.confidence <= 1.0 and 0.0 <= right.confidence <= 1.0
    # An outlier's offset has sigma = half a shoulder width per axis: most exceed 6 joint sigmas.
    assert 0.8 * 0.2 - margin(0.2, n) <= far / n <= 0.2 + margin(0.2, n)


def test_false_positives_arrive_at_their_rate_with_low_confidence() -> None:
    water = quiet(CLEAR, detector={"false_positives_per_frame": 0.3})
    recs = detections(water, facing(-5.0), 3000, seed=8)  # the diver is behind the camera
    counts = [len(r.boxes) for r in recs]
    assert sum(counts) / len(counts) == pytest.approx(0.3, abs=4.0 * math.sqrt(0.3 / len(counts)))
    for box in (b for r in recs for b in r.boxes):
        assert box.confidence <= water.detector.false_positive_confidence_max
        assert 0.0 <= box.x_min < box.x_max <= 640.0 and 0.0 <= box.y_min < box.y_max <= 480.0


# Timing -----------------------------------------------------------------------------------------


def test_modules_fire_at_their_configured_rates() -> None:
    sp, got = run(quiet(CLEAR), facing(3.0), 30.0, 0.01)
    det = [f.timestamp_s for _, f in got if f.boxes is not None]
    pose = [f.timestamp_s for _, f in got if f.shoulders is not None]
    assert len(det) == pytest.approx(15 * 30, abs=2) and len(pose) == pytest.approx(10 * 30, abs=2)
    assert np.diff(det).mean() == pytest.approx(1.0 / 15.0, rel=0.01)
    assert set(np.round(np.diff(det), 6)) <= {0.06, 0.07}  # slots fall on the 10 ms world steps
    assert np.diff(pose) == pytest.approx(0.1)


def test_frames_arrive_after_their_latency_and_in_capture_order() -> None:
    water = quiet(CLEAR)
    dt = 0.001
    _, got = run(water, facing(3.0), 20.0, dt)
    for module, check in ((water.detector, "boxes"), (water.pose, "shoulders")):
        mine = [(arrival, f.timestamp_s) for arrival, f in got if getattr(f, check) is not None]
        delay = np.array([a - c for a, c in mine])
        assert delay.min() >= water.lag.latency_min_s
        assert delay.mean() == pytest.approx(module.latency_s + dt / 2, abs=0.002)
        assert delay.std() == pytest.approx(math.hypot(module.latency_jitter_s, dt / math.sqrt(12)),
                                            rel=0.15)
        assert [c for _, c in mine] == sorted(c for _, c in mine)


def test_each_poll_returns_frames_in_capture_order_with_their_capture_time() -> None:
    sp = perception(CAM, CLEAR, np.random.default_rng(0))
    diver = facing(3.0)
    sp.capture(0.0, ORIGIN, LOOK_NORTH, diver)
    assert sp.poll(0.0) == [] and sp.pending == 2
    frames = sp.poll(5.0)
    assert [f.timestamp_s for f in frames] == [0.0, 0.0] and sp.pending == 0
    assert frames[0].boxes is not None and frames[0].shoulders is None
    assert frames[1].shoulders is not None and frames[1].boxes is None
    assert (frames[0].image_width_px, frames[0].image_height_px) == (640, 480)
    assert sp.last_detection is not None and sp.last_detection.capture_s == 0.0


def test_latency_spikes_delay_frames_and_hold_up_those_behind() -> None:
    water = quiet(CLEAR, lag={"spike_probability": 0.1})
    _, got = run(water, facing(3.0), 40.0, 0.005)
    det = [(a, f.timestamp_s) for a, f in got if f.boxes is not None]
    late = [a - c > water.detector.latency_s + 0.1 for a, c in det]
    assert sum(late) / len(late) >= 0.1 - margin(0.1, len(late))  # spiked, or queued behind one
    assert [c for _, c in det] == sorted(c for _, c in det)


def test_dropped_frames_are_never_delivered() -> None:
    water = quiet(CLEAR, detector={"drop_probability": 0.3})
    _, got = run(water, facing(3.0), 40.0, 0.01)
    n = sum(1 for _, f in got if f.boxes is not None)
    assert n / 600 == pytest.approx(0.7, abs=margin(0.7, 600))


def test_nothing_is_captured_during_a_stall() -> None:
    water = quiet(CLEAR, lag={"stall_rate_per_s": 0.5})
    sp, got = run(water, facing(3.0), 40.0, 0.01)
    stalls = sp.stalls
    assert len(stalls) >= 8
    stamps = np.array([f.timestamp_s for _, f in got])
    for start, end in stalls:
        assert 0.2 <= end - start <= 0.6
        assert not ((stamps >= start) & (stamps < end)).any()


# Determinism ------------------------------------------------------------------------------------


def test_the_same_seed_gives_the_same_frames_and_another_seed_differs() -> None:
    def frames(seed: int) -> list[tuple[float, PerceptionFrame]]:
        diver = Diver((6.0, 0.5, 0.3), math.pi, posture="finning")  # drifting
        return run(CLOUDY, diver, 20.0, 0.01, seed=seed)[1]

    first = frames(7)
    assert first == frames(7)
    assert first != frames(8)
