"""The perception worker: the image callback never waits for perception; a full queue drops
the oldest image and counts it; results come back in stamp order."""

from __future__ import annotations

import threading

import numpy as np
import pytest

pytest.importorskip("cv2")

import ros2_helpers  # noqa: E402, F401  (puts tests/perception on the path)
from perception_helpers import letterbox_by_hand, tiny_darknet  # noqa: E402

from adroc.bridges.ros2.worker import PerceptionWorker  # noqa: E402
from adroc.config import load_preset  # noqa: E402
from adroc.config.perception import DetectorConfig  # noqa: E402
from adroc.perception.registry import make_detector  # noqa: E402
from adroc.replay.pipeline import Pipeline  # noqa: E402


def test_a_busy_pipeline_never_blocks_submit_and_a_full_queue_drops_the_oldest(tmp_path):
    cfg, weights, _ = tiny_darknet(tmp_path, letterbox_by_hand((100, 40, 220, 200), 320, 240))
    detector = make_detector(DetectorConfig(cfg_path=str(cfg), weights_path=str(weights),
                                            class_filter=""))
    detector.setup()
    config = load_preset("paper")
    release, first_started = threading.Event(), threading.Event()
    done: list[tuple[float, int | None]] = []
    finished = threading.Event()

    def on_result(stamp_s, image, result, arrived_s):
        first_started.set()
        release.wait(10.0)  # the first image takes "long": everything else queues behind it
        done.append((stamp_s, None if result.boxes is None else len(result.boxes)))
        if len(done) == 4:
            finished.set()

    worker = PerceptionWorker(lambda: Pipeline(config, detector, None), on_result, queue_size=3)
    try:
        image = np.full((240, 320, 3), 90, np.uint8)
        worker.submit(0.0, image)
        assert first_started.wait(10.0)
        for i in range(1, 10):
            worker.submit(i / 15, image)  # returns at once although perception is busy
        assert worker.stats.frames_dropped == 6 and not worker.idle()
        release.set()
        assert finished.wait(10.0)
    finally:
        worker.close()
        detector.shutdown()
    assert [t for t, _ in done] == [0.0, 7 / 15, 8 / 15, 9 / 15]
    assert done[0][1] == 1  # the detector ran (15 Hz slots: every one of these frames is due)
    assert worker.stats.frames_in == 10 and worker.stats.frames_done == 4
