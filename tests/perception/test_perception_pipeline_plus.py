"""ADROC+ on footage (issue 15, item 9): the filter and the calibration in drp.csv, the summary
and the overlay; with the paper preset the table is the one main wrote before them."""

from __future__ import annotations

import csv
import re

import numpy as np
import pytest

from adroc.config import load_preset
from adroc.perception.sources import FrameSource, RawFrame
from adroc.replay.pipeline import Pipeline
from adroc.types import (
    DRP,
    BoundingBox,
    DRPSource,
    DRPUncertainty,
    Keypoint,
    PDComponents,
    Shoulders,
)

pytest.importorskip("cv2")

from adroc.replay.plus import PLUS_COLUMNS  # noqa: E402
from adroc.replay.video import CSV_COLUMNS, run_video  # noqa: E402

W, H = 640, 480
BOX = BoundingBox(100.0, 50.0, 300.0, 400.0, 0.9, "diver")  # 200 px wide
PAIR = Shoulders(Keypoint(250.0, 120.0, 0.9), Keypoint(150.0, 118.0, 0.9))  # 100.02 px apart
WIDE = Shoulders(Keypoint(350.0, 120.0, 0.9), Keypoint(50.0, 118.0, 0.9))  # an outlier: 3x


class Det:
    """The box on every frame, except during a dropout."""

    name = "fake"

    def __init__(self, silent=range(0)) -> None:
        self.silent = silent

    def setup(self) -> None: ...
    def shutdown(self) -> None: ...

    def detect(self, image):
        return () if int(image[0, 0, 0]) in self.silent else (BOX,)


class Pose:
    """The shoulders, except during a dropout, and an outlier on the frames in ``wide``."""

    name = "fake"

    def __init__(self, silent=range(0), wide=()) -> None:
        self.silent, self.wide = silent, wide

    def setup(self) -> None: ...
    def shutdown(self) -> None: ...

    def estimate(self, image, box=None):
        k = int(image[0, 0, 0])
        if k in self.silent:
            return ()
        return (WIDE if k in self.wide else PAIR,)


def _frames(n: int, skip=()) -> FrameSource:
    """``n`` black 30-fps frames, each carrying its index in its first pixel (None: undecodable)."""
    frames = []
    for k in range(n):
        image = np.zeros((H, W, 3), np.uint8)
        image[0, 0, :] = k  # BGR and RGB alike
        frames.append(RawFrame(k, k / 30.0, None if k in skip else image))
    return FrameSource("constructed", 30.0, iter(frames))


