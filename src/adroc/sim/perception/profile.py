"""The simulated perception's profile: the detector's and pose estimator's figures and the lag.

A perception profile is a data file of its own (``adroc/sim/profiles/perception/<name>.toml``),
named by the water profile it goes with (``perception = "clear"`` in the water file) or
given by path.  Each value there states its source or says that it is an assumption.
Pixel figures are for an image ``reference_image_width_px`` wide and scale with the
camera's width (the networks resize their input to a fixed size).  A user profile is a TOML
file with the same keys; ``base = "clear"`` starts from a bundled one
(see :mod:`adroc.sim.profile_files`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adroc._validate import check_in_range, check_non_negative, check_positive
from adroc.errors import ConfigError
from adroc.sim.profile_files import build_flat, is_path, profile_data


def _logistic(x: float) -> float:
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    ex = math.exp(x)
    return ex / (1.0 + ex)


def _check_probability(value: float, name: str) -> None:
    check_in_range(value, name, 0.0, 1.0)


def _check_pair(low: float, high: float, name_low: str, name_high: str) -> None:
    if low > high:
        raise ConfigError(f"{name_low} ({low!r}) must not exceed {name_high} ({high!r})")


@dataclass(frozen=True)
class ModuleParams:
    """Timing, availability and confidence figures shared by both perception modules."""

    rate_hz: float
    """Frames per second the module processes [Hz]."""
    latency_s: float
    """Mean delay from capture to delivery [s]."""
    latency_jitter_s: float
    """Standard deviation of that delay [s]."""
    drop_probability: float
    """Chance that a processed frame is lost (never delivered)."""
    max_probability: float
    """Chance of a result for a large, high-contrast diver."""
    contrast_50: float
    """Contrast at which the contrast factor of the probability is 1/2."""
    log_contrast_scale: float
    """Width of the contrast logistic, in natural-log contrast units."""
    confidence_low: float
    """Confidence of a barely visible diver."""
    confidence_high: float
    """Confidence of a large, high-contrast diver."""
    confidence_sigma: float
    """Standard deviation of the confidence noise."""

    def _check_module(self, section: str) -> None:
        check_positive(self.rate_hz, f"{section}.rate_hz")
        check_non_negative(self.latency_s, f"{section}.latency_s")
        check_non_negative(self.latency_jitter_s, f"{section}.latency_jitter_s")
        _check_probability(self.drop_probability, f"{section}.drop_probability")
        _check_probability(self.max_probability, f"{section}.max_probability")
        check_in_range(self.contrast_50, f"{section}.contrast_50", 0.0, 1.0, low_open=True)
        check_positive(self.log_contrast_scale, f"{section}.log_contrast_scale")
        _check_probability(self.confidence_low, f"{section}.confidence_low")
        _check_probability(self.confidence_high, f"{section}.confidence_high")
        _check_pair(
            self.confidence_low,
            self.confidence_high,
            f"{section}.confidence_low",
            f"{section}.confidence_high",
        )
        check_non_negative(self.confidence_sigma, f"{section}.confidence_sigma")

    def contrast_factor(self, contrast: float) -> float:
        """Logistic factor in log contrast: 1/2 at ``contrast_50``, towards 1 above it."""
        if contrast <= 0.0:
            return 0.0
        return _logistic(math.log(contrast / self.contrast_50) / self.log_contrast_scale)


@dataclass(frozen=True)
class DetectorParams(ModuleParams):
    """The simulated diver detector (a YOLOv4-tiny stand-in, paper §IV-A)."""

    size_50_px: float
    """Apparent size sqrt(box width x height) [px] at which the size factor is 1/2."""
    size_scale_px: float
    """Width of the size logistic [px]."""
    corner_sigma_px: float
    """Corner noise floor [px]."""
    corner_sigma_fraction: float
    """Corner noise growing with the box: sigma = floor + fraction x box side."""
    false_positives_per_frame: float
    """Mean number of spurious boxes per frame (Poisson)."""
    false_positive_confidence_max: float
    """Spurious boxes have confidences uniform in [confidence_low / 2, this]."""
    false_positive_size_min_px: float
    """Smallest side of a spurious box [px]."""
    false_positive_size_max_px: float
    """Largest side of a spurious box [px]."""

    def __post_init__(self) -> None:
        self._check_module("detector")
        check_positive(self.size_50_px, "detector.size_50_px")
        check_positive(self.size_scale_px, "detector.size_scale_px")
        check_non_negative(self.corner_sigma_px, "detector.corner_sigma_px")
        check_non_negative(self.corner_sigma_fraction, "detector.corner_sigma_fraction")
        check_non_negative(self.false_positives_per_frame, "detector.false_positives_per_frame")
        _check_probability(
            self.false_positive_confidence_max, "detector.false_positive_confidence_max"
        )
        check_positive(self.false_positive_size_min_px, "detector.false_positive_size_min_px")
        check_positive(self.false_positive_size_max_px, "detector.false_positive_size_max_px")
        _check_pair(
            self.false_positive_size_min_px,
            self.false_positive_size_max_px,
            "detector.false_positive_size_min_px",
            "detector.false_positive_size_max_px",
        )

    def quality(self, size_px: float, contrast: float) -> float:
        """Size factor x contrast factor, in [0, 1] (``size_px`` already scaled to the image)."""
        size = _logistic((size_px - self.size_50_px) / self.size_scale_px)
        return size * self.contrast_factor(contrast)


@dataclass(frozen=True)
class PoseParams(ModuleParams):
    """The simulated pose estimator's shoulders (a trt_pose stand-in, paper §IV-A)."""

    shoulder_width_50_px: float
    """Apparent shoulder width [px] at which the size factor is 1/2."""
    shoulder_width_scale_px: float
    """Width of the shoulder-width logistic [px]."""
    joint_sigma_px: float
    """Joint noise floor [px]."""
    joint_sigma_fraction: float
    """Joint noise growing with the shoulders: sigma = floor + fraction x shoulder width."""
    outlier_probability: float
    """Chance per frame that one joint is far off."""
    outlier_sigma_fraction: float
    """Outlier offset sigma per axis, as a fraction of the shoulder width."""
    swap_probability: float
    """Chance per frame that left and right are exchanged."""
    outlier_confidence_factor: float
    """An outlier joint's confidence is multiplied by this."""
    max_people: int = 1
    """Shoulder pairs reported per image when several divers are in view (the most prominent,
    widest first): 1 as a single-person estimator (BlazePose), more as a multi-person one.
    Only the several-diver world reads it (:mod:`adroc.sim.perception.crowd`)."""

    def __post_init__(self) -> None:
        self._check_module("pose")
        check_positive(self.shoulder_width_50_px, "pose.shoulder_width_50_px")
        check_positive(self.shoulder_width_scale_px, "pose.shoulder_width_scale_px")
        check_non_negative(self.joint_sigma_px, "pose.joint_sigma_px")
        check_non_negative(self.joint_sigma_fraction, "pose.joint_sigma_fraction")
        _check_probability(self.outlier_probability, "pose.outlier_probability")
        check_non_negative(self.outlier_sigma_fraction, "pose.outlier_sigma_fraction")
        _check_probability(self.swap_probability, "pose.swap_probability")
        check_in_range(self.outlier_confidence_factor, "pose.outlier_confidence_factor", 0.0, 1.0)
        people = self.max_people
        if isinstance(people, bool) or not float(people).is_integer() or not 1 <= people <= 16:
            raise ConfigError(f"pose.max_people must be an integer in [1, 16], got {people!r}")
        object.__setattr__(self, "max_people", int(people))  # a TOML number may come as float

    def quality(self, shoulder_width_px: float, contrast: float) -> float:
        """Shoulder-width factor x contrast factor, in [0, 1]."""
        size = _logistic(
            (shoulder_width_px - self.shoulder_width_50_px) / self.shoulder_width_scale_px
        )
        return size * self.contrast_factor(contrast)


