"""ONNX backends on tiny generated graphs of each supported layout, and their errors."""

from __future__ import annotations

import numpy as np
import pytest
from perception_helpers import constant_onnx, letterbox_by_hand

pytest.importorskip("onnx")
pytest.importorskip("onnxruntime")

from adroc.errors import InputError  # noqa: E402
from adroc.perception.config import DetectorConfig, PoseConfig  # noqa: E402
from adroc.perception.registry import make_detector, make_pose_estimator  # noqa: E402

IMAGE_W, IMAGE_H = 150, 90  # non-square, so the letterbox pads top and bottom
DIVER = (30.0, 12.0, 100.0, 80.0)  # the box the graphs must produce, in image pixels
N = 8


def _cxcywh(box):
    x0, y0, x1, y1 = letterbox_by_hand(box, IMAGE_W, IMAGE_H)
    return [(x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0]


def _image():
    return np.random.default_rng(0).integers(0, 255, (IMAGE_H, IMAGE_W, 3), dtype=np.uint8)


def _detector(path, **kw):
    det = make_detector(DetectorConfig(backend="onnx", model_path=str(path), **kw))
    det.setup()
    return det


def _v5_output():
    rows = np.zeros((N, 5 + 2), np.float32)
    rows[:, :4] = [32, 32, 10, 10]
    rows[:, 4] = 0.01  # background candidates
    rows[3, :4] = _cxcywh(DIVER)
    rows[3, 4:] = [0.9, 0.1, 0.8]  # objectness; p(person), p(diver)
    return rows[None]


def _v8_output():
    cols = np.zeros((4 + 2, N), np.float32)
    cols[:4, :] = np.array([[32, 32, 10, 10]], np.float32).T
    cols[:4, 5] = _cxcywh(DIVER)
    cols[4:, 5] = [0.05, 0.7]
    # A second, overlapping and weaker diver box that NMS must remove.
    shifted = (DIVER[0] + 2, DIVER[1] + 2, DIVER[2] + 2, DIVER[3] + 2)
    cols[:4, 6] = _cxcywh(shifted)
    cols[4:, 6] = [0.0, 0.6]
    return cols[None]


@pytest.mark.parametrize(("layout", "output", "score"), [("v5", _v5_output, 0.72),
                                                         ("v8", _v8_output, 0.7)])
def test_yolo_onnx_layout_decodes_to_its_known_box_to_a_pixel(tmp_path, layout, output, score):
    path = constant_onnx(tmp_path / f"{layout}.onnx", output(), names={0: "person", 1: "diver"})
    det = _detector(path)
    assert det.layout == layout
    (box,) = det.detect(_image())
    assert box.label == "diver"
    assert box.confidence == pytest.approx(score, abs=1e-5)
    assert np.allclose((box.x_min, box.y_min, box.x_max, box.y_max), DIVER, atol=1.0)


def test_layout_of_a_dynamic_output_is_decided_on_the_first_frame(tmp_path):
    path = constant_onnx(tmp_path / "dyn.onnx", _v8_output(), names={0: "person", 1: "diver"},
                         dynamic_output=True)
    det = _detector(path)
    (box,) = det.detect(_image())
    assert det.layout == "v8" and box.label == "diver"


def test_class_names_file_overrides_the_models_metadata(tmp_path):
    path = constant_onnx(tmp_path / "v5.onnx", _v5_output(), names={0: "person", 1: "diver"})
    names = tmp_path / "names.txt"
    names.write_text("diver\nfish\n", encoding="utf-8")
    (box,) = _detector(path, names_path=str(names), class_filter="").detect(_image())
    assert box.label == "fish" and box.confidence == pytest.approx(0.72, abs=1e-5)


@pytest.mark.parametrize(
    ("output", "message"),
    [
        (np.zeros((1, 4, 3), np.float32), r"\[1, 4, 3\] fits neither YOLO layout"),
        (np.zeros((1, N, 5), np.float32), r"\[1, 8, 5\] fits neither YOLO layout"),
        (np.zeros((1, N), np.float32), "expected a YOLO layout of rank 3"),
    ],
)
def test_onnx_detector_of_the_wrong_layout_is_an_error_naming_file_and_shape(
    tmp_path, output, message
):
    path = constant_onnx(tmp_path / "bad.onnx", output)
    with pytest.raises(InputError, match=message) as info:
        _detector(path)
    assert "bad.onnx" in str(info.value)


@pytest.mark.parametrize(("layout", "shape"), [("v8", (1, 3, N)), ("v5", (1, N, 5))])
def test_a_forced_layout_that_does_not_fit_the_output_is_an_error(tmp_path, layout, shape):
    path = constant_onnx(tmp_path / "bad.onnx", np.zeros(shape, np.float32))
    with pytest.raises(InputError, match=f"does not fit the {layout} layout"):
        _detector(path, layout=layout)


def test_a_file_that_is_not_onnx_is_an_error_naming_it(tmp_path):
    path = tmp_path / "model.onnx"
    path.write_bytes(b"this is not a protobuf")
    with pytest.raises(InputError, match="model.onnx' is not a loadable ONNX model"):
        _detector(path)


def test_a_model_that_takes_one_channel_is_refused(tmp_path):
    import onnx
    from onnx import TensorProto, helper

    graph = helper.make_graph(
        [helper.make_node("Identity", ["images"], ["out"])], "g",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 1, 64, 64])],
        [helper.make_tensor_value_info("out", TensorProto.FLOAT, [1, 1, 64, 64])],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    onnx.save(model, str(tmp_path / "gray.onnx"))
    with pytest.raises(InputError, match="takes 1 channels"):
        _detector(tmp_path / "gray.onnx")


