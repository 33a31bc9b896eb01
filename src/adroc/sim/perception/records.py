"""What the simulated detector and pose estimator did on one capture, with the truth (for logs)."""

from __future__ import annotations

from dataclasses import dataclass

from adroc.types import BoundingBox, Shoulders

Box = tuple[float, float, float, float]
"""(x_min, y_min, x_max, y_max) or (u_left, v_left, u_right, v_right) [px]."""


@dataclass(frozen=True, slots=True)
class DetectionRecord:
    """What the simulated detector did on one capture, with the truth (for logging)."""

    capture_s: float
    """Capture time [s]; the frame's timestamp."""
    ready_s: float | None
    """When the frame is delivered [s]; None if it was dropped."""
    boxes: tuple[BoundingBox, ...]
    """What the detector reported (true detection and false positives) [px]."""
    true_box_px: Box | None
    """Noise-free (x_min, y_min, x_max, y_max) of the visible silhouette, None if out of view."""
    probability: float
    """Chance of detecting the diver on this capture."""
    contrast: float
    """Apparent contrast C0 exp(-c R)."""
    range_m: float
    """Camera to shoulder-midpoint distance [m]."""


@dataclass(frozen=True, slots=True)
class PoseRecord:
    """What the simulated pose estimator did on one capture, with the truth (for logging)."""

    capture_s: float
    ready_s: float | None
    shoulders: tuple[Shoulders, ...]
    true_shoulders_px: Box | None
    """Noise-free (u_left, v_left, u_right, v_right) [px], None if either is out of view."""
    shoulder_width_px: float
    """Noise-free apparent shoulder width [px] (0 when out of view)."""
    probability: float
    contrast: float
    range_m: float
