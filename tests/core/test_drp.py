from __future__ import annotations

import math

import pytest
from conftest import H, W, box, frame, shoulders

from adroc.config import DRPConfig
from adroc.core.calibration import apparent_width_px, focal_length_px
from adroc.core.drp import DRPEstimator, pseudo_distance
from adroc.types import DRPSource, Keypoint, Shoulders


def test_pseudo_distance_matches_eq1_by_hand():
    # 128 px shoulders in a 640 px image with ratio 0.2: 128 / (640 * 0.2) = 1.0
    assert pseudo_distance(128, 640, 0.2) == pytest.approx(1.0)
    assert pseudo_distance(64, 640, 0.2) == pytest.approx(0.5)
    assert pseudo_distance(96, 640, 0.3) == pytest.approx(0.5)
    assert pseudo_distance(384, 640, 0.3) == pytest.approx(2.0)


def test_pseudo_distance_rejects_nonpositive_image_width_and_ratio():
    with pytest.raises(ValueError, match="image_width_px"):
        pseudo_distance(10, 0, 0.2)
    with pytest.raises(ValueError, match="target_ratio"):
        pseudo_distance(10, 640, -0.2)


@pytest.mark.parametrize("distance_m", [0.5, 0.8, 1.0, 1.5, 2.0, 3.0, 6.0, 9.0, 15.0])
def test_pd_table_holds_through_a_pinhole_camera(distance_m):
    # Table I: PD < 1 farther than ideal, = 1 at the ideal distance, > 1 closer.
    f_px = focal_length_px(math.radians(80.0), W)
    shoulder_m, ratio = 0.40, 0.2
    ideal_m = f_px * shoulder_m / (ratio * W)
    width_px = f_px * shoulder_m / distance_m
    pd = pseudo_distance(width_px, W, ratio)
    assert pd == pytest.approx(ideal_m / distance_m)
    if distance_m > ideal_m:
        assert 0 < pd < 1
    elif distance_m < ideal_m:
        assert pd > 1
    assert pseudo_distance(f_px * shoulder_m / ideal_m, W, ratio) == pytest.approx(1.0)


def test_pd_through_the_calibration_pinhole_is_one_at_the_ideal_distance():
    w = apparent_width_px(400, 1500, sensor_width_mm=6.17, focal_length_mm=4.0, image_width_px=1920)
    assert pseudo_distance(w, 1920, 0.1728795) == pytest.approx(1.0, rel=1e-6)


def test_box_only_gives_centroid_and_box_pd():
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, boxes=[box(100, 100, 292, 300)]))
    d = est.estimate(0.05)
    assert d is not None
    assert (d.target_x_px, d.target_y_px) == (196.0, 200.0)
    assert d.pseudo_distance == pytest.approx(192 / (640 * 0.3))
    assert d.target_source is DRPSource.BOX and d.pd_source is DRPSource.BOX


def test_pose_only_gives_shoulder_midpoint_and_pose_pd():
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, poses=[shoulders(300, 200, 364, 200)]))
    d = est.estimate(0.0)
    assert d is not None
    assert (d.target_x_px, d.target_y_px) == (332.0, 200.0)
    assert d.pseudo_distance == pytest.approx(64 / (640 * 0.2))
    assert d.pd_source is DRPSource.POSE


def test_both_sources_average_the_target_point_and_prefer_pose_for_pd():
    est = DRPEstimator(DRPConfig(target_point="mean"))
    est.observe(frame(0.0, boxes=[box(100, 100, 300, 300)], poses=[shoulders(300, 200, 364, 200)]))
    d = est.estimate(0.0)
    assert d is not None
    assert d.target_x_px == pytest.approx(0.5 * (200 + 332))
    assert d.target_y_px == pytest.approx(0.5 * (200 + 200))
    assert d.target_source is DRPSource.BOTH
    assert d.pd_source is DRPSource.POSE
    assert d.pseudo_distance == pytest.approx(0.5)


def test_released_code_mode_uses_the_pose_alone_when_present():
    est = DRPEstimator(DRPConfig(target_point="pose_only"))
    est.observe(frame(0.0, boxes=[box(100, 100, 300, 300)], poses=[shoulders(300, 200, 364, 200)]))
    d = est.estimate(0.0)
    assert d is not None
    assert (d.target_x_px, d.target_source) == (332.0, DRPSource.POSE)