# -- pose -------------------------------------------------------------------------------------
LEFT, RIGHT = (88.0, 30.0), (52.0, 33.0)  # the person's left shoulder is on the image's right


def _pose_output():
    cols = np.zeros((56, N), np.float32)
    cols[:4, :] = np.array([[32, 32, 10, 10]], np.float32).T
    cols[4, :] = 0.01
    cols[:4, 2] = _cxcywh((40, 10, 110, 88))
    cols[4, 2] = 0.88
    kps = np.zeros((17, 3), np.float32)
    for k, (x, y) in ((5, LEFT), (6, RIGHT)):
        x0, y0, _, _ = letterbox_by_hand((x, y, x, y), IMAGE_W, IMAGE_H)
        kps[k] = [x0, y0, 0.93 if k == 5 else 0.81]
    kps[0] = [30, 20, 0.99]  # the nose must not be mistaken for a shoulder
    cols[5:, 2] = kps.reshape(-1)
    return cols[None]


def _pose(path, **kw):
    pose = make_pose_estimator(PoseConfig(backend="onnx", model_path=str(path), **kw))
    pose.setup()
    return pose


def test_yolo_pose_layout_gives_keypoints_5_and_6_as_the_shoulders(tmp_path):
    pose = _pose(constant_onnx(tmp_path / "pose.onnx", _pose_output()))
    (sh,) = pose.estimate(_image())
    assert (sh.left.x_px, sh.left.y_px) == pytest.approx(LEFT, abs=1.0)
    assert (sh.right.x_px, sh.right.y_px) == pytest.approx(RIGHT, abs=1.0)
    assert sh.left.confidence == pytest.approx(0.93, abs=1e-6)
    assert sh.right.confidence == pytest.approx(0.81, abs=1e-6)


def test_pose_on_a_crop_maps_the_shoulders_back_to_the_whole_image(tmp_path):
    from adroc.types import BoundingBox

    pose = _pose(constant_onnx(tmp_path / "pose.onnx", _pose_output()), crop_to_box=True,
                 crop_margin=0.0)
    # The graph's shoulders are in crop coordinates; the crop starts at (40, 20).
    big = np.zeros((IMAGE_H + 40, IMAGE_W + 60, 3), np.uint8)
    box = BoundingBox(40.0, 20.0, 40.0 + IMAGE_W, 20.0 + IMAGE_H, 0.9)
    (sh,) = pose.estimate(big, box)
    assert (sh.left.x_px, sh.left.y_px) == pytest.approx((LEFT[0] + 40, LEFT[1] + 20), abs=1.0)


def test_pose_model_with_the_wrong_number_of_channels_is_refused(tmp_path):
    path = constant_onnx(tmp_path / "pose17.onnx", np.zeros((1, 50, N), np.float32))
    with pytest.raises(InputError, match=r"pose17.onnx.*\[1, 50, 8\] is not the COCO-17 pose"):
        _pose(path)


def test_unknown_backend_names_the_available_ones():
    from adroc.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown detector backend 'yolo9000'.*darknet, onnx"):
        make_detector(DetectorConfig(backend="yolo9000"))
