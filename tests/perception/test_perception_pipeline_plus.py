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
from adroc.types import DRP, BoundingBox, DRPSource, DRPUncertainty, Keypoint, PDComponents, Shoulders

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
        self.frame = 0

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
))  # fmt: skip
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
    ])  # fmt: skip
