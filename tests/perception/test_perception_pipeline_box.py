"""The pipeline draws (and crops the pose with) the box the estimator uses, no other."""

from __future__ import annotations

import numpy as np
import pytest
from perception_helpers import FixedBoxes, HintRecordingPose

from adroc.config import load_preset
from adroc.replay.pipeline import Pipeline
from adroc.types import BoundingBox

W, H = 640, 480
LOW = BoundingBox(100.0, 50.0, 300.0, 400.0, 0.3, "diver")  # under min_box_confidence
OTHER = BoundingBox(200.0, 60.0, 260.0, 300.0, 0.95, "scuba_diver")  # not an exact match
USED = BoundingBox(500.0, 100.0, 700.0, 300.0, 0.6, "diver")  # partly outside: clipped
INVERTED = BoundingBox(300.0, 50.0, 100.0, 400.0, 0.99, "diver")  # invalid: counted once


def _config():
    return load_preset("paper").replace(
        **{"drp.label_match": "exact", "drp.min_box_confidence": 0.5}
    )


@pytest.mark.parametrize("replay", [False, True])
def test_last_box_is_the_estimators_box_under_exact_labels_and_a_confidence_floor(replay):
    pose = HintRecordingPose()
    pipe = Pipeline(_config(), FixedBoxes((LOW, OTHER, INVERTED, USED)), pose, replay=replay,
                    detector_rate_hz=30.0, pose_rate_hz=30.0)
    image = np.zeros((H, W, 3), np.uint8)
    results = [pipe.process(k / 30.0, image) for k in range(4)]
    clipped = BoundingBox(500.0, 100.0, 640.0, 300.0, 0.6, "diver")
    for r in results:
        assert r.last_box == clipped
        # The estimator's DRP comes from that same box (box only: no shoulders).
        assert r.drp is not None
        assert (r.drp.target_x_px, r.drp.target_y_px) == clipped.center_px
        assert r.drp.pseudo_distance == pytest.approx(
            clipped.width_px / (W * pipe.config.drp.box_target_ratio)
        )
    # The pose crop got it too.
    assert pose.hints == [clipped] * 4
    # The pipeline's own choice counts nothing: the estimator counted each invalid box once.
    assert pipe.estimator.rejections.counts == {"box_inverted_or_empty": 4}


def test_no_last_box_when_the_estimator_rejects_every_box():
    pipe = Pipeline(_config(), FixedBoxes((LOW, OTHER)), None)
    r = pipe.process(0.0, np.zeros((H, W, 3), np.uint8))
    assert r.boxes == (LOW, OTHER)
    assert r.last_box is None and r.drp is None


@pytest.mark.parametrize("inclusive", [True, False])
def test_what_is_drawn_ages_by_the_estimators_own_rule(inclusive):
    # An observation exactly observation_timeout_s old: used (and drawn) only when inclusive
    # (released-code: not); the overlay followed the inclusive rule whatever the preset said.
    config = load_preset("paper").replace(**{"drp.timeout_inclusive": inclusive})
    pipe = Pipeline(config, FixedBoxes(()), None)
    timeout_s = config.drp.observation_timeout_s
    assert pipe._fresh((0.0, USED), timeout_s) is inclusive
    assert pipe._fresh((0.0, USED), timeout_s / 2)