def test_detector_and_pose_arriving_in_separate_frames_are_combined():
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.00, boxes=[box(100, 100, 300, 300)]))
    est.observe(frame(0.03, poses=[shoulders(300, 200, 364, 200)]))
    d = est.estimate(0.05)
    assert d is not None and d.target_source is DRPSource.BOTH
    assert d.observed_at_s == 0.03


def test_only_the_most_confident_diver_box_is_used():
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, boxes=[box(0, 0, 50, 50, 0.5), box(100, 100, 200, 200, 0.8),
                                  box(400, 0, 600, 400, 0.99, "fish")]))
    d = est.estimate(0.0)
    assert d is not None and d.target_x_px == 150.0


def test_label_matching_modes():
    b = [box(100, 100, 200, 200, 0.8, "scuba_diver")]
    assert DRPEstimator(DRPConfig(label_match="contains")).observe(frame(0, boxes=b))
    e1 = DRPEstimator(DRPConfig(label_match="contains"))
    e1.observe(frame(0, boxes=b))
    assert e1.estimate(0) is not None
    e2 = DRPEstimator(DRPConfig(label_match="exact"))
    e2.observe(frame(0, boxes=b))
    assert e2.estimate(0) is None
    e3 = DRPEstimator(DRPConfig(label_match="any"))
    e3.observe(frame(0, boxes=[box(100, 100, 200, 200, 0.8, "person")]))
    assert e3.estimate(0) is not None


def test_inputs_older_than_the_observation_timeout_are_ignored():
    est = DRPEstimator(DRPConfig(observation_timeout_s=1.0))
    est.observe(frame(0.0, boxes=[box(100, 100, 200, 200)]))
    assert est.estimate(1.0) is not None
    assert est.estimate(1.01) is None


def test_a_detector_frame_with_no_diver_clears_the_previous_box():
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, boxes=[box(100, 100, 200, 200)]))
    est.observe(frame(0.1, boxes=[]))
    assert est.estimate(0.1) is None


@pytest.mark.parametrize(
    "pose",
    [
        shoulders(float("nan"), 200, 364, 200),
        shoulders(0, 0, 364, 200),
        shoulders(300, 200, 364, 200, conf=0.01),
        shoulders(300, 200, 300, 200),
        shoulders(-50, 200, 364, 200),
        Shoulders(Keypoint(300, 200, float("inf")), Keypoint(364, 200, 0.9)),
    ],
    ids=["nan", "zero-zero", "low-confidence", "coincident", "outside", "inf-confidence"],
)
def test_unusable_shoulders_are_treated_as_missing_and_the_box_is_used(pose):
    est = DRPEstimator(DRPConfig(min_shoulder_confidence=0.1))
    est.observe(frame(0.0, boxes=[box(100, 100, 292, 300)], poses=[pose]))
    d = est.estimate(0.0)
    assert d is not None and d.pd_source is DRPSource.BOX


def test_a_shoulder_at_x_zero_is_not_missing_when_y_is_not_zero():
    # The released code treated coordinate 0 as missing; only (0, 0) is the marker.
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, poses=[shoulders(0, 200, 64, 200)]))
    d = est.estimate(0.0)
    assert d is not None and d.pd_source is DRPSource.POSE


@pytest.mark.parametrize(
    ("bad", "reason"),
    [
        (box(200, 100, 100, 200), "box_inverted_or_empty"),
        (box(100, 100, 100, 200), "box_inverted_or_empty"),
        (box(700, 100, 800, 200), "box_outside_image"),
        (box(-300, -300, -10, -10), "box_outside_image"),
        (box(float("nan"), 100, 200, 200), "box_not_finite"),
        (box(100, 100, float("inf"), 200), "box_not_finite"),
        (box(100, 100, 200, 200, conf=1.5), "box_confidence_out_of_range"),
    ],
)
def test_invalid_boxes_are_rejected_and_counted(bad, reason):
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, boxes=[bad]))
    assert est.estimate(0.0) is None
    assert est.rejections.counts == {reason: 1}


def test_a_box_partly_outside_the_image_is_clipped():
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, boxes=[box(-100, 100, 100, 200)]))
    d = est.estimate(0.0)
    assert d is not None
    assert d.target_x_px == 50.0
    assert d.pseudo_distance == pytest.approx(100 / (W * 0.3))


