"""Convert a Darknet YOLO (.cfg + .weights) to an ONNX model in the v5 layout.

So a user with the paper's Darknet files can also run them through ONNX
Runtime (``--detector onnx``), and so the benchmark can time ONNX Runtime on a
YOLOv4-tiny-sized network.  The graph ends in the YOLO decode that OpenCV's
region layer performs (sigmoid, grid offsets with ``scale_x_y``, anchors),
giving ``[1, N, 5 + C]``: cx, cy, w, h in network pixels, objectness and class
probabilities.  Batch normalisation is folded into the convolutions
(``scale / sqrt(variance + 1e-5)``, as AlexeyAB's Darknet computes it).

Supported layers: convolutional (linear, leaky, relu, logistic, mish),
maxpool, route (with groups), shortcut, upsample, yolo.  Needs ``onnx``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from adroc._optional import require
from adroc.errors import InputError
from adroc.perception.darknet_cfg import analyse_cfg, check_weights, weights_header_bytes

BN_EPSILON = 1e-5
LEAKY_SLOPE = 0.1


class _Graph:
    def __init__(self, helper: Any, numpy_helper: Any) -> None:
        self.h, self.nh = helper, numpy_helper
        self.nodes: list[Any] = []
        self.inits: list[Any] = []
        self._n = 0

    def name(self, stem: str) -> str:
        self._n += 1
        return f"{stem}_{self._n}"

    def const(self, value: np.ndarray, stem: str = "c") -> str:
        name = self.name(stem)
        self.inits.append(self.nh.from_array(np.asarray(value), name=name))
        return name

    def op(self, op: str, inputs: list[str], **attrs: Any) -> str:
        out = self.name(op.lower())
        self.nodes.append(self.h.make_node(op, inputs, [out], **attrs))
        return out

    def channels(self, x: str, start: int, end: int, axis: int = 1) -> str:
        return self.op("Slice", [x, self.const(np.array([start])), self.const(np.array([end])),
                                 self.const(np.array([axis]))])


def _activation(g: _Graph, x: str, act: str, where: str) -> str:
    if act == "linear":
        return x
    if act == "leaky":
        return g.op("LeakyRelu", [x], alpha=LEAKY_SLOPE)
    if act == "relu":
        return g.op("Relu", [x])
    if act == "logistic":
        return g.op("Sigmoid", [x])
    if act == "mish":
        return g.op("Mul", [x, g.op("Tanh", [g.op("Softplus", [x])])])
    raise InputError(f"{where}: activation {act!r} is not supported by the ONNX conversion")


def _yolo_decode(g: _Graph, x: str, sec: Any, path: Path, grid: tuple[int, int],
                 net_wh: tuple[int, int]) -> str:
    classes = sec.get_int("classes", 20, path)
    mask = sec.get_ints("mask", path)
    anchors = sec.get_ints("anchors", path)
    if sec.options.get("new_coords", "0").strip() not in ("0", ""):
        raise InputError(f"{path}: [yolo] at line {sec.line}: new_coords=1 is not supported")
    scale = float(sec.options.get("scale_x_y", "1"))
    a, gh, gw = len(mask), grid[0], grid[1]
    pairs = np.array(anchors, dtype=np.float32).reshape(-1, 2)[mask]  # (A, 2) w, h [px]
    t = g.op("Reshape", [x, g.const(np.array([1, a, 5 + classes, gh, gw], np.int64))])
    ys, xs = np.meshgrid(np.arange(gh, dtype=np.float32), np.arange(gw, dtype=np.float32),
                         indexing="ij")
    offsets = np.stack([xs, ys])[None, None]  # (1, 1, 2, gh, gw)
    stride = np.array([net_wh[0] / gw, net_wh[1] / gh], np.float32).reshape(1, 1, 2, 1, 1)
    xy = g.op("Sigmoid", [g.channels(t, 0, 2, axis=2)])
    xy = g.op("Add", [g.op("Mul", [xy, g.const(np.array(scale, np.float32))]),
                      g.const((offsets - (scale - 1) / 2).astype(np.float32))])
    xy = g.op("Mul", [xy, g.const(stride)])
    wh = g.op("Mul", [g.op("Exp", [g.channels(t, 2, 4, axis=2)]),
                      g.const(pairs.reshape(1, a, 2, 1, 1))])
    rest = g.op("Sigmoid", [g.channels(t, 4, 5 + classes, axis=2)])
    cat = g.op("Concat", [xy, wh, rest], axis=2)
    rows = g.op("Transpose", [cat], perm=[0, 1, 3, 4, 2])
    return g.op("Reshape", [rows, g.const(np.array([1, a * gh * gw, 5 + classes], np.int64))])


def darknet_to_onnx(cfg_path: str | Path, weights_path: str | Path, *, opset: int = 13) -> Any:
    """The ONNX ``ModelProto`` of a Darknet YOLO; its weights file is size-checked first."""
    onnx = require("onnx", "perception", "onnx")
    TensorProto, helper, numpy_helper = onnx.TensorProto, onnx.helper, onnx.numpy_helper
    net = analyse_cfg(cfg_path)
    check_weights(net, weights_path)
    raw = Path(weights_path).read_bytes()
    params = np.frombuffer(raw, dtype="<f4", offset=weights_header_bytes(raw[:12]))
    g = _Graph(helper, numpy_helper)
    x = "images"
    outs: list[str] = []  # output tensor of each layer
    heads: list[str] = []
    rows = 0
    pos = 0
    for i, layer in enumerate(net.layers):
        sec, kind, where = layer.section, layer.section.kind, f"{net.path}: [{layer.section.kind}]"
        p = net.path
        if kind in ("convolutional", "conv"):
            blocks: dict[str, np.ndarray] = {}
            for name, n in layer.blocks:
                blocks[name] = params[pos : pos + n].astype(np.float32)
                pos += n
            filters, size = sec.get_int("filters", 1, p), sec.get_int("size", 1, p)
            groups = max(1, sec.get_int("groups", 1, p))
            pad = sec.get_int("padding", size // 2 if sec.get_int("pad", 0, p) else 0, p)
            w = blocks["weights"].reshape(filters, layer.in_channels // groups, size, size)
            b = blocks["biases"]
            if "scales" in blocks:
                k = blocks["scales"] / np.sqrt(blocks["rolling_variance"] + BN_EPSILON)
                w = w * k[:, None, None, None]
                b = b - blocks["rolling_mean"] * k
            stride = sec.get_int("stride", 1, p)
            x = g.op("Conv", [x, g.const(w.astype(np.float32), "w"), g.const(b.astype(np.float32),
                     "b")], kernel_shape=[size, size], strides=[stride, stride],
                     pads=[pad] * 4, group=groups)
            x = _activation(g, x, sec.options.get("activation", "logistic"), where)
        elif kind == "maxpool":
            size = sec.get_int("size", 1, p)
            stride = sec.get_int("stride", size, p)
            padding = sec.get_int("padding", size - 1, p)
            x = g.op("MaxPool", [x], kernel_shape=[size, size], strides=[stride, stride],
                     pads=[padding // 2, padding // 2, padding - padding // 2,
                           padding - padding // 2])
        elif kind == "route":
            refs = [i + r if r < 0 else r for r in sec.get_ints("layers", p)]
            groups = max(1, sec.get_int("groups", 1, p))
            srcs = [outs[r] for r in refs]
            x = srcs[0] if len(srcs) == 1 else g.op("Concat", srcs, axis=1)
            if groups > 1:
                c = layer.out_shape[0]
                gid = sec.get_int("group_id", 0, p)
                x = g.channels(x, gid * c, (gid + 1) * c)
        elif kind == "shortcut":
            ref = sec.get_ints("from", p)[0]
            x = g.op("Add", [x, outs[i + ref if ref < 0 else ref]])
            x = _activation(g, x, sec.options.get("activation", "linear"), where)
        elif kind == "upsample":
            s = float(sec.get_int("stride", 2, p))
            x = g.op("Resize", [x, "", g.const(np.array([1, 1, s, s], np.float32))],
                     mode="nearest", coordinate_transformation_mode="asymmetric",
                     nearest_mode="floor")
        elif kind == "yolo":
            shape = net.layers[i - 1].out_shape
            rows += len(sec.get_ints("mask", p)) * shape[1] * shape[2]
            heads.append(_yolo_decode(g, x, sec, p, (shape[1], shape[2]),
                                      (net.width_px, net.height_px)))
        else:
            raise InputError(f"{where} at line {sec.line} is not supported by the ONNX conversion")
        outs.append(x)
    if not heads:
        raise InputError(f"{net.path}: has no [yolo] layer to export")
    final = heads[0] if len(heads) == 1 else g.op("Concat", heads, axis=1)
    g.nodes.append(helper.make_node("Identity", [final], ["output0"]))
    graph = helper.make_graph(
        g.nodes, Path(cfg_path).stem,
        [helper.make_tensor_value_info("images", TensorProto.FLOAT,
                                       [1, net.channels, net.height_px, net.width_px])],
        [helper.make_tensor_value_info("output0", TensorProto.FLOAT, [1, rows, 5 + net.classes])],
        initializer=g.inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", opset)])
    model.ir_version = 8
    return model


def convert(cfg_path: str | Path, weights_path: str | Path, onnx_path: str | Path) -> Path:
    """Write :func:`darknet_to_onnx` of the pair to ``onnx_path``; return it."""
    import onnx

    out = Path(onnx_path)
    onnx.save(darknet_to_onnx(cfg_path, weights_path), str(out))
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m adroc.perception.darknet_onnx NET.cfg NET.weights OUT.onnx``."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m adroc.perception.darknet_onnx",
                                     description="Convert a Darknet YOLO to ONNX (v5 layout).")
    parser.add_argument("cfg")
    parser.add_argument("weights")
    parser.add_argument("onnx")
    args = parser.parse_args(argv)
    print(convert(args.cfg, args.weights, args.onnx))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
