"""With a targeting policy the pipeline draws, crops on and reports the target's box."""

from __future__ import annotations

import numpy as np
import pytest
from perception_helpers import FixedBoxes, HintRecordingPose

from adroc.config import load_preset
from adroc.replay.pipeline import Pipeline
from adroc.types import BoundingBox

W, H = 640, 480
NEAR = BoundingBox(100.0, 100.0, 260.0, 420.0, 0.6, "diver")  # wider: the closer diver
FAR = BoundingBox(400.0, 150.0, 480.0, 310.0, 0.95, "diver")  # what "single" would take
BOTH = (FAR, NEAR)


@pytest.mark.parametrize("replay", [False, True])
def test_the_closest_policy_draws_and_crops_on_the_near_diver_and_lists_both_tracks(replay):
    config = load_preset("paper").replace(**{"targeting.policy": "closest"})
    pose = HintRecordingPose()
    pipe = Pipeline(config, FixedBoxes(BOTH), pose, replay=replay, detector_rate_hz=30.0,
                    pose_rate_hz=30.0)
    image = np.zeros((H, W, 3), np.uint8)
    results = [pipe.process(k / 30.0, image) for k in range(8)]
    assert all(r.last_box is None and r.tracks == () for r in results[:2])  # 3 hits to confirm
    last = results[-1]
    # Ids in order of creation (FAR comes first in each output): NEAR is track 2.
    assert last.last_box == BoundingBox(*_corners(NEAR), 0.6, "diver", 2)
    assert [(v.track_id, v.is_target) for v in last.tracks] == [(1, False), (2, True)]
    assert last.drp is not None and last.drp.track_id == 2
    assert pose.hints[-1] == last.last_box  # the pose is cropped on the target, not on FAR
    # "single" (the default) takes the most confident box instead, untracked.
    single = Pipeline(load_preset("paper"), FixedBoxes(BOTH), None, replay=replay,
                      detector_rate_hz=30.0)
    r = [single.process(k / 30.0, image) for k in range(3)][-1]
    assert r.last_box == FAR and r.tracks == ()


def _corners(b: BoundingBox) -> tuple[float, float, float, float]:
    return b.x_min, b.y_min, b.x_max, b.y_max


def test_the_overlay_draws_the_other_tracks_in_grey():
    pytest.importorskip("cv2")
    from adroc.core.targeting import TrackView
    from adroc.viz.video import draw_overlay

    image = np.zeros((H, W, 3), np.uint8)
    views = [TrackView(1, NEAR, True), TrackView(2, FAR, False)]
    out = draw_overlay(image, drp=None, box=NEAR, tracks=views)
    assert tuple(out[200, 400]) == (160, 160, 160)  # FAR's left edge, in the track colour
    plain = draw_overlay(image, drp=None, box=NEAR)
    assert tuple(plain[200, 400]) == (0, 0, 0)


def test_a_video_run_reports_the_target_and_its_changes(tmp_path):
    pytest.importorskip("cv2")
    from adroc.perception.sources import FrameSource, RawFrame
    from adroc.replay.video import run_video

    image = np.zeros((H, W, 3), np.uint8)
    frames = [RawFrame(k, k / 30.0, image) for k in range(8)]
    source = FrameSource("constructed", 30.0, iter(frames))
    config = load_preset("paper").replace(**{"targeting.policy": "largest"})
    pipe = Pipeline(config, FixedBoxes(BOTH), None, replay=True, detector_rate_hz=30.0)
    summary = run_video(source, pipe, tmp_path)
    assert summary["target_changes"] == [
        {"time_s": round(2 / 30.0, 4), "from_id": None, "to_id": 2, "reason": "acquired"}
    ]
    assert summary["target_switches"] == 0
    assert (tmp_path / "annotated.mp4").stat().st_size > 0
    one = FrameSource("constructed", 30.0, iter(frames[:1]))
    plain = run_video(one, Pipeline(load_preset("paper"), FixedBoxes(BOTH), None),
                      tmp_path / "plain")
    assert "target_changes" not in plain
