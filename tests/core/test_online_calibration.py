"""Online box calibration (issue 15, item 2): the box/shoulder ratio learned per diver."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import W, box, frame, shoulders

from adroc import Adroc
from adroc.config import CalibrationConfig, load_preset
from adroc.core.calibration import OnlineBoxCalibration
from adroc.core.drp import DRPEstimator
from adroc.errors import ConfigError
from adroc.types import DRPSource


def test_calibration_converges_to_a_known_ratio_through_noise_and_outliers() -> None:
    rng = np.random.default_rng(3)
    cal = OnlineBoxCalibration(CalibrationConfig(online=True, min_pairs=15, window=60))
    true_ratio = 1.37
    for k in range(200):
        shoulder = rng.uniform(0.05, 0.3)
        b = true_ratio * shoulder * (1.0 + rng.normal(0.0, 0.03))
        if k % 5 == 0:  # every fifth pair an outlier: arms open, a swapped joint, a wrong box
            b = shoulder * rng.choice([0.5, 3.0, 3.9, 10.0])
        cal.add_pair(b, shoulder)
    assert cal.ratio == pytest.approx(true_ratio, rel=0.01)
    assert cal.rejections.counts["pair_out_of_bounds"] > 0
    assert cal.rejections.counts["pair_gated"] > 0


def test_no_ratio_until_min_pairs_and_reset_forgets() -> None:
    cal = OnlineBoxCalibration(CalibrationConfig(online=True, min_pairs=5, window=10))
    for _ in range(4):
        cal.add_pair(0.15, 0.1)
    assert cal.ratio is None and cal.box_target_ratio(0.2) is None
    cal.add_pair(0.15, 0.1)
    assert cal.ratio == pytest.approx(1.5) and cal.box_target_ratio(0.2) == pytest.approx(0.3)
    cal.reset()
    assert cal.ratio is None and cal.pairs == 0


def _paired_frames(est: DRPEstimator, n: int, box_w: float, sh_w: float) -> None:
    for k in range(n):
        t = 0.1 * k
        cx = W / 2
        est.observe(frame(t, boxes=[box(cx - box_w / 2, 100, cx + box_w / 2, 400)],
                          poses=[shoulders(cx - sh_w / 2, 200, cx + sh_w / 2, 200)]))
        est.estimate(t)


def test_the_calibrated_box_pd_agrees_with_the_pose_pd_when_the_pose_drops_out() -> None:
    cfg = load_preset("paper").drp  # box ratio 0.3, pose ratio 0.2: assumes box = 1.5 shoulders
    est = DRPEstimator(cfg, calibration=CalibrationConfig(online=True, min_pairs=10))
    _paired_frames(est, 12, box_w=120.0, sh_w=100.0)  # this diver: box 1.2 shoulders
    with_pose = est.estimate(1.1)
    assert with_pose is not None and with_pose.pd_source is DRPSource.POSE
    est.observe(frame(1.2, boxes=[box(260, 100, 380, 400)], poses=[]))  # the pose drops out
    box_only = est.estimate(1.2)
    assert box_only is not None and box_only.pd_source is DRPSource.BOX
    assert box_only.components is not None and box_only.components.box_calibrated
    assert box_only.pseudo_distance == pytest.approx(with_pose.pseudo_distance, rel=1e-9)
    plain = DRPEstimator(cfg)  # the paper: the box PD is 20 % short for this diver
    _paired_frames(plain, 12, box_w=120.0, sh_w=100.0)
    plain.observe(frame(1.2, boxes=[box(260, 100, 380, 400)], poses=[]))
    uncal = plain.estimate(1.2)
    assert uncal is not None  # 1.2 / 1.5 of the truth
    assert uncal.pseudo_distance == pytest.approx(0.8 * with_pose.pseudo_distance, rel=1e-9)
    assert uncal.components is not None and not uncal.components.box_calibrated


def test_a_pair_is_used_once_and_only_when_stamped_close_together() -> None:
    est = DRPEstimator(load_preset("paper").drp,
                       calibration=CalibrationConfig(online=True, min_pairs=1, window=5,
                                                     max_pair_dt_s=0.05))
    est.observe(frame(0.0, boxes=[box(260, 100, 380, 400)]))
    est.observe(frame(0.1, poses=[shoulders(270, 200, 370, 200)]))  # 0.1 s apart: no pair
    est.estimate(0.1)
    est.estimate(0.15)
    assert est.calibration is not None and est.calibration.pairs == 0
    est.observe(frame(0.12, boxes=[box(260, 100, 380, 400)]))
    for t in (0.12, 0.15, 0.2):  # re-estimated three times, paired once
        est.estimate(t)
    assert est.calibration.pairs == 1


def test_losing_the_diver_forgets_the_learned_ratio() -> None:
    cfg = load_preset("paper").replace(**{"calibration.online": True,
                                          "calibration.min_pairs": 3})
    adroc = Adroc(cfg)
    for k in range(10):
        t = 0.1 * k
        adroc.observe(frame(t, boxes=[box(260, 100, 380, 400)],
                            poses=[shoulders(270, 200, 370, 200)]), t)
        adroc.step(t)
    cal = adroc.estimator.calibration
    assert cal is not None and cal.ratio == pytest.approx(1.2)
    for k in range(10, 40):  # frames without a diver: lost, SEARCH
        t = 0.1 * k
        adroc.observe(frame(t, boxes=[], poses=[]), t)
        adroc.step(t)
    assert adroc.state_machine.search_entries_after_approach == 1
    assert cal.ratio is None


def test_calibration_config_rejects_bad_values() -> None:
    with pytest.raises(ConfigError, match="calibration.window"):
        CalibrationConfig(min_pairs=10, window=5)
    with pytest.raises(ConfigError, match="calibration.max_ratio"):
        CalibrationConfig(min_ratio=2.0, max_ratio=1.0)
