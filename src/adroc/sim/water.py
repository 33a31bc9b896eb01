"""Water and simulated-perception profiles: beam attenuation plus the perception model's figures.

Contrast over a path of length R follows C(R) = C0 * exp(-c R), with c the
beam attenuation coefficient [1/m] and C0 the diver's inherent contrast
against the background (docs/sources.md#water).  Every figure of the
simulated detector and pose estimator lives in the same profile, so a pool is
one data file.  The bundled profiles are ``adroc/sim/profiles/water_<name>.toml``
and each value there states its source or says that it is an assumption.

A user profile is a TOML file with the same keys.  ``preset = "clear"`` at its
top level starts from a bundled profile (or another file) and overrides only the keys
it names (:class:`adroc.config.files.DataFiles`; the older ``base =`` still works).
Pixel figures are for an image ``reference_image_width_px`` wide and scale
with the camera's width (the networks resize their input to a fixed size).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

from adroc._validate import check_finite, check_in_range, check_non_negative, check_positive
from adroc.config.files import DataFiles, parse_table
from adroc.errors import ConfigError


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
class WaterProfile:
    """One pool or sea: its optics and the perception figures that go with them."""

    name: str
    description: str
    beam_attenuation_per_m: float
    """Beam attenuation coefficient c [1/m]."""
    inherent_contrast: float
    """C0: the diver's contrast against the background at zero range."""
    reference_image_width_px: float
    """Image width [px] the pixel figures below are stated for."""
    detector: DetectorParams
    pose: PoseParams
    lag: LagParams

    def __post_init__(self) -> None:
        check_non_negative(self.beam_attenuation_per_m, "beam_attenuation_per_m")
        check_in_range(self.inherent_contrast, "inherent_contrast", 0.0, 1.0, low_open=True)
        check_positive(self.reference_image_width_px, "reference_image_width_px")

    def contrast(self, range_m: float) -> float:
        """Apparent contrast C0 * exp(-c R) at range ``range_m`` [m]."""
        return self.inherent_contrast * math.exp(-self.beam_attenuation_per_m * range_m)

    @property
    def black_target_visibility_m(self) -> float:
        """Horizontal visibility of a black target, about 4.6 / c [m] (docs/sources.md#water)."""
        c = self.beam_attenuation_per_m
        return math.inf if c == 0.0 else 4.6 / c


_T = TypeVar("_T")
_SECTIONS: dict[str, type[Any]] = {"detector": DetectorParams, "pose": PoseParams, "lag": LagParams}


def _build(cls: type[_T], data: Mapping[str, Any], where: str) -> _T:
    """Build a flat dataclass from a mapping, naming unknown, missing or mistyped keys."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or 'profile'} must be a table, got {data!r}")
    prefix = f"{where}." if where else ""
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key in data:
        if key not in fields:
            raise ConfigError(f"unknown key {prefix}{key} (value {data[key]!r})")
    kwargs: dict[str, Any] = {}
    for name in fields:
        if name not in data:
            raise ConfigError(f"missing key {prefix}{name}")
        value = data[name]
        if name in _SECTIONS and not where:
            kwargs[name] = _build(_SECTIONS[name], value, name)
        elif name in ("name", "description"):
            if not isinstance(value, str):
                raise ConfigError(f"{prefix}{name} must be a string, got {value!r}")
            kwargs[name] = value
        else:
            kwargs[name] = check_finite(value, f"{prefix}{name}")
    return cls(**kwargs)


_FILES = DataFiles(what="water profile", kind="water profile", package="adroc",
                   folder="sim/profiles", prefix="water_", suffixes=(".toml",), legacy_key="base")


def water_profile_from_dict(data: Mapping[str, Any]) -> WaterProfile:
    """Build and validate a :class:`WaterProfile` from plain data (no ``base`` key)."""
    return _build(WaterProfile, data, "")


def water_profile_names() -> list[str]:
    """Names of the bundled profiles (``clear``, ``cloudy``)."""
    return list(_bundled_names())


@functools.cache
def _bundled_names() -> tuple[str, ...]:
    root = resources.files("adroc") / "sim" / "profiles"
    return tuple(sorted(
        p.name[len("water_") : -len(".toml")]
        for p in root.iterdir()
        if p.name.startswith("water_") and p.name.endswith(".toml")
    ))


def _bundled(name: str) -> dict[str, Any]:
    names = water_profile_names()
    if name not in names:
        raise ConfigError(f"unknown water profile {name!r}; available: {', '.join(names)}")
    res = resources.files("adroc") / "sim" / "profiles" / f"water_{name}.toml"
    return parse_table(res.read_text(encoding="utf-8"), suffix=".toml", what="water profile",
                       where=name)  # fmt: skip


@functools.cache
def _bundled_profile(name: str) -> WaterProfile:
    """A bundled profile, parsed once per process (profiles are frozen)."""
    return water_profile_from_dict(_bundled(name))


def load_water_profile(name_or_path: str | Path) -> WaterProfile:
    """Load a bundled profile by name (``"clear"``, ``"cloudy"``) or a TOML file by path.

    Raises
    ------
    ConfigError
        For an unknown name, an unreadable or malformed file, or an unknown,
        missing or out-of-range key (the message names the key and value).
    """
    if isinstance(name_or_path, str) and name_or_path in _bundled_names():
        return _bundled_profile(name_or_path)
    path = Path(name_or_path)
    if path.suffix.lower() != ".toml":
        raise ConfigError(
            f"water profile {str(name_or_path)!r} is neither a bundled name "
            f"({', '.join(water_profile_names())}) nor a .toml file"
        )
    data = _FILES.load(path)  # the one builder: `preset =` (and the old `base =`)
    try:
        return water_profile_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"water profile {str(path)!r}: {exc}") from exc
