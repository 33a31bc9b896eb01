"""Shared validators, in the manner of python-control's ``check_*`` helpers."""

from __future__ import annotations

import math

from adroc.errors import ConfigError


def is_finite(*values: float) -> bool:
    """Return True when every value is a finite real number."""
    try:
        return all(math.isfinite(v) for v in values)
    except TypeError:
        return False


def check_finite(value: float, name: str) -> float:
    """Return ``value`` as float, or raise ConfigError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_positive(value: float, name: str) -> float:
    """Return ``value`` if finite and > 0, else raise ConfigError naming ``name``."""
    v = check_finite(value, name)
    if v <= 0.0:
        raise ConfigError(f"{name} must be > 0, got {value!r}")
    return v


def check_non_negative(value: float, name: str) -> float:
    """Return ``value`` if finite and >= 0, else raise ConfigError naming ``name``."""
    v = check_finite(value, name)
    if v < 0.0:
        raise ConfigError(f"{name} must be >= 0, got {value!r}")
    return v


def check_in_range(
    value: float, name: str, low: float, high: float, *, low_open: bool = False
) -> float:
    """Return ``value`` if in [low, high] (or (low, high] with ``low_open``)."""
    v = check_finite(value, name)
    if (v <= low if low_open else v < low) or v > high:
        bracket = "(" if low_open else "["
        raise ConfigError(f"{name} must be in {bracket}{low}, {high}], got {value!r}")
    return v


def clamp(value: float, limit: float) -> float:
    """Clamp ``value`` to [-limit, limit]; a non-finite value becomes 0."""
    if not math.isfinite(value):
        return 0.0
    return max(-limit, min(limit, value))