def _table(path) -> list[dict[str, str]]:
    with (path / "drp.csv").open(encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


# What main (7626c9f, before ADROC+ reached the video) wrote for this input: every column but
# the two timings, which depend on the machine.
MAIN_HEADER = ",".join((
    "frame", "status", "time_s", "box_x_min", "box_y_min", "box_x_max", "box_y_max",
    "box_confidence", "left_shoulder_x", "left_shoulder_y", "right_shoulder_x",
    "right_shoulder_y", "drp_target_x", "drp_target_y", "drp_pseudo_distance",
    "drp_target_source", "drp_pd_source", "state", "cmd_surge", "cmd_yaw", "cmd_pitch",
    "detector_ran", "pose_ran", "boxes", "left_shoulder_confidence",
    "right_shoulder_confidence", "detector_ms", "pose_ms",
))
MAIN_ROWS = (
    "0,ok,0.0000,100.000,50.000,300.000,400.000,0.900,250.000,120.000,150.000,118.000,200.000,1"
    "72.000,0.7814,both,pose,APPROACH,0.000,0.000,0.000,1,1,1,0.900,0.900",
    "1,ok,0.0333,100.000,50.000,300.000,400.000,0.900,250.000,120.000,150.000,118.000,200.000,1"
    "72.000,0.7814,both,pose,APPROACH,0.000,0.000,0.000,0,0,,0.900,0.900",
    "2,ok,0.0667,100.000,50.000,300.000,400.000,0.900,250.000,120.000,150.000,118.000,200.000,1"
    "72.000,0.7814,both,pose,APPROACH,0.000,0.000,0.000,1,0,1,0.900,0.900",
    "3,skipped:undecodable,0.1000,,,,,,,,,,,,,,,,,,,,,,,",
    "4,ok,0.1333,100.000,50.000,300.000,400.000,0.900,250.000,120.000,150.000,118.000,200.000,1"
    "72.000,0.7814,both,pose,APPROACH,0.000,0.000,0.000,1,1,1,0.900,0.900",
    "5,ok,0.1667,100.000,50.000,300.000,400.000,0.900,250.000,120.000,150.000,118.000,200.000,1"
    "72.000,0.7814,both,pose,APPROACH,0.000,0.000,0.000,0,0,,0.900,0.900",
    "6,ok,0.2000,100.000,50.000,300.000,400.000,0.900,250.000,120.000,150.000,118.000,200.000,1"
    "72.000,0.7814,both,pose,APPROACH,0.109,-0.150,0.099,1,1,1,0.900,0.900",
    "7,ok,0.2333,100.000,50.000,300.000,400.000,0.900,250.000,120.000,150.000,118.000,200.000,1"
    "72.000,0.7814,both,pose,APPROACH,0.109,-0.150,0.099,0,0,,0.900,0.900",
)


def test_paper_writes_the_same_table_and_summary_keys_as_main(tmp_path):
    pipe = Pipeline(load_preset("paper"), Det(), Pose(), replay=True)
    summary = run_video(_frames(12, skip={3}), pipe, tmp_path, write_video=False)
    lines = (tmp_path / "drp.csv").read_text(encoding="utf-8").splitlines()
    assert lines[0] == MAIN_HEADER
    assert ",".join(CSV_COLUMNS) == MAIN_HEADER
    got = [",".join(line.split(",")[:-2]) for line in lines[1:9]]
    assert got == list(MAIN_ROWS)
    for line in lines[1:]:  # the timings: two decimals on used frames, empty on skipped ones
        timings = line.split(",")[-2:]
        assert all(re.fullmatch(r"\d+\.\d\d", t) for t in timings) or timings == ["", ""], line
    assert len(lines) == 13
    assert sorted(summary) == sorted([
        "csv", "detector_mean_ms", "detector_rate_hz", "detector_runs", "estimator_rejections",
        "final_state", "frames_per_wall_second", "frames_processed", "frames_read",
        "frames_skipped", "frames_with_drp", "pose_mean_ms", "pose_rate_hz", "pose_runs",
        "pseudo_distance_range", "skipped_by_reason", "source", "video", "video_duration_s",
        "wall_time_s",
    ])


def _plus_run(tmp_path, write_video=False):
    """adroc-plus (predicting up to 0.5 s) over 3 s: a pose outlier at frame 30, a dropout at
    frames 40-49 (0.33 s), a box twice the shoulders' width."""
    # Untracked: with adroc-plus's tracker the first DRP waits for a confirmed track (3 hits).
    config = load_preset("adroc-plus").replace(**{"filter.max_predict_s": 0.5,
                                                  "targeting.policy": "single"})
    pipe = Pipeline(config, Det(silent=range(40, 50)), Pose(silent=range(40, 50), wide={30}),
                    replay=True)
    summary = run_video(_frames(90), pipe, tmp_path, write_video=write_video)
    return summary, _table(tmp_path)


def test_adroc_plus_writes_the_filter_and_the_calibration_after_the_shared_columns(tmp_path):
    summary, rows = _plus_run(tmp_path)
    assert tuple(rows[0]) == (*CSV_COLUMNS, *PLUS_COLUMNS)
    assert all(r["drp_pseudo_distance"] for r in rows)  # a DRP on every frame
    # The filter: standard deviations on every DRP; they grow through the dropout.
    assert all(r["drp_target_x_std_px"] and r["drp_pd_std"] for r in rows)
    dropout = rows[41:52]
    assert all(r["drp_predicted"] == "1" for r in dropout)
    pd_std = [float(r["drp_pd_std"]) for r in dropout]
    assert pd_std == sorted(pd_std) and pd_std[-1] > 2 * float(rows[40]["drp_pd_std"])
    assert rows[52]["drp_predicted"] == "0"  # the first observation after it
    assert float(rows[52]["drp_pd_std"]) < pd_std[-1]
    # Both PDs: before calibration the box's (200 px at ratio 0.3) reads 1.0417, the pose's
    # (100.02 px at 0.128) 0.7814; once 15 pairs are in, the box PD agrees with the pose's.
    pairs = [int(r["calibration_pairs"]) for r in rows]
    assert pairs == sorted(pairs) and pairs[0] == 1
    first = pairs.index(15)
    assert all(r["calibration_ratio"] == "" and r["box_pd_calibrated"] == "0"
               for r in rows[:first])
    assert all(r["box_pd"] == "1.0417" for r in rows[:first])
    for r in rows[first:]:
        assert r["calibration_ratio"] == "1.9996" and r["box_pd_calibrated"] == "1"
        assert r["box_pd"] == r["pose_pd"] == "0.7814"
    assert rows[30]["pose_pd"] == "2.3438"  # the outlier, gated by the filter
    # The summary: the gated measurement, the predicted DRPs, the calibration's final state.
    assert summary["filter_gated"] == {"pose_pd_gated": 1}
    assert summary["frames_with_predicted_drp"] == sum(r["drp_predicted"] == "1" for r in rows)
    assert summary["calibration"] == {
        "final_ratio": 1.9996, "final_pairs": pairs[-1], "last_learned_ratio": 1.9996,
        "rejections": {"pair_out_of_bounds": 1},  # the outlier's pair: ratio 0.67 < 0.8
    }


def test_a_filter_alone_leaves_the_calibration_cells_empty(tmp_path):
    config = load_preset("paper").replace(**{"filter.kind": "kalman"})
    pipe = Pipeline(config, Det(), Pose(), replay=True)
    summary = run_video(_frames(10), pipe, tmp_path, write_video=False)
    rows = _table(tmp_path)
    assert tuple(rows[0]) == (*CSV_COLUMNS, *PLUS_COLUMNS)
    assert all(r["drp_pd_std"] and r["box_pd"] for r in rows)
    assert all(r["calibration_pairs"] == r["calibration_ratio"] == "" for r in rows)
    assert "calibration" not in summary and summary["filter_gated"] == {}


# -- the overlay -------------------------------------------------------------------------------
def _drp(pd=0.9, *, unc=None, predicted=False, comps=None, source=DRPSource.POSE) -> DRP:
    return DRP(1.0, 1.0, 320.0, 240.0, pd, DRPSource.BOTH, source, W, H, None, comps, predicted,
               unc)


def test_the_overlay_words_for_the_filter_the_calibration_and_the_stability_test():
    from adroc.viz.plus import CalibrationView, components_text, pd_text, stability_waits

    plain = _drp()
    assert pd_text(plain) == "PD 0.90 (pose)"  # the paper's line, unchanged
    assert components_text(plain) is None
    unc = DRPUncertainty(12.0, 9.0, 0.034)
    assert pd_text(_drp(unc=unc, predicted=True)) == "PD 0.90 +/- 0.03 (pose predicted)"
    comps = PDComponents(0.78, 1.0, 0.81, 1.0, True)
    assert components_text(_drp(comps=comps)) == "box PD 0.78 cal | pose PD 0.81"
    assert components_text(_drp(comps=PDComponents(1.04, 1.0, None, None))) == \
        "box PD 1.04 | pose PD -"
    assert CalibrationView(7, 15, None).text() == "box cal 7/15 pairs: box PD uncalibrated"
    assert CalibrationView(20, 15, 1.9996).text() == \
        "box cal ratio 2.00 (20 pairs): box PD calibrated"
    plus = load_preset("adroc-plus").state_machine.stability
    assert stability_waits(_drp(0.95, unc=unc), plus) == ()
    uncal = _drp(0.8, source=DRPSource.BOX, comps=PDComponents(0.8, 1.0, None, None, False))
    assert stability_waits(uncal, plus) == ("PD", "calibrated box")
    frontal = plus.__class__(require_frontal=True)
    turned = _drp(0.95, comps=PDComponents(0.9, 1.0, 0.95, 1.0, True, 1.3))
    assert stability_waits(turned, frontal) == ("frontal diver",)  # not "calibrated box"
    assert stability_waits(turned, plus) == ()  # require_frontal off
    filtered = plus.__class__(policy="filtered")
    assert stability_waits(_drp(0.95, unc=DRPUncertainty(40.0, 9.0, 0.08)), filtered) == \
        ("std x", "std PD")  # 40 px of 640 > 0.04, 0.08 > 0.05
    assert stability_waits(_drp(0.95), filtered) == ("filter",)


def test_the_overlay_draws_the_std_ellipse_and_a_prediction_in_orange():
    from adroc.viz.video import draw_overlay

    image = np.zeros((H, W, 3), np.uint8)
    unc = DRPUncertainty(30.0, 20.0, 0.03)
    with_std = draw_overlay(image, drp=_drp(unc=unc))
    plain = draw_overlay(image, drp=_drp())
    # The ellipse (anti-aliased, in its light green) 30 px right of and 20 px above the target.
    for y, x in ((240, 350), (220, 320)):
        b, g, r = (int(v) for v in with_std[y, x])
        assert g > 150 and b == r and abs(g / b - 255 / 120) < 0.2, (y, x, b, g, r)
        assert tuple(plain[y, x]) == (0, 0, 0)
    # The DRP circle (radius 0.9 * 0.1 * 640 = 57.6 px) in green, predicted in orange.
    assert tuple(plain[240, 320 + 58]) == (0, 255, 0)
    assert tuple(draw_overlay(image, drp=_drp(predicted=True))[240, 320 + 58]) == (0, 140, 255)


def test_an_adroc_plus_replay_gives_the_overlay_the_calibration_and_the_stability_note(tmp_path):
    from adroc.replay.plus import PlusTally
    from adroc.replay.video import _plus_overlay
    from adroc.viz.plus import CalibrationView
    from adroc.viz.video import draw_overlay

    untracked = load_preset("adroc-plus").replace(**{"targeting.policy": "single"})  # as above
    pipe = Pipeline(untracked, Det(), Pose(), replay=True)
    image = np.zeros((H, W, 3), np.uint8)
    results = [pipe.process(k / 30.0, image) for k in range(20)]
    extra = _plus_overlay(pipe, results[-1], PlusTally(pipe.adroc))
    assert extra["calibration"] == CalibrationView(7, 15, None)  # 15 + 10 Hz: a pair each 0.1 s
    # The target point (200, 172) is 0.19 and 0.14 off centre; PD 0.89 is 0.11 short.
    assert results[-1].drp is not None and results[-1].drp.pd_source is DRPSource.POSE
    assert extra["stability_note"] == "stable: waiting for yaw, pitch, PD"
    drawn = draw_overlay(image, drp=results[-1].drp, state=results[-1].state, **extra)
    bare = draw_overlay(image, drp=results[-1].drp, state=results[-1].state)
    assert (drawn[100:200, :300] != bare[100:200, :300]).any()  # the extra text lines
    # The paper preset gives the overlay nothing more.
    paper = Pipeline(load_preset("paper"), Det(), Pose(), replay=True)
    assert _plus_overlay(paper, paper.process(0.0, image), None) == {}
    # And a written video of an adroc-plus run is a video.
    summary, _ = _plus_run(tmp_path, write_video=True)
    assert summary["video"] is not None and (tmp_path / "annotated.mp4").stat().st_size > 0


@pytest.mark.slow
def test_adroc_video_with_blazepose_and_a_darknet_box_shows_adroc_plus(tmp_path, capsys):
    pytest.importorskip("mediapipe")
    import json

    from perception_helpers import letterbox_by_hand, tiny_darknet
    from test_perception_cli import _approach_video

    from adroc.cli import main

    video = _approach_video(tmp_path / "approach.mp4", frames=45)
    cfg, weights, _ = tiny_darknet(tmp_path, letterbox_by_hand((230.0, 60.0, 430.0, 470.0),
                                                               W, H))
    tables = {}
    for preset in ("paper", "adroc-plus"):
        out = tmp_path / preset
        assert main(["video", str(video), "--out", str(out), "--detector", "darknet", "--cfg",
                     str(cfg), "--weights", str(weights), "--replay", "--preset", preset,
                     "--json"]) == 0
        summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        tables[preset] = (summary, _table(out))
    paper, plus = tables["paper"], tables["adroc-plus"]
    assert tuple(paper[1][0]) == CSV_COLUMNS and "filter_gated" not in paper[0]
    assert tuple(plus[1][0]) == (*CSV_COLUMNS, *PLUS_COLUMNS)
    rows = plus[1]
    # The first DRP waits for the tracker to confirm the diver (3 detector hits); then every
    # frame has one.
    first = next(i for i, r in enumerate(rows) if r["drp_pd_std"])
    assert first < 10  # of 45 frames
    assert all(r["drp_pd_std"] and r["calibration_pairs"].isdigit() for r in rows[first:])
    # BlazePose's shoulders and the 200 px box pair up at every pose frame the box is fresh.
    assert int(rows[-1]["calibration_pairs"]) >= 10
    assert plus[0]["calibration"]["rejections"].keys() <= {"pair_gated", "pair_out_of_bounds"}
    assert set(plus[0]["filter_gated"]) <= {"target_gated", "box_pd_gated", "pose_pd_gated",
                                            "filter_restarted", "restart_pd_far"}
    assert plus[0]["video"] is not None
