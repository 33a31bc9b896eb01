"""Builders shared by the perception tests: tiny Darknet and ONNX networks, real photos."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adroc.perception.synthetic import write_weights

NET_PX = 64
ANCHOR_PX = 16.0


def logit(p: float) -> float:
    return float(np.log(p / (1.0 - p)))


def letterbox_by_hand(box, image_w: int, image_h: int, net_px: int = NET_PX):
    """Map a box (x0, y0, x1, y1) from the image into a centred, aspect-keeping letterbox.

    Written out independently of adroc.perception.yolo.letterbox: scale to fit,
    round the resized size, split the padding evenly (floor on the top/left).
    """
    scale = min(net_px / image_w, net_px / image_h)
    new_w, new_h = round(image_w * scale), round(image_h * scale)
    pad_x, pad_y = (net_px - new_w) // 2, (net_px - new_h) // 2
    sx, sy = new_w / image_w, new_h / image_h
    x0, y0, x1, y1 = box
    return (x0 * sx + pad_x, y0 * sy + pad_y, x1 * sx + pad_x, y1 * sy + pad_y)


TINY_CFG = """[net]
width={net}
height={net}
channels=3

# An ordinary batch-normalised layer, so the weights file has every kind of block.
[convolutional]
batch_normalize=1
filters=4
size=3
stride=2
pad=1
activation=leaky

[maxpool]
size=2
stride=2

# 1x1 output grid: this layer's weights are zero, so its output is its biases.
[convolutional]
filters={head}
size=1
stride={stride}
pad=0
activation=linear

[yolo]
mask=0
anchors={anchor:g},{anchor:g}
classes={classes}
num=1
"""


def tiny_darknet(directory: Path, net_box, *, objectness: float = 0.95,
                 class_probs=(0.9,), seed: int = 0) -> tuple[Path, Path, int]:
    """A one-cell YOLO network that outputs ``net_box`` (x0, y0, x1, y1 in network pixels).

    Returns the cfg path, the weights path and the number of parameters.
    """
    classes = len(class_probs)
    head = 5 + classes
    cfg = directory / "tiny.cfg"
    cfg.write_text(TINY_CFG.format(net=NET_PX, head=head, stride=NET_PX // 4, anchor=ANCHOR_PX,
                                   classes=classes), encoding="utf-8")
    rng = np.random.default_rng(seed)
    conv1 = np.concatenate([rng.normal(0, 0.1, 4), np.ones(4), np.zeros(4), np.ones(4),
                            rng.normal(0, 0.1, 4 * 3 * 3 * 3)])
    x0, y0, x1, y1 = net_box
    cx, cy, w, h = (x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0
    biases = [logit(cx / NET_PX), logit(cy / NET_PX), np.log(w / ANCHOR_PX), np.log(h / ANCHOR_PX),
              logit(objectness)] + [logit(p) for p in class_probs]
    conv2 = np.concatenate([np.array(biases), np.zeros(head * 4)])
    params = np.concatenate([conv1, conv2])
    weights = directory / "tiny.weights"
    write_weights(weights, params)
    return cfg, weights, params.size


def constant_onnx(path: Path, output: np.ndarray, *, input_hw=(NET_PX, NET_PX),
                  names: dict[int, str] | None = None, dynamic_output: bool = False) -> Path:
    """An ONNX graph image -> ``output`` (a constant; the image is used, times zero)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    h, w = input_hw
    const = numpy_helper.from_array(output.astype(np.float32), name="C")
    zero = numpy_helper.from_array(np.zeros((), np.float32), name="Z")
    nodes = [
        helper.make_node("ReduceMean", ["images"], ["m"], keepdims=0),
        helper.make_node("Mul", ["m", "Z"], ["m0"]),
        helper.make_node("Add", ["C", "m0"], ["output0"]),
    ]
    out_shape = [None] * output.ndim if dynamic_output else list(output.shape)
    graph = helper.make_graph(
        nodes, "constant",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, h, w])],
        [helper.make_tensor_value_info("output0", TensorProto.FLOAT, out_shape)],
        initializer=[const, zero],
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8
    if names is not None:
        helper.set_model_props(model, {"names": repr(names)})
    onnx.checker.check_model(model)
    onnx.save(model, str(path))
    return path


def astronaut() -> np.ndarray:
    from skimage.data import astronaut as load

    return np.ascontiguousarray(load())


def grace_hopper() -> np.ndarray:
    import cv2
    from matplotlib import cbook

    with cbook.get_sample_data("grace_hopper.jpg") as fh:
        data = np.frombuffer(fh.read(), np.uint8)
    bgr = cv2.imdecode(data, cv2.IMREAD_COLOR)
    return np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))


class FixedBoxes:
    """A detector that returns the same boxes for every image."""

    name = "fake"

    def __init__(self, boxes):
        self.boxes = tuple(boxes)

    def setup(self) -> None: ...
    def shutdown(self) -> None: ...

    def detect(self, image):
        return self.boxes


class HintRecordingPose:
    """A pose estimator that finds no one and records the crop hint (box) it was given."""

    name = "fake"

    def __init__(self) -> None:
        self.hints = []

    def setup(self) -> None: ...
    def shutdown(self) -> None: ...

    def estimate(self, image, box=None):
        self.hints.append(box)
        return ()
