"""Darknet cfg parsing, the weights size check, and the OpenCV backend's decoding."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from perception_helpers import NET_PX, letterbox_by_hand, tiny_darknet

from adroc.errors import InputError
from adroc.perception.config import DetectorConfig
from adroc.perception.darknet_cfg import analyse_cfg, check_weights, weights_header_bytes
from adroc.perception.synthetic import write_weights, yolov4_tiny_cfg


def _cfg(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "net.cfg"
    p.write_text(text, encoding="utf-8")
    return p


def test_yolov4_tiny_parameter_count_matches_the_published_weights_file_size(tmp_path):
    # The public 80-class yolov4-tiny.weights is 24,251,276 bytes: 20 header bytes + 4 per float.
    net = analyse_cfg(_cfg(tmp_path, yolov4_tiny_cfg(classes=80, size_px=416)))
    assert net.parameter_count == 6_062_814
    assert 20 + 4 * net.parameter_count == 24_251_276
    assert (net.width_px, net.height_px, net.classes) == (416, 416, 80)


def test_conv_with_and_without_batch_norm_and_connected_layers_are_counted_by_hand(tmp_path):
    text = """[net]
width=8
height=8
channels=3
[convolutional]
batch_normalize=1
filters=4
size=3
stride=2
pad=1
activation=leaky
[convolutional]
filters=2
size=1
stride=1
activation=linear
[route]
layers=-1,-2
[connected]
output=5
activation=linear
[connected]
batch_normalize=1
output=3
"""
    net = analyse_cfg(_cfg(tmp_path, text))
    conv_bn = 4 * 3 * 9 + 4 + 3 * 4  # weights, biases, scales/means/variances
    conv = 2 * 4 * 1 + 2
    # The route joins 4 + 2 channels at 4x4, so the first connected layer sees 6 * 16 inputs.
    fc1 = 5 * 96 + 5
    fc2 = 3 * 5 + 3 + 3 * 3
    assert net.parameter_count == conv_bn + conv + fc1 + fc2
    assert net.classes == 0


def test_grouped_route_halves_the_channels_of_the_next_convolution(tmp_path):
    text = """[net]
