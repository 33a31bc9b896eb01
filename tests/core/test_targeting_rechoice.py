"""The target's re-choice (``targeting.rechoice_margin > 0``): once, with a reason, never back."""

from __future__ import annotations

import pytest
from multi_divers import W, Walker, scene

from adroc.config import AdrocConfig, DRPConfig, TargetingConfig
from adroc.core.adroc import Adroc
from adroc.core.targeting import DiverTargeting
from adroc.errors import ConfigError
from adroc.types import BoundingBox, PerceptionFrame

FAR = Walker(450.0, 0.0, 230.0, 50.0, 100.0, 0.8)
NEAR_LATE = Walker(180.0, 0.0, 250.0, 80.0, 160.0, 0.8, start_s=0.6)
"""The nearer diver, whose boxes are all missed in the first 0.6 s."""


def _feed(targeting: DiverTargeting, frames, *, max_people: int | None = None) -> None:
    """Give the frames to ``targeting`` as the estimator does (pose: the widest pairs first)."""
    for frame, _ in frames:
        t = frame.timestamp_s
        if frame.boxes is not None:
            targeting.on_boxes(t, list(frame.boxes), W)
        if frame.shoulders is not None:
            pairs = sorted(frame.shoulders, key=lambda s: -(s.right.x_px - s.left.x_px))
            pairs = pairs[:max_people] if max_people is not None else pairs
            mids = [(0.5 * (s.left.x_px + s.right.x_px), 0.5 * (s.left.y_px + s.right.y_px))
                    for s in pairs]
            targeting.on_poses(t, mids, [s.right.x_px - s.left.x_px for s in pairs])


def _log(targeting: DiverTargeting) -> list[tuple[int | None, int | None, str]]:
    return [(c.from_id, c.to_id, c.reason) for c in targeting.changes]


@pytest.mark.parametrize("measure", ["score", "shoulders"])
@pytest.mark.parametrize("max_people", [None, 1])
def test_the_nearer_diver_seen_later_becomes_the_target_once_with_a_reason(measure, max_people):
    frames = scene([FAR, NEAR_LATE], 6.0, seed=3, dropout=0.1)
    cfg = TargetingConfig(policy="closest", rechoice_margin=0.2, rechoice_measure=measure)
    targeting = DiverTargeting(cfg, DRPConfig())
    _feed(targeting, frames, max_people=max_people)
    assert _log(targeting) == [(None, 1, "acquired"), (1, 2, "rechoice")]
    assert targeting.switches == 1 and targeting.target_id == 2
    # Confirmed at ~0.75 s, then better for the dwell (1 s, scores over 1 s): not before.
    assert 1.7 < targeting.changes[1].time_s < 2.6
    # Off (the default), the first choice is kept whatever comes into view later.
    kept = DiverTargeting(TargetingConfig(policy="closest"), DRPConfig())
    _feed(kept, frames, max_people=max_people)
    assert _log(kept) == [(None, 1, "acquired")]


def test_a_target_whose_shoulders_are_never_the_most_prominent_gives_way():
    # One pair per output (pose.max_people = 1), no dropouts: once the nearer diver is in
    # view the target's own shoulders are never reported; it counts as 0 and loses.
    frames = scene([FAR, NEAR_LATE], 4.0, seed=5, dropout=0.0)
    cfg = TargetingConfig(policy="closest", rechoice_margin=0.2, rechoice_measure="shoulders")
    targeting = DiverTargeting(cfg, DRPConfig())
    _feed(targeting, frames, max_people=1)
    assert _log(targeting) == [(None, 1, "acquired"), (1, 2, "rechoice")]


