"""YOLO-family detectors exported to ONNX, run by ONNX Runtime.

Two output layouts are understood (the first output of the model):

* ``v5``: ``[1, N, 5 + C]``: per candidate cx, cy, w, h (network pixels),
  objectness, then C class probabilities; score = objectness x class probability;
* ``v8``: ``[1, 4 + C, N]`` (YOLOv8 and YOLO11): cx, cy, w, h, then C class scores.

``layout='auto'`` picks v8 when the second axis is the shorter one and has at
least 5 entries, else v5; pass the layout explicitly for unusual shapes.
Class names come from ``names_path``, else the model's metadata, else 'diver'
for a one-class model.
"""

from __future__ import annotations

import numpy as np

from adroc.errors import InputError
from adroc.perception._onnx import OnnxModel, load_onnx
from adroc.perception.base import Image
from adroc.perception.config import DetectorConfig
from adroc.perception.yolo import allowed_class_ids, boxes_from_rows, class_names, read_names
from adroc.types import BoundingBox


def infer_layout(shape: tuple[int | None, ...], requested: str, path: str) -> str:
    """'v5' or 'v8' for an output of ``shape``; InputError naming ``path`` if it fits neither."""
    _, a, b = shape
    layout = requested
    if layout == "auto":
        if a is None or b is None:
            return "auto"  # decided on the first output
        if 5 <= a < b:
            return "v8"
        if b >= 6:
            return "v5"
        raise InputError(
            f"ONNX detector {path!r}: output shape {list(shape)} fits neither YOLO layout "
            "(v8: [1, 4+C, N]; v5: [1, N, 5+C]; at least one class)"
        )
    channels = a if layout == "v8" else b
    need = 5 if layout == "v8" else 6
    if channels is not None and channels < need:
        raise InputError(
            f"ONNX detector {path!r}: output shape {list(shape)} does not fit the {layout} layout "
            f"({'[1, 4+C, N]' if layout == 'v8' else '[1, N, 5+C]'}, at least one class)"
        )
    return layout


class OnnxDetector:
    """A YOLOv5/v8/11 detector exported to ONNX."""

    name = "onnx"

    def __init__(self, config: DetectorConfig) -> None:
        self.config = config
        self.model: OnnxModel | None = None
        self.layout = config.layout
        self.names: tuple[str, ...] = ()
        self._class_ids = allowed_class_ids((), config.class_filter)
        self._given: list[str] | None = None

    def setup(self) -> None:
        """Load the model and check its output layout."""
        cfg = self.config
        model = load_onnx(cfg.model_path, "ONNX detector", "--detector-model (or --model)",
                          cfg.input_size_px, cfg.threads)
        self.layout = infer_layout(model.output_shape, cfg.layout, model.path)
        self._given = read_names(cfg.names_path) if cfg.names_path else model.names
        self.model = model
        shape = model.output_shape
        if self.layout != "auto":
            self._set_classes(shape[1] if self.layout == "v8" else shape[2])

    def _set_classes(self, channels: int | None) -> None:
        if channels is None:
            return
        count = channels - (4 if self.layout == "v8" else 5)
        self.names = class_names(count, self._given)
        self._class_ids = allowed_class_ids(self.names, self.config.class_filter)

    def detect(self, image: Image) -> tuple[BoundingBox, ...]:
        """Diver boxes in ``image`` (RGB), most confident first."""
        if self.model is None:
            raise RuntimeError("OnnxDetector.setup() has not been called")
        out, transform = self.model.run(image, letterboxed=self.config.letterbox)
        if out.ndim != 3:
            raise InputError(f"ONNX detector {self.model.path!r} returned shape {out.shape}")
        if self.layout == "auto" or not self.names:
            self.layout = infer_layout(tuple(int(d) for d in out.shape),
                                       self.config.layout, self.model.path)
            self._set_classes(out.shape[1] if self.layout == "v8" else out.shape[2])
        rows = out[0].T if self.layout == "v8" else out[0]
        if self.layout == "v8":
            scores = rows[:, 4:]
        else:
            scores = rows[:, 5:] * rows[:, 4:5]
        if scores.shape[1] != len(self.names):
            raise InputError(
                f"ONNX detector {self.model.path!r}: output {list(out.shape)} has "
                f"{scores.shape[1]} classes, expected {len(self.names)}"
            )
        h, w = image.shape[:2]
        return boxes_from_rows(
            np.ascontiguousarray(rows[:, :4]), np.ascontiguousarray(scores), transform, w, h,
            self.names, class_filter=self.config.class_filter,
            confidence_threshold=self.config.confidence_threshold,
            iou_threshold=self.config.nms_iou_threshold,
            max_detections=self.config.max_detections, class_ids=self._class_ids,
        )

    def shutdown(self) -> None:
        """Drop the session."""
        self.model = None