def test_out_of_order_and_non_finite_frames_are_rejected_and_counted():
    est = DRPEstimator(DRPConfig())
    assert est.observe(frame(1.0, boxes=[box(100, 100, 200, 200)]))
    est.estimate(1.0)  # the frame at 1.0 is applied: older ones are now out of order
    assert not est.observe(frame(0.5, boxes=[box(300, 100, 400, 200)]))
    assert not est.observe(frame(float("nan"), boxes=[box(300, 100, 400, 200)]))
    assert not est.observe(frame(2.0, boxes=[box(300, 100, 400, 200)], w=0))
    assert est.rejections.counts == {
        "frame_out_of_order": 1,
        "frame_timestamp_not_finite": 1,
        "frame_image_size_invalid": 1,
    }
    d = est.estimate(1.0)
    assert d is not None and d.target_x_px == 150.0


def test_frames_not_yet_due_wait_in_timestamp_order():
    est = DRPEstimator(DRPConfig())
    assert est.observe(frame(1.0, boxes=[box(100, 100, 200, 200)]))
    assert est.observe(frame(0.5, boxes=[box(300, 100, 400, 200)]))  # late, but nothing applied
    assert est.estimate(0.7).target_x_px == 350.0
    assert est.estimate(1.0).target_x_px == 150.0


@pytest.mark.parametrize(
    ("w", "h", "ok"),
    [
        (640, 480, True),
        (640.0, 480.0, True),
        (1, 999_999, True),
        (0, 480, False),
        (640, 10**6, False),
        pytest.param(10**400, 480, False, id="int-too-large-for-a-float"),  # no OverflowError
        (True, 480, False),
        (float("nan"), 480, False),
        ("640", 480, False),
    ],
)
def test_image_sizes_are_validated_whatever_their_type(w, h, ok):
    est = DRPEstimator(DRPConfig())
    assert est.observe(frame(0.0, boxes=[box(0, 0, 1, 1)], w=w, h=h)) is ok
    assert est.rejections.counts == ({} if ok else {"frame_image_size_invalid": 1})


def test_errors_follow_eqs_2_to_4():
    est = DRPEstimator(DRPConfig())
    est.observe(frame(0.0, poses=[shoulders(448, 360, 512, 360)]))
    d = est.estimate(0.0)
    assert d is not None
    assert d.error_forward == pytest.approx(1.0 - 0.5)
    assert d.error_yaw == pytest.approx((480 - 320) / 640)
    assert d.error_pitch == pytest.approx((360 - 240) / 480)
    assert H == 480


# -- ADROC+: a box cut by the image border gives no PD (drp.edge_box_pd = "ignore") ---------
@pytest.mark.parametrize("edges", [(0, 100, 200, 300), (500, 100, 640, 300), (100, 0, 300, 480)])
def test_a_box_cut_by_the_border_gives_no_pd_when_ignored(edges):
    ignore = DRPEstimator(DRPConfig(edge_box_pd="ignore"))
    use = DRPEstimator(DRPConfig())
    for est in (ignore, use):
        est.observe(frame(0.0, boxes=[box(*edges)]))
    assert ignore.estimate(0.05) is None  # a lower bound on width is not a distance
    d = use.estimate(0.05)
    assert d is not None and d.pd_source is DRPSource.BOX  # the paper's eq. 1 on the cut box


def test_a_cut_box_leaves_the_pose_pd_and_a_whole_box_keeps_its_pd():
    est = DRPEstimator(DRPConfig(edge_box_pd="ignore"))
    est.observe(frame(0.0, boxes=[box(500, 100, 640, 300)], poses=[shoulders(540, 150, 600, 150)]))
    d = est.estimate(0.05)
    assert d is not None and d.pd_source is DRPSource.POSE
    assert d.pseudo_distance == pytest.approx(60 / (640 * 0.2))
    whole = DRPEstimator(DRPConfig(edge_box_pd="ignore"))
    whole.observe(frame(0.0, boxes=[box(100, 100, 292, 300)]))
    d = whole.estimate(0.05)
    assert d is not None and d.pseudo_distance == pytest.approx(192 / (640 * 0.3))


def test_the_edge_margin_is_validated():
    from adroc.errors import ConfigError

    with pytest.raises(ConfigError, match="edge_margin_fraction"):
        DRPConfig(edge_margin_fraction=0.5)
    with pytest.raises(ConfigError, match="edge_box_pd"):
        DRPConfig(edge_box_pd="drop")  # type: ignore[arg-type]
