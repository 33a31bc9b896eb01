"""The ``perception`` section of the configuration tree: which detector and pose estimator.

Part of :class:`adroc.config.AdrocConfig` (``[perception.detector]`` and
``[perception.pose]`` tables in a configuration file); the backends in
:mod:`adroc.perception` read it.  It lives in :mod:`adroc.config`, at the
bottom of the house, so the tree needs nothing from the perception room.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from adroc._validate import check_fields, check_in_range, check_positive
from adroc.errors import ConfigError


@dataclass(frozen=True)
class DetectorConfig:
    """A diver detector backend and its settings."""

    backend: str = "darknet"
    """Registry name: 'darknet' (.cfg + .weights through OpenCV DNN) or 'onnx' (YOLO export)."""
    cfg_path: str | None = None
    """Darknet network description (.cfg)."""
    weights_path: str | None = None
    """Darknet weights (.weights)."""
    model_path: str | None = None
    """ONNX model file."""
    names_path: str | None = None
    """Class names, one per line (Darknet's .names); overrides names stored in the model."""
    input_size_px: int | None = None
    """Network input size; None: from the .cfg or the ONNX model (640 if dynamic)."""
    confidence_threshold: float = 0.25
    nms_iou_threshold: float = 0.45
    class_filter: str = "diver"
    """Keep only classes whose name contains this ('' keeps all), as the released code did."""
    letterbox: bool = True
    """Resize keeping the aspect ratio and pad (YOLO's letterbox); False stretches."""
    layout: str = "auto"
    """ONNX output layout: 'auto', 'v5' ([1, N, 5+C]) or 'v8' ([1, 4+C, N], also YOLO11)."""
    rate_hz: float = 15.0
    """How often the detector runs, in the video's time [Hz] (paper: 15)."""
    threads: int = 0
    """CPU threads for the backend (0: the library's default)."""
    max_detections: int = 20

    def __post_init__(self) -> None:
        # 'backend' is checked against the perception registry when the backend is made.
        check_fields(self, "perception.detector")
        _check_common(
            self.rate_hz, self.confidence_threshold, self.nms_iou_threshold, "perception.detector"
        )
        if self.layout not in ("auto", "v5", "v8"):
            raise ConfigError(
                f"perception.detector.layout must be 'auto', 'v5' or 'v8', got {self.layout!r}"
            )
        _check_size(self.input_size_px, "perception.detector.input_size_px")
        if self.threads < 0 or self.max_detections < 1:
            raise ConfigError(
                f"perception.detector.threads must be >= 0 and detector.max_detections >= 1, got "
                f"{self.threads!r}, {self.max_detections!r}"
            )


@dataclass(frozen=True)
class PoseConfig:
    """A pose estimator backend and its settings."""

    backend: str = "mediapipe"
    """Registry name: 'mediapipe' (BlazePose, bundled weights) or 'onnx' (YOLO-pose export)."""
    model_path: str | None = None
    """ONNX model file (backend 'onnx')."""
    input_size_px: int | None = None
    confidence_threshold: float = 0.25
    """Person score under which an ONNX pose is dropped."""
    nms_iou_threshold: float = 0.45
    crop_to_box: bool = False
    """Run on the detector's box (enlarged by ``crop_margin``) instead of the whole image."""
    crop_margin: float = 0.2
    """Fraction of the box size added on each side when cropping."""
    tracking: bool = True
    """MediaPipe: track landmarks from frame to frame (faster; for video) instead of
    detecting the person afresh in every image."""
    rate_hz: float = 10.0
    """How often the pose estimator runs, in the video's time [Hz] (paper: 10)."""
    threads: int = 0

    def __post_init__(self) -> None:
        check_fields(self, "perception.pose")
        _check_common(
            self.rate_hz, self.confidence_threshold, self.nms_iou_threshold, "perception.pose"
        )
        _check_size(self.input_size_px, "perception.pose.input_size_px")
        check_in_range(self.crop_margin, "perception.pose.crop_margin", 0.0, 2.0)
        if self.threads < 0:
            raise ConfigError(f"perception.pose.threads must be >= 0, got {self.threads!r}")


@dataclass(frozen=True)
class PerceptionConfig:
    """Which detector and pose estimator to run; either may be None (not run).

    In a file, ``detector = "none"`` or ``pose = "none"`` switches a module off;
    the default runs MediaPipe pose alone (no detector weights ship anywhere).
    """

    detector: DetectorConfig | None = None
    pose: PoseConfig | None = dataclasses.field(default_factory=PoseConfig)

    def __post_init__(self) -> None:
        check_fields(self, "perception")


def _check_common(rate_hz: float, conf: float, iou: float, name: str) -> None:
    check_positive(rate_hz, f"{name}.rate_hz")
    check_in_range(conf, f"{name}.confidence_threshold", 0.0, 1.0)
    check_in_range(iou, f"{name}.nms_iou_threshold", 0.0, 1.0)


def _check_size(size: int | None, name: str) -> None:
    if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 32):
        raise ConfigError(f"{name} must be an integer >= 32, got {size!r}")
