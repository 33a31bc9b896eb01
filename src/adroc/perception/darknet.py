"""The paper's detector format: a Darknet ``.cfg`` + ``.weights`` pair run by OpenCV DNN.

The paper's detector is YOLOv4-tiny trained on VDD-C (§IV-A).  OpenCV 5 removed
the Darknet importer, so the perception extra pins ``opencv-contrib-python<5``.
Before OpenCV sees the files, :mod:`adroc.perception.darknet_cfg` checks that
the weights file holds exactly the parameters the cfg needs (OpenCV silently
accepts a truncated file).  Inputs are letterboxed (padded with Darknet's grey,
127) unless ``letterbox=False``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adroc.errors import InputError
from adroc.perception._deps import import_cv2, require_file
from adroc.perception.base import Image
from adroc.perception.config import DetectorConfig
from adroc.perception.darknet_cfg import DarknetNetwork, analyse_cfg, check_weights
from adroc.perception.yolo import (
    allowed_class_ids,
    boxes_from_rows,
    class_names,
    letterbox,
    read_names,
)
from adroc.types import BoundingBox

DARKNET_PAD_VALUE = 127
"""Darknet letterboxes with grey 0.5."""


class DarknetDetector:
    """YOLO (v2-v4, tiny or not) from Darknet files, through ``cv2.dnn``.

    Parameters
    ----------
    config
        ``cfg_path`` and ``weights_path`` are required; ``names_path`` is optional
        (a one-class network's class is called 'diver').
    """

    name = "darknet"

    def __init__(self, config: DetectorConfig) -> None:
        self.config = config
        self.network: DarknetNetwork | None = None
        self.names: tuple[str, ...] = ()
        self._class_ids = allowed_class_ids((), config.class_filter)
        self._net: Any = None
        self._outputs: list[str] = []

    def setup(self) -> None:
        """Check the files, then load the network; InputError naming the file if it cannot."""
        cfg = self.config
        cfg_path = require_file(cfg.cfg_path, "Darknet network description (.cfg)", "--cfg")
        weights_path = require_file(cfg.weights_path, "Darknet weights (.weights)", "--weights")
        network = analyse_cfg(cfg_path)
        if network.classes < 1:
            raise InputError(f"{cfg_path}: has no [yolo] or [region] layer, so it is no detector")
        check_weights(network, weights_path)
        cv2 = import_cv2()
        if not hasattr(cv2.dnn, "readNetFromDarknet"):
            raise InputError(
                f"OpenCV {cv2.__version__} has no Darknet importer (removed in 5.0): "
                "install 'opencv-contrib-python<5'"
            )
        try:
            net = cv2.dnn.readNetFromDarknet(cfg_path, weights_path)
        except cv2.error as exc:
            raise InputError(
                f"OpenCV cannot load Darknet network {cfg_path!r} with {weights_path!r}: {exc}"
            ) from exc
        if net.empty():
            raise InputError(f"OpenCV loaded an empty network from {cfg_path!r}")
        net.setPreferableBackend(cv2.dnn.DNN_BACKEND_OPENCV)
        net.setPreferableTarget(cv2.dnn.DNN_TARGET_CPU)
        if cfg.threads:
            cv2.setNumThreads(cfg.threads)
        given = read_names(cfg.names_path) if cfg.names_path else None
        if given is not None and len(given) < network.classes:
            raise InputError(
                f"class names file {cfg.names_path!r} has {len(given)} names but "
                f"{cfg_path!r} has {network.classes} classes"
            )
        self.names = class_names(network.classes, given)
        self._class_ids = allowed_class_ids(self.names, cfg.class_filter)
        self._outputs = list(net.getUnconnectedOutLayersNames())
        self._net = net
        self.network = network

    @property
    def input_size_px(self) -> tuple[int, int]:
        """Network input (width, height) [px]: the cfg's, unless the config overrides it."""
        if self.network is None:
            raise RuntimeError("DarknetDetector.setup() has not been called")
        size = self.config.input_size_px
        if size is not None:
            return size, size
        return self.network.width_px, self.network.height_px

    def detect(self, image: Image) -> tuple[BoundingBox, ...]:
        """Diver boxes in ``image`` (RGB), most confident first."""
        if self._net is None:
            raise RuntimeError("DarknetDetector.setup() has not been called")
        cv2 = import_cv2()
        net_w, net_h = self.input_size_px
        canvas, transform = letterbox(
            image, net_w, net_h, pad_value=DARKNET_PAD_VALUE, keep_aspect=self.config.letterbox
        )
        blob = cv2.dnn.blobFromImage(canvas, 1.0 / 255.0, (net_w, net_h), swapRB=False, crop=False)
        self._net.setInput(blob)
        outs = self._net.forward(self._outputs)
        rows = np.concatenate([np.asarray(o, dtype=np.float32).reshape(-1, o.shape[-1])
                               for o in outs], axis=0)
        # OpenCV's region layer gives per row: cx, cy, w, h (fractions of the network
        # input), objectness, then per-class scores already multiplied by objectness.
        cxcywh = rows[:, :4] * np.array([net_w, net_h, net_w, net_h], dtype=np.float32)
        h, w = image.shape[:2]
        return boxes_from_rows(
            cxcywh, rows[:, 5:], transform, w, h, self.names,
            class_filter=self.config.class_filter,
            confidence_threshold=self.config.confidence_threshold,
            iou_threshold=self.config.nms_iou_threshold,
            max_detections=self.config.max_detections, class_ids=self._class_ids,
        )

    def shutdown(self) -> None:
        """Drop the network."""
        self._net = None