@dataclass(frozen=True)
class LagParams:
    """System lag shared by both modules: latency floor, spikes and stalls."""

    latency_min_s: float
    """No frame arrives sooner than this after capture [s]."""
    spike_probability: float
    """Chance per frame of an extra delay."""
    spike_min_s: float
    """Smallest extra delay of a spike [s]."""
    spike_max_s: float
    """Largest extra delay of a spike [s]."""
    stall_rate_per_s: float
    """Stalls per second (Poisson): nothing is processed during a stall."""
    stall_min_s: float
    """Shortest stall [s]."""
    stall_max_s: float
    """Longest stall [s]."""

    def __post_init__(self) -> None:
        check_non_negative(self.latency_min_s, "lag.latency_min_s")
        _check_probability(self.spike_probability, "lag.spike_probability")
        check_non_negative(self.spike_min_s, "lag.spike_min_s")
        check_non_negative(self.spike_max_s, "lag.spike_max_s")
        _check_pair(self.spike_min_s, self.spike_max_s, "lag.spike_min_s", "lag.spike_max_s")
        check_non_negative(self.stall_rate_per_s, "lag.stall_rate_per_s")
        check_non_negative(self.stall_min_s, "lag.stall_min_s")
        check_non_negative(self.stall_max_s, "lag.stall_max_s")
        _check_pair(self.stall_min_s, self.stall_max_s, "lag.stall_min_s", "lag.stall_max_s")


@dataclass(frozen=True)
class PerceptionProfile:
    """The simulated detector and pose estimator, and the system lag they share."""

    name: str
    description: str
    reference_image_width_px: float
    """Image width [px] the pixel figures below are stated for."""
    detector: DetectorParams
    pose: PoseParams
    lag: LagParams

    def __post_init__(self) -> None:
        check_positive(self.reference_image_width_px, "reference_image_width_px")


_SECTIONS: dict[str, type[Any]] = {"detector": DetectorParams, "pose": PoseParams, "lag": LagParams}


def perception_profile_from_dict(data: Mapping[str, Any]) -> PerceptionProfile:
    """Build and validate a :class:`PerceptionProfile` from plain data (no ``base`` key)."""
    return build_flat(PerceptionProfile, data, "", _SECTIONS)


@functools.cache
def _bundled_profile(name: str) -> PerceptionProfile:
    """A bundled profile, parsed once per process (profiles are frozen)."""
    data, _ = profile_data("perception", name)
    return perception_profile_from_dict(data)


def load_perception_profile(name_or_path: str | Path) -> PerceptionProfile:
    """Load a bundled perception profile by name (``"clear"``, ``"cloudy"``) or a TOML file by path.

    Raises
    ------
    ConfigError
        For an unknown name, an unreadable or malformed file, or an unknown,
        missing or out-of-range key (the message names the key and value).
    """
    if not is_path(name_or_path):
        return _bundled_profile(str(name_or_path))
    data, path = profile_data("perception", name_or_path)
    try:
        return perception_profile_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"perception profile {str(path)!r}: {exc}") from exc
