"""ONNX Runtime session loading and the input checks both ONNX backends share."""

from __future__ import annotations

import ast
from dataclasses import dataclass
from typing import Any

import numpy as np

from adroc.errors import InputError
from adroc.perception._deps import import_onnxruntime, require_file
from adroc.perception.base import Image
from adroc.perception.yolo import Transform, letterbox

YOLO_PAD_VALUE = 114
"""Ultralytics letterboxes with grey 114."""


@dataclass
class OnnxModel:
    """A loaded ONNX model with its input size and output shape (None where dynamic)."""

    path: str
    session: Any
    input_name: str
    width_px: int
    height_px: int
    output_shape: tuple[int | None, ...]
    names: list[str] | None
    """Class names stored in the model's metadata ('names', as Ultralytics writes it)."""

    def run(self, image: Image, *, letterboxed: bool = True) -> tuple[np.ndarray, Transform]:
        """Letterbox ``image``, run the model, return its first output and the transform."""
        canvas, transform = letterbox(
            image, self.width_px, self.height_px, pad_value=YOLO_PAD_VALUE,
            keep_aspect=letterboxed,
        )
        x = canvas.astype(np.float32).transpose(2, 0, 1)[None] * np.float32(1.0 / 255.0)
        out = self.session.run(None, {self.input_name: np.ascontiguousarray(x)})[0]
        return np.asarray(out, dtype=np.float32), transform


def _dim(d: object) -> int | None:
    return d if isinstance(d, int) and d > 0 else None


def load_onnx(path: str | None, what: str, flag: str, size_px: int | None, threads: int
              ) -> OnnxModel:
    """Open an ONNX model; InputError naming the file if it is unreadable or not an image model."""
    p = require_file(path, what, flag)
    ort = import_onnxruntime()
    opts = ort.SessionOptions()
    if threads:
        opts.intra_op_num_threads = threads
    opts.log_severity_level = 3
    # Idle worker threads would otherwise spin, taking the CPU from the pose estimator
    # that runs between two detections.
    opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    try:
        session = ort.InferenceSession(p, sess_options=opts, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own exception types
        raise InputError(f"{what} {p!r} is not a loadable ONNX model: {exc}") from exc
    inputs = session.get_inputs()
    if len(inputs) != 1 or len(inputs[0].shape) != 4:
        shapes = [i.shape for i in inputs]
        raise InputError(f"{what} {p!r} has inputs {shapes}; expected one image [1, 3, H, W]")
    shape = inputs[0].shape
    if _dim(shape[1]) not in (None, 3):
        raise InputError(f"{what} {p!r} takes {shape[1]} channels (input {shape}); expected 3")
    h = _dim(shape[2]) or size_px or 640
    w = _dim(shape[3]) or size_px or 640
    if size_px is not None and (_dim(shape[2]) or size_px) != size_px:
        raise InputError(f"{what} {p!r} has a fixed input of {shape}, not {size_px} px")
    outputs = session.get_outputs()
    out_shape = tuple(_dim(d) for d in outputs[0].shape)
    if len(out_shape) != 3:
        raise InputError(
            f"{what} {p!r} has output {outputs[0].name!r} of shape {outputs[0].shape}; "
            "expected a YOLO layout of rank 3 ([1, N, 5+C], [1, 4+C, N] or [1, 56, N])"
        )
    meta = session.get_modelmeta().custom_metadata_map
    return OnnxModel(p, session, inputs[0].name, int(w), int(h), out_shape, _names(meta))


def _names(meta: dict[str, str]) -> list[str] | None:
    raw = meta.get("names")
    if not raw:
        return None
    try:
        value = ast.literal_eval(raw)
    except (ValueError, SyntaxError):
        return None
    if isinstance(value, dict):
        return [str(value[k]) for k in sorted(value)]
    if isinstance(value, list | tuple):
        return [str(v) for v in value]
    return None