width=8
height=8
channels=3
[convolutional]
filters=8
size=1
[route]
layers=-1
groups=2
group_id=1
[convolutional]
filters=1
size=1
"""
    net = analyse_cfg(_cfg(tmp_path, text))
    assert net.parameter_count == (8 * 3 + 8) + (1 * 4 + 1)


@pytest.mark.parametrize(("major", "minor", "header"), [(0, 2, 20), (0, 1, 16), (1, 0, 20)])
def test_weights_header_holds_seen_as_int64_from_version_0_2(major, minor, header):
    assert weights_header_bytes(struct.pack("<3i", major, minor, 0)) == header


def test_truncated_weights_file_is_an_error_naming_both_files_and_the_shortfall(tmp_path):
    cfg, weights, count = tiny_darknet(tmp_path, (10, 10, 30, 40))
    data = weights.read_bytes()
    short = tmp_path / "short.weights"
    short.write_bytes(data[:-40])
    net = analyse_cfg(cfg)
    assert net.parameter_count == count
    assert check_weights(net, weights) == len(data)
    with pytest.raises(InputError, match=r"short\.weights.*truncated: 40 bytes \(10 parameters\)"):
        check_weights(net, short)


def test_weights_of_another_network_are_rejected_as_a_mismatched_pair(tmp_path):
    cfg, _, count = tiny_darknet(tmp_path, (10, 10, 30, 40))
    other = tmp_path / "other.weights"
    write_weights(other, np.zeros(count + 7, np.float32))
    with pytest.raises(InputError, match=r"28 bytes longer .*wrong cfg/weights pair"):
        check_weights(analyse_cfg(cfg), other)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("width=3\n", "expected '\\[section\\]' or 'key=value'"),
        ("[convolutional]\nfilters=3\n", "first section must be \\[net\\]"),
        ("[net]\nwidth=abc\n", "width='abc' is not an integer"),
        ("[net]\n[route]\nlayers=-3\n", "layer -3 does not exist"),
        ("[net]\n[lstm]\noutput=3\n", "\\[lstm\\] .* not supported"),
        ("[net]\n[convolutional\n", "malformed section header"),
    ],
)
def test_malformed_cfg_is_an_error_naming_the_file_and_the_problem(tmp_path, text, message):
    with pytest.raises(InputError, match=message) as info:
        analyse_cfg(_cfg(tmp_path, text))
    assert "net.cfg" in str(info.value)


def test_missing_cfg_file_is_an_error_naming_it(tmp_path):
    with pytest.raises(InputError, match="nope.cfg"):
        analyse_cfg(tmp_path / "nope.cfg")


# -- the OpenCV backend ------------------------------------------------------------------
def _detector(cfg: Path, weights: Path, **kw) -> object:
    pytest.importorskip("cv2")
    from adroc.perception.darknet import DarknetDetector

    det = DarknetDetector(DetectorConfig(cfg_path=str(cfg), weights_path=str(weights), **kw))
    det.setup()
    return det


@pytest.mark.parametrize(("image_w", "image_h"), [(200, 120), (90, 170), (333, 97)])
def test_generated_network_outputs_its_known_box_to_a_pixel_through_letterboxing(
    tmp_path, image_w, image_h
):
    expected = (0.2 * image_w, 0.15 * image_h, 0.7 * image_w, 0.9 * image_h)
    net_box = letterbox_by_hand(expected, image_w, image_h)
    cfg, weights, _ = tiny_darknet(tmp_path, net_box, objectness=0.95, class_probs=(0.9,))
    det = _detector(cfg, weights)
    rng = np.random.default_rng(1)
    image = rng.integers(0, 255, (image_h, image_w, 3), dtype=np.uint8)
    (box,) = det.detect(image)
    assert box.label == "diver"  # one-class network, no .names file
    assert box.confidence == pytest.approx(0.95 * 0.9, abs=1e-4)  # objectness x class prob
    got = (box.x_min, box.y_min, box.x_max, box.y_max)
    assert np.allclose(got, expected, atol=1.0), (got, expected)
    det.shutdown()


def test_class_filter_and_names_file_choose_which_classes_are_kept(tmp_path):
    net_box = letterbox_by_hand((20, 20, 60, 50), 100, 80)
    cfg, weights, _ = tiny_darknet(tmp_path, net_box, class_probs=(0.9, 0.8))
    names = tmp_path / "coco.names"
    names.write_text("person\nscuba diver\n", encoding="utf-8")
    image = np.zeros((80, 100, 3), np.uint8)
    (box,) = _detector(cfg, weights, names_path=str(names)).detect(image)
    assert box.label == "scuba diver"  # 'diver' is contained, as in the released code
    (box,) = _detector(cfg, weights, names_path=str(names), class_filter="person").detect(image)
    assert box.label == "person"
    assert _detector(cfg, weights, names_path=str(names), class_filter="fish").detect(image) == ()


def test_boxes_under_the_confidence_threshold_are_dropped(tmp_path):
    cfg, weights, _ = tiny_darknet(tmp_path, (10, 10, 40, 40), objectness=0.5, class_probs=(0.5,))
    image = np.zeros((NET_PX, NET_PX, 3), np.uint8)
    (box,) = _detector(cfg, weights, confidence_threshold=0.2).detect(image)
    assert box.confidence == pytest.approx(0.25, abs=1e-4)
    assert _detector(cfg, weights, confidence_threshold=0.3).detect(image) == ()


def test_setup_refuses_a_truncated_weights_file_before_opencv_sees_it(tmp_path):
    cfg, weights, _ = tiny_darknet(tmp_path, (10, 10, 40, 40))
    weights.write_bytes(weights.read_bytes()[:-4])
    with pytest.raises(InputError, match="tiny.weights.*truncated"):
        _detector(cfg, weights)


@pytest.mark.parametrize("which", ["cfg", "weights"])
def test_setup_names_a_missing_file_and_the_flag_to_fix_it(tmp_path, which):
    cfg, weights, _ = tiny_darknet(tmp_path, (10, 10, 40, 40))
    (cfg if which == "cfg" else weights).unlink()
    pytest.importorskip("cv2")
    with pytest.raises(InputError, match=f"tiny.{which}' does not exist"):
        _detector(cfg, weights)
    from adroc.perception.darknet import DarknetDetector

    paths = {"cfg_path": str(cfg), "weights_path": str(weights), f"{which}_path": None}
    with pytest.raises(InputError, match=f"needs a file: pass --{which}"):
        DarknetDetector(DetectorConfig(**paths)).setup()