def _alternating(duration_s: float, period_s: float) -> list[tuple[PerceptionFrame, list[int]]]:
    """Two divers whose widths trade places every ``period_s``: each is the nearer in turn."""
    frames: list[tuple[PerceptionFrame, list[int]]] = []
    for k in range(int(duration_s * 15) + 1):
        t = k / 15.0
        wide = int(t // period_s) % 2  # which one is the wider now
        boxes = []
        for i, cx in enumerate((180.0, 460.0)):
            w = 80.0 if i == wide else 60.0
            boxes.append(BoundingBox(cx - w / 2, 150.0, cx + w / 2, 150.0 + 2 * w, 0.8))
        frames.append((PerceptionFrame(t, W, 480, tuple(boxes), None), [0, 1]))
    return frames


def test_a_rechoice_never_goes_back_and_forth():
    # Diver 1 (acquired) is the nearer for 2 s, then diver 2, then 1 again, ...: one switch.
    cfg = TargetingConfig(policy="largest", rechoice_margin=0.2, rechoice_dwell_s=0.5,
                          rechoice_median_s=0.5)
    targeting = DiverTargeting(cfg, DRPConfig())
    _feed(targeting, _alternating(12.0, 2.0))
    assert _log(targeting) == [(None, 1, "acquired"), (1, 2, "rechoice")]
    # 2 s, + ~0.25 s for the 0.5 s median to turn, + the 0.5 s dwell:
    assert 2.6 < targeting.changes[1].time_s < 3.0
    assert targeting.switches == 1


def test_the_dwell_and_the_margin_hold_the_target_through_short_or_small_leads():
    # Each diver leads for 0.8 s only: never for the 1 s dwell, so no re-choice at all.
    cfg = TargetingConfig(policy="largest", rechoice_margin=0.2, rechoice_median_s=0.2)
    targeting = DiverTargeting(cfg, DRPConfig())
    _feed(targeting, _alternating(8.0, 0.8))
    assert _log(targeting) == [(None, 1, "acquired")]
    # Areas 80^2 x 160 against 60^2 x 120 (2.4 x): a margin of 1.5 holds even a long lead.
    wide = TargetingConfig(policy="largest", rechoice_margin=1.5, rechoice_median_s=0.5)
    held = DiverTargeting(wide, DRPConfig())
    _feed(held, _alternating(8.0, 4.0))
    assert _log(held) == [(None, 1, "acquired")]


@pytest.mark.parametrize(
    ("extra", "rechosen"),
    [
        ({"rechoice_within_s": 3.0}, True),
        ({"rechoice_within_s": 1.0}, False),  # the nearer is confirmed too late for it
        ({"rechoice_below_score": 10.0}, True),
        # The far diver's pseudo distance is ~0.26 (box: 50 / (640 x 0.3); shoulders:
        # 0.7 x 50 / (640 x 0.2)): a limit under it forbids the re-choice.
        ({"rechoice_below_score": 0.2}, False),
    ],
)
def test_the_window_and_the_final_phase_limit_a_rechoice(extra, rechosen):
    frames = scene([FAR, NEAR_LATE], 6.0, seed=3, dropout=0.1)
    cfg = TargetingConfig(policy="closest", rechoice_margin=0.2, **extra)
    targeting = DiverTargeting(cfg, DRPConfig())
    _feed(targeting, frames)
    assert (targeting.target_id == 2) is rechosen
    assert len(targeting.changes) == (2 if rechosen else 1)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"policy": "first_seen", "rechoice_margin": 0.2}, "needs targeting.policy"),
        ({"policy": "most_confident", "rechoice_margin": 0.2}, "needs targeting.policy"),
        ({"policy": "largest", "rechoice_margin": 0.2, "rechoice_measure": "shoulders"},
         "rechoice_measure"),
        ({"policy": "closest", "rechoice_margin": -0.1}, "rechoice_margin"),
        ({"policy": "closest", "rechoice_dwell_s": -1.0}, "rechoice_dwell_s"),
        ({"policy": "closest", "rechoice_median_s": 0.0}, "rechoice_median_s"),
        ({"policy": "closest", "rechoice_within_s": 0.0}, "rechoice_within_s"),
        ({"policy": "closest", "rechoice_below_score": float("nan")}, "rechoice_below_score"),
        ({"policy": "closest", "rechoice_measure": "boxes"}, "rechoice_measure"),
    ],
)
def test_bad_rechoice_settings_are_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        TargetingConfig(**kwargs)


def test_policy_single_runs_no_tracker_so_a_presets_rechoice_may_stay_set():
    # adroc-plus sets the re-choice; switching it to the paper's selection must still load.
    cfg = TargetingConfig(policy="single", rechoice_margin=0.2, rechoice_measure="shoulders")
    assert cfg.policy == "single"


def test_adroc_logs_the_rechoice_and_its_drps_follow_the_new_target():
    cfg = AdrocConfig(targeting=TargetingConfig(
        policy="closest", rechoice_margin=0.2, rechoice_measure="shoulders"))
    adroc = Adroc(cfg)
    for frame, _ in scene([FAR, NEAR_LATE], 4.0, seed=3, dropout=0.0):
        adroc.observe(frame)
        adroc.step(frame.timestamp_s)
    assert [c.reason for c in adroc.target_changes] == ["acquired", "rechoice"]
    assert adroc.target_switches == 1 and adroc.target_id == 2
    assert adroc.last_drp is not None and adroc.last_drp.track_id == 2
    assert abs(adroc.last_drp.target_x_px - NEAR_LATE.x0) < 10.0
