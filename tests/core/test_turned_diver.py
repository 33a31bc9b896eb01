"""A turning diver (issue 15, moving divers): foreshortened shoulders, on constructed inputs.

A diver turned by theta about the vertical shows shoulders cos(theta) as wide; the
calibration's quantile and one-sided gate, the filter's "nearer" rule, the head-height
correction (``calibration.head_foreshortening``) and ``stability.require_frontal``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from conftest import H, W, box, frame, shoulders

from adroc.config import CalibrationConfig, FilterConfig, StabilityConfig, load_preset
from adroc.core.calibration import OnlineBoxCalibration
from adroc.core.drp import DRPEstimator
from adroc.core.filters import KalmanDRPFilter
from adroc.core.foreshortening import HeadForeshortening
from adroc.core.stability import make_stability_policy
from adroc.errors import ConfigError
from adroc.types import DRP, Command, DRPSource, PDComponents, RejectionCounter

FRONTAL = 1.3  # box/shoulder width ratio of a frontal diver (the simulated body's, 0.4 m)


def _turned_pairs(rng: np.random.Generator, n: int) -> list[tuple[float, float]]:
    """(box, shoulder) widths of a diver turning through 0-60 degrees and back."""
    pairs = []
    for k in range(n):
        theta = math.radians(60.0) * abs(math.sin(0.05 * k))
        shoulder = 0.12 * math.cos(theta)
        b = FRONTAL * 0.12 * (1.0 - 0.35 * (1.0 - math.cos(theta)) / 0.5)  # box x0.65 at 60
        pairs.append((b * (1.0 + rng.normal(0.0, 0.02)), shoulder))
    return pairs


def test_a_low_quantile_learns_the_frontal_ratio_from_a_turning_diver_where_the_median_does_not(
) -> None:
    pairs = _turned_pairs(np.random.default_rng(1), 300)
    median = OnlineBoxCalibration(CalibrationConfig(online=True, gate=10.0))
    low = OnlineBoxCalibration(CalibrationConfig(online=True, gate=10.0, quantile=0.1))
    for b, s in pairs:
        median.add_pair(b, s)
        low.add_pair(b, s)
    assert median.ratio is not None and low.ratio is not None
    assert median.ratio > 1.1 * FRONTAL  # the turns raise it
    assert low.ratio == pytest.approx(FRONTAL, rel=0.03)


def test_the_one_sided_gate_lets_a_ratio_learnt_on_a_turned_diver_come_down() -> None:
    turned, frontal = 1.45 * FRONTAL, FRONTAL  # first seen at ~60 degrees, then facing
    both = OnlineBoxCalibration(CalibrationConfig(online=True, min_pairs=5, window=20))
    one = OnlineBoxCalibration(CalibrationConfig(online=True, min_pairs=5, window=20,
                                                 one_sided_gate=True))
    for cal in (both, one):
        for _ in range(5):
            cal.add_pair(turned * 0.1, 0.1)
        for _ in range(40):
            cal.add_pair(frontal * 0.1, 0.1)
    assert both.ratio == pytest.approx(turned)  # every frontal pair gated, for good
    assert both.rejections.counts["pair_gated"] == 40
    assert one.ratio == pytest.approx(frontal)
    assert one.add_pair(1.4 * frontal * 0.1, 0.1) is False  # a turned pair is still gated


def test_a_quantile_of_one_half_is_the_median_exactly() -> None:
    cfg = CalibrationConfig(online=True, min_pairs=4, window=4)
    cal = OnlineBoxCalibration(cfg)
    for r in (1.1, 1.3, 1.2, 1.6):
        cal.add_pair(r, 1.0)
    assert cal.ratio == 0.5 * (1.2 + 1.3)


def _drp(t: float, box_pd: float, pose_pd: float, calibrated: bool = True) -> DRP:
    comps = PDComponents(box_pd, t, pose_pd, t, calibrated)
    return DRP(t, t, 0.5 * W, 0.5 * H, pose_pd, DRPSource.BOTH, DRPSource.POSE, W, H,
               components=comps)


@pytest.mark.parametrize("mode", ["fuse", "nearer"])
def test_nearer_does_not_fuse_a_pose_pd_that_the_calibrated_box_pd_exceeds(mode: str) -> None:
    kf = KalmanDRPFilter(FilterConfig(kind="kalman", pose_foreshortening=mode,  # type: ignore[arg-type]
                                      gate_probability=1.0 - 1e-12))
    kf.update(_drp(0.0, 1.0, 1.0), 0.0, Command.zero())
    out = None
    for k in range(1, 20):  # the diver turns: shoulders at 0.6 of the box's PD
        out = kf.update(_drp(0.05 * k, 1.0, 0.6), 0.05 * k, Command.zero())
    assert out is not None
    if mode == "nearer":
        assert out.pseudo_distance == pytest.approx(1.0, abs=0.01)
        assert kf.rejections.counts["pose_pd_foreshortened"] == 19
    else:
        assert out.pseudo_distance < 0.8
        assert kf.rejections.total == 0


def test_nearer_trusts_no_uncalibrated_box_and_keeps_a_pose_within_the_margin() -> None:
    kf = KalmanDRPFilter(FilterConfig(kind="kalman", pose_foreshortening="nearer",
                                      foreshortening_margin=0.15, gate_probability=1.0 - 1e-12))
    kf.update(_drp(0.0, 1.0, 1.0), 0.0, Command.zero())
    kf.update(_drp(0.05, 1.0, 0.6, calibrated=False), 0.05, Command.zero())
    kf.update(_drp(0.1, 1.0, 0.9), 0.1, Command.zero())  # 1.0 < 0.9 x 1.15
    assert kf.rejections.total == 0


def _head(**kw: object) -> HeadForeshortening:
    cfg = CalibrationConfig(online=True, head_foreshortening=True, min_pairs=5, head_min_pairs=5,
                            foreshortening_pairs=1, head_min_shoulder_fraction=0.0, **kw)  # type: ignore[arg-type]
    return HeadForeshortening(cfg, RejectionCounter())


def test_the_head_height_gives_the_factor_a_turn_foreshortened_the_shoulders_by() -> None:
    fs = _head()
    for k in range(10):  # facing: head height 0.9 of the shoulder width
        fs.offer(0.1 * k, 0.09, 0.1 * k, 0.1)
        assert fs.factor(0.1 * k) == 1.0
    assert fs.frontal_ratio == pytest.approx(0.9)
    fs.offer(1.0, 0.09, 1.0, 0.1 * math.cos(math.radians(60.0)))  # turned 60 degrees
    assert fs.factor(1.0) == pytest.approx(2.0)
    assert fs.factor(1.0 + 0.5) == pytest.approx(2.0)  # foreshortening_hold_s
    assert fs.factor(1.0 + 0.51) == 1.0
    assert fs.frontal_ratio == pytest.approx(0.9)  # the turned pair is gated out of it
    fs.offer(1.1, 0.09, 1.1, 0.1 * math.cos(math.radians(20.0)))  # under the margin
    assert fs.factor(1.1) == 1.0


def test_the_factor_is_the_median_of_the_last_pairs_and_far_pairs_teach_nothing() -> None:
    cfg = CalibrationConfig(online=True, head_foreshortening=True, min_pairs=3,
                            head_min_pairs=3, foreshortening_pairs=3,
                            head_min_shoulder_fraction=0.1)
    fs = HeadForeshortening(cfg, RejectionCounter())
    for k in range(5):  # far: shoulders 0.05 of the image, a noisy head height
        fs.offer(0.1 * k, 0.02, 0.1 * k, 0.05)
    assert fs.frontal_ratio is None
    for k in range(5, 8):
        fs.offer(0.1 * k, 0.09, 0.1 * k, 0.1)
    assert fs.frontal_ratio == pytest.approx(0.9)
    fs.offer(0.8, 0.18, 0.8, 0.1)  # one frame's outlier: median of (0.9, 0.9, 1.8)
    assert fs.factor(0.8) == 1.0


def _upright_diver(est: DRPEstimator, t: float, shoulder_px: float, top_px: float = 100.0
                   ) -> DRP | None:
    """An upright diver at a fixed distance: shoulder line at y = 200 px, box top ``top_px``."""
    cx = W / 2
    est.observe(frame(t, boxes=[box(cx - 70, top_px, cx + 70, H - 1)],
                      poses=[shoulders(cx - shoulder_px / 2, 200, cx + shoulder_px / 2, 200)]))
    return est.estimate(t)


@pytest.mark.parametrize("correct", [False, True])
def test_a_turned_divers_pose_pd_is_that_of_the_diver_facing_the_camera(correct: bool) -> None:
    cal = CalibrationConfig(online=True, head_foreshortening=correct, min_pairs=5,
                            head_min_pairs=5, foreshortening_pairs=1)
    est = DRPEstimator(load_preset("paper").drp, calibration=cal)
    for k in range(10):
        facing = _upright_diver(est, 0.1 * k, 100.0)
    turned = _upright_diver(est, 1.0, 50.0)  # 60 degrees: half the shoulder width
    assert facing is not None and turned is not None and turned.components is not None
    if correct:
        assert turned.pseudo_distance == pytest.approx(facing.pseudo_distance, rel=1e-9)
        assert turned.components.pose_foreshortening == pytest.approx(2.0)
    else:
        assert turned.pseudo_distance == pytest.approx(0.5 * facing.pseudo_distance, rel=1e-9)
        assert turned.components.pose_foreshortening == 1.0


def test_a_box_cut_by_the_top_border_gives_no_head_height() -> None:
    cal = CalibrationConfig(online=True, head_foreshortening=True, min_pairs=5,
                            head_min_pairs=5, foreshortening_pairs=1)
    est = DRPEstimator(load_preset("paper").drp, calibration=cal)
    for k in range(10):
        _upright_diver(est, 0.1 * k, 100.0, top_px=0.0)
    assert est.foreshortening is not None and est.foreshortening.frontal_ratio is None
    turned = _upright_diver(est, 1.0, 50.0, top_px=0.0)
    assert turned is not None and turned.components is not None
    assert turned.components.pose_foreshortening == 1.0


def test_require_frontal_judges_no_drp_whose_pose_was_corrected_for_a_turn() -> None:
    def drp(t: float, factor: float) -> DRP:
        comps = PDComponents(None, None, 1.0, t, False, factor)
        return DRP(t, t, 0.5 * W, 0.5 * H, 1.0, DRPSource.POSE, DRPSource.POSE, W, H,
                   components=comps)

    for policy in ("mean_error", "window"):
        strict = make_stability_policy(StabilityConfig(policy=policy, require_frontal=True))
        plain = make_stability_policy(StabilityConfig(policy=policy))
        for k in range(30):
            strict.add(drp(0.1 * k, 1.6))
            plain.add(drp(0.1 * k, 1.6))
        assert plain.is_stable(2.9) and not strict.is_stable(2.9)
        for k in range(30, 60):
            strict.add(drp(0.1 * k, 1.0))
        assert strict.is_stable(5.9)


@pytest.mark.parametrize(("kw", "match"), [
    ({"quantile": 1.5}, "calibration.quantile"),
    ({"head_quantile": -0.1}, "calibration.head_quantile"),
    ({"head_min_ratio": 2.0, "head_max_ratio": 1.0}, "calibration.head_max_ratio"),
    ({"foreshortening_margin": -0.1}, "calibration.foreshortening_margin"),
    ({"foreshortening_pairs": 0}, "calibration.foreshortening_pairs"),
    ({"head_min_pairs": 0}, "calibration.head_min_pairs"),
    ({"head_foreshortening": True, "online": True, "head_min_pairs": 61},
     "head_min_pairs must be <= window"),
    ({"head_min_shoulder_fraction": 2.0}, "calibration.head_min_shoulder_fraction"),
    ({"foreshortening_hold_s": -1.0}, "calibration.foreshortening_hold_s"),
    ({"head_foreshortening": True, "online": False}, "needs calibration.online"),
])
def test_bad_turned_diver_calibration_values_are_refused(kw: dict[str, object], match: str
                                                         ) -> None:
    with pytest.raises(ConfigError, match=match):
        CalibrationConfig(**kw)  # type: ignore[arg-type]


def test_bad_filter_foreshortening_values_are_refused() -> None:
    with pytest.raises(ConfigError, match="filter.foreshortening_margin"):
        FilterConfig(foreshortening_margin=-1.0)
    with pytest.raises(ConfigError, match="pose_foreshortening"):
        FilterConfig(pose_foreshortening="max")  # type: ignore[arg-type]


def _corrected_drp(t: float, factor: float) -> DRP:
    comps = PDComponents(None, None, 1.0, t, False, factor)
    return DRP(t, t, 0.5 * W, 0.5 * H, 1.0, DRPSource.POSE, DRPSource.POSE, W, H,
               components=comps)


@pytest.mark.parametrize("policy", ["mean_error", "window"])
def test_frontal_wait_refuses_a_turned_diver_only_for_its_budget_then_judges_as_is(
        policy: str) -> None:
    cfg = StabilityConfig(policy=policy, require_frontal=True,  # type: ignore[arg-type]
                          frontal_wait_s=2.0)
    bounded = make_stability_policy(cfg)
    unbounded = make_stability_policy(replace(cfg, frontal_wait_s=None))
    stable_at = None
    for k in range(60):  # seen obliquely for good: every pose PD corrected
        t = 0.1 * k
        bounded.add(_corrected_drp(t, 1.6))
        unbounded.add(_corrected_drp(t, 1.6))
        assert not unbounded.is_stable(t)
        if stable_at is None and bounded.is_stable(t):
            stable_at = t
    # refused for 2 s after the first, then judged: stable once a window is covered (1 s)
    assert stable_at is not None and 2.0 <= stable_at <= 3.1


def test_a_new_approach_gets_a_new_frontal_wait_budget() -> None:
    cfg = StabilityConfig(require_frontal=True, frontal_wait_s=1.0)
    policy = make_stability_policy(cfg)
    for k in range(20):
        policy.add(_corrected_drp(0.1 * k, 1.6))
    assert policy.is_stable(1.9)  # the budget is spent
    policy.clear()  # the state machine's clear at a state change
    for k in range(20, 25):
        policy.add(_corrected_drp(0.1 * k, 1.6))
        assert not policy.is_stable(0.1 * k)  # refused again, for 1 s from 2.0 s


@pytest.mark.parametrize(("kw", "match"), [
    ({"require_frontal": True, "frontal_wait_s": 0.0}, "frontal_wait_s"),
    ({"require_frontal": True, "frontal_wait_s": float("nan")}, "frontal_wait_s"),
    ({"frontal_wait_s": 2.0}, "frontal_wait_s needs require_frontal"),
])
def test_bad_frontal_wait_values_are_refused(kw: dict[str, object], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        StabilityConfig(**kw)  # type: ignore[arg-type]


def test_the_frontal_prior_corrects_a_turned_diver_before_any_ratio_is_learnt() -> None:
    plain, bounded = _head(), _head(head_frontal_prior=0.9)
    turned = 0.1 * math.cos(math.radians(60.0))  # head height 0.09, shoulders halved
    for fs in (plain, bounded):
        fs.offer(0.0, 0.09, 0.0, turned)
    assert plain.reference_ratio is None and plain.factor(0.0) == 1.0
    assert bounded.frontal_ratio is None and bounded.reference_ratio == 0.9
    assert bounded.factor(0.0) == pytest.approx(2.0)


def test_a_ratio_learnt_above_the_prior_is_replaced_by_it() -> None:
    plain, bounded = _head(), _head(head_frontal_prior=0.9)
    for fs in (plain, bounded):  # a diver seen only ~41 degrees off their facing: k = 1.2
        for k in range(10):
            fs.offer(0.1 * k, 0.12, 0.1 * k, 0.1)
        assert fs.frontal_ratio == pytest.approx(1.2)  # learnt from the turned views
    assert plain.factor(0.9) == 1.0  # the turned ratio corrects nothing
    assert bounded.reference_ratio == 0.9
    assert bounded.factor(0.9) == pytest.approx(1.2 / 0.9)


def test_a_ratio_learnt_under_the_prior_is_kept() -> None:
    fs = _head(head_frontal_prior=0.9)
    for k in range(10):  # a wide diver facing the camera: k0 = 0.7
        fs.offer(0.1 * k, 0.07, 0.1 * k, 0.1)
    assert fs.reference_ratio == pytest.approx(0.7)
    fs.offer(1.0, 0.07, 1.0, 0.05)  # turned 60 degrees
    assert fs.factor(1.0) == pytest.approx(2.0)
    fs.reset()
    assert fs.frontal_ratio is None and fs.reference_ratio == 0.9  # the prior outlives a reset


def test_a_frontal_diver_under_the_prior_and_its_margin_is_never_corrected() -> None:
    fs = _head(head_frontal_prior=0.9)  # foreshortening_margin 0.15: corrected above 1.035
    for k in range(40):
        fs.offer(0.1 * k, 0.1 * (1.03 if k % 2 else 0.95), 0.1 * k, 0.1)
        assert fs.factor(0.1 * k) == 1.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, 0.1, 3.5, -1.0])
def test_a_bad_frontal_prior_is_a_config_error_naming_the_key(bad: float) -> None:
    with pytest.raises(ConfigError, match="calibration.head_frontal_prior"):
        CalibrationConfig(online=True, head_foreshortening=True, head_frontal_prior=bad)
