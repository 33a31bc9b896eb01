"""Configuration of the perception backends (which detector and pose estimator, and how).

Frozen, validated dataclasses like :mod:`adroc.config`, loadable from a TOML or
YAML file with ``[detector]`` and ``[pose]`` tables (``adroc video
--perception-config FILE``); command-line flags override single keys.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adroc._loading import read_table
from adroc._validate import check_in_range, check_positive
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
        _check_common(self.rate_hz, self.confidence_threshold, self.nms_iou_threshold, "detector")
        if self.layout not in ("auto", "v5", "v8"):
            raise ConfigError(f"detector.layout must be 'auto', 'v5' or 'v8', got {self.layout!r}")
        _check_size(self.input_size_px, "detector.input_size_px")
        if self.threads < 0 or self.max_detections < 1:
            raise ConfigError(
                f"detector.threads must be >= 0 and detector.max_detections >= 1, got "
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
        _check_common(self.rate_hz, self.confidence_threshold, self.nms_iou_threshold, "pose")
        _check_size(self.input_size_px, "pose.input_size_px")
        check_in_range(self.crop_margin, "pose.crop_margin", 0.0, 2.0)
        if self.threads < 0:
            raise ConfigError(f"pose.threads must be >= 0, got {self.threads!r}")


@dataclass(frozen=True)
class PerceptionConfig:
    """Which detector and pose estimator to run; either may be None (not run)."""

    detector: DetectorConfig | None = None
    pose: PoseConfig | None = dataclasses.field(default_factory=PoseConfig)


def _check_common(rate_hz: float, conf: float, iou: float, name: str) -> None:
    check_positive(rate_hz, f"{name}.rate_hz")
    check_in_range(conf, f"{name}.confidence_threshold", 0.0, 1.0)
    check_in_range(iou, f"{name}.nms_iou_threshold", 0.0, 1.0)


def _check_size(size: int | None, name: str) -> None:
    if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 32):
        raise ConfigError(f"{name} must be an integer >= 32, got {size!r}")


def _build(cls: type[Any], data: Mapping[str, Any], where: str) -> Any:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where} must be a table, got {data!r}")
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(
            f"unknown key(s) {', '.join(f'{where}.{k}' for k in unknown)}; "
            f"known: {', '.join(sorted(known))}"
        )
    try:
        return cls(**data)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from exc


def perception_config_from_dict(data: Mapping[str, Any]) -> PerceptionConfig:
    """Build a :class:`PerceptionConfig` from ``{'detector': {...}, 'pose': {...}}``.

    A missing table means that module is not run, except that a file with no
    ``pose`` table keeps the default MediaPipe pose only when it also has no
    ``detector`` table.
    """
    extra = sorted(set(data) - {"detector", "pose"})
    if extra:
        raise ConfigError(f"unknown perception table(s) {extra}; known: detector, pose")
    det = data.get("detector")
    pose = data.get("pose")
    return PerceptionConfig(
        detector=None if det is None else _build(DetectorConfig, det, "detector"),
        pose=None if pose is None else _build(PoseConfig, pose, "pose"),
    )


def load_perception_config(path: str | Path) -> PerceptionConfig:
    """Load a perception configuration file (TOML, or YAML)."""
    return perception_config_from_dict(read_table(path, what="perception configuration"))
