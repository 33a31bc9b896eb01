"""Darknet -> ONNX conversion: ONNX Runtime must find what OpenCV's Darknet importer finds."""

from __future__ import annotations

import numpy as np
import pytest
from perception_helpers import astronaut, letterbox_by_hand, tiny_darknet

pytest.importorskip("cv2")
pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")

from adroc.errors import InputError  # noqa: E402
from adroc.perception.config import DetectorConfig  # noqa: E402
from adroc.perception.darknet import DarknetDetector  # noqa: E402
from adroc.perception.darknet_onnx import convert  # noqa: E402
from adroc.perception.synthetic import write_random_network  # noqa: E402
from adroc.perception.yolo_onnx import OnnxDetector  # noqa: E402


def _pair(cfg, weights, onnx_path, **kw):
    darknet = DarknetDetector(DetectorConfig(cfg_path=str(cfg), weights_path=str(weights), **kw))
    onnx = OnnxDetector(DetectorConfig(backend="onnx", model_path=str(onnx_path), **kw))
    darknet.setup()
    onnx.setup()
    return darknet, onnx


def test_converted_tiny_network_decodes_the_same_known_box(tmp_path):
    expected = (20.0, 10.0, 70.0, 55.0)
    cfg, weights, _ = tiny_darknet(tmp_path, letterbox_by_hand(expected, 100, 64))
    path = convert(cfg, weights, tmp_path / "tiny.onnx")
    _, onnx = _pair(cfg, weights, path)
    assert onnx.layout == "v5" and onnx.names == ("diver",)
    (box,) = onnx.detect(np.zeros((64, 100, 3), np.uint8))
    assert np.allclose((box.x_min, box.y_min, box.x_max, box.y_max), expected, atol=1.0)


def test_converted_yolov4_tiny_gives_opencvs_detections_on_a_real_photo(tmp_path):
    cfg, weights = write_random_network(tmp_path, classes=1, size_px=320, seed=3)
    path = convert(cfg, weights, tmp_path / "y.onnx")
    darknet, onnx = _pair(cfg, weights, path, class_filter="", confidence_threshold=0.3)
    # Exactly the network's size, so neither backend resizes or pads (their pad greys differ).
    image = np.ascontiguousarray(astronaut()[100:420, 100:420])
    a, b = darknet.detect(image), onnx.detect(image)
    assert len(a) == len(b) > 0
    for x, y in zip(a, b, strict=True):
        assert np.allclose((x.x_min, x.y_min, x.x_max, x.y_max),
                           (y.x_min, y.y_min, y.x_max, y.y_max), atol=0.05)
        assert x.confidence == pytest.approx(y.confidence, abs=1e-4)


def test_conversion_refuses_a_truncated_weights_file(tmp_path):
    cfg, weights, _ = tiny_darknet(tmp_path, (10, 10, 40, 40))
    weights.write_bytes(weights.read_bytes()[:-4])
    with pytest.raises(InputError, match="truncated"):
        convert(cfg, weights, tmp_path / "x.onnx")
