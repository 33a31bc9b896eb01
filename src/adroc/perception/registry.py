"""Backends by name: ``make_detector(config)`` and ``make_pose_estimator(config)``.

The built-in backends are named by import path and imported only when one is
asked for, so choosing a backend never imports another's heavy dependency.
Another package can add its own with :meth:`Registry.register`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Generic, TypeVar

from adroc.errors import ConfigError
from adroc.perception.base import Detector, PoseEstimator
from adroc.perception.config import DetectorConfig, PoseConfig

B = TypeVar("B")
C = TypeVar("C")


class Registry(Generic[C, B]):
    """Named factories ``config -> backend``, resolved lazily from ``"module:attr"`` paths."""

    def __init__(self, kind: str, builtin: dict[str, str]) -> None:
        self.kind = kind
        self._paths = dict(builtin)
        self._factories: dict[str, Callable[[C], B]] = {}

    def names(self) -> list[str]:
        """Every registered backend name."""
        return sorted(set(self._paths) | set(self._factories))

    def register(self, name: str, factory: Callable[[C], B]) -> None:
        """Add (or replace) the backend ``name``."""
        self._factories[name] = factory

    def factory(self, name: str) -> Callable[[C], B]:
        """The factory of backend ``name``; ConfigError listing the known names if unknown."""
        if name in self._factories:
            return self._factories[name]
        path = self._paths.get(name)
        if path is None:
            raise ConfigError(
                f"unknown {self.kind} backend {name!r}; available: {', '.join(self.names())}"
            )
        module_name, attr = path.split(":")
        module = importlib.import_module(module_name)
        factory: Callable[[C], B] = getattr(module, attr)
        return factory

    def create(self, name: str, config: C) -> B:
        """Construct backend ``name`` from ``config`` (nothing is loaded until ``setup()``)."""
        return self.factory(name)(config)


DETECTORS: Registry[DetectorConfig, Detector] = Registry(
    "detector",
    {
        "darknet": "adroc.perception.darknet:DarknetDetector",
        "onnx": "adroc.perception.yolo_onnx:OnnxDetector",
    },
)
POSE_ESTIMATORS: Registry[PoseConfig, PoseEstimator] = Registry(
    "pose",
    {
        "mediapipe": "adroc.perception.mediapipe_pose:MediaPipePose",
        "onnx": "adroc.perception.onnx_pose:OnnxPose",
    },
)


def make_detector(config: DetectorConfig) -> Detector:
    """The detector ``config.backend`` names, configured (call ``setup()`` before use)."""
    return DETECTORS.create(config.backend, config)


def make_pose_estimator(config: PoseConfig) -> PoseEstimator:
    """The pose estimator ``config.backend`` names, configured (call ``setup()`` before use)."""
    return POSE_ESTIMATORS.create(config.backend, config)


