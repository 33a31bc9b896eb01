"""Shared validators, in the manner of python-control's ``check_*`` helpers."""

from __future__ import annotations

import dataclasses
import math
import numbers
import reprlib
import types
import typing
from typing import Any, Literal

from adroc.errors import ConfigError

MAX_REPR_CHARS = 80
"""Longest rendering of an offending value in an error message [characters]."""


def _make_repr() -> reprlib.Repr:
    r = reprlib.Repr()
    r.maxlevel, r.maxstring, r.maxother, r.maxlong = 3, 60, 60, 40
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = r.maxfrozenset = 6
    return r


_REPR = _make_repr()


def short_repr(value: Any, limit: int = MAX_REPR_CHARS) -> str:
    """``repr(value)``, bounded: never more than ``limit`` characters, whatever ``value`` is.

    Nested and cyclic values are cut by :mod:`reprlib` before they are rendered,
    so a huge (or alias-expanded) value costs no more than a small one.
    """
    try:
        text = _REPR.repr(value)
    except Exception:  # e.g. an int too long to convert to a string
        text = f"<{type(value).__name__}>"
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return text


def as_real(value: object) -> float | None:
    """``value`` as a finite Python float, or None when it is not one.

    None for booleans, non-numbers (strings included), NaN, infinities and integers
    too large for a float (``10**400``, as JSON-decoded input can carry).  numpy
    scalars (``np.float32``, ``np.int64``) become plain floats, so nothing numpy
    leaks into the values the core hands on.
    """
    if type(value) is float:  # the common case first: isfinite never raises on a float
        return value if math.isfinite(value) else None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    try:
        f = float(value)
    except (OverflowError, TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def check_finite(value: float, name: str) -> float:
    """Return ``value`` as float, or raise ConfigError naming ``name``."""
    try:
        ok = not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)
    except OverflowError:  # an int too large for a float
        ok = False
    if not ok:
        raise ConfigError(f"{name} must be a finite number, got {short_repr(value)}")
    return float(value)


def check_positive(value: float, name: str) -> float:
    """Return ``value`` if finite and > 0, else raise ConfigError naming ``name``."""
    v = check_finite(value, name)
    if v <= 0.0:
        raise ConfigError(f"{name} must be > 0, got {short_repr(value)}")
    return v


def check_non_negative(value: float, name: str) -> float:
    """Return ``value`` if finite and >= 0, else raise ConfigError naming ``name``."""
    v = check_finite(value, name)
    if v < 0.0:
        raise ConfigError(f"{name} must be >= 0, got {short_repr(value)}")
    return v


def check_in_range(
    value: float, name: str, low: float, high: float, *, low_open: bool = False
) -> float:
    """Return ``value`` if in [low, high] (or (low, high] with ``low_open``)."""
    v = check_finite(value, name)
    if (v <= low if low_open else v < low) or v > high:
        bracket = "(" if low_open else "["
        raise ConfigError(f"{name} must be in {bracket}{low}, {high}], got {short_repr(value)}")
    return v


def check_int_in_range(value: object, name: str, low: int, high: int) -> int:
    """Return ``value`` if an integer (not a bool) in [low, high], else raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"{name} must be an integer in [{low}, {high}], got {short_repr(value)}")
    return value


def check_choices(section: object, path: str) -> None:
    """Every ``Literal``-typed field of the dataclass ``section`` holds one of its choices."""
    hints = typing.get_type_hints(type(section))
    for f in dataclasses.fields(section):  # type: ignore[arg-type]
        hint = hints[f.name]
        if typing.get_origin(hint) is Literal:
            value = getattr(section, f.name)
            allowed = typing.get_args(hint)
            if value not in allowed:
                raise ConfigError(
                    f"{path}.{f.name} must be one of {list(allowed)}, got {short_repr(value)}"
                )


_FIELD_HINTS: dict[type[Any], tuple[tuple[str, Any], ...]] = {}


def _field_hints(cls: type[Any]) -> tuple[tuple[str, Any], ...]:
    """(name, resolved type) of each field of the dataclass ``cls``, resolved once."""
    hints = _FIELD_HINTS.get(cls)
    if hints is None:
        resolved = typing.get_type_hints(cls)
        hints = tuple((f.name, resolved[f.name]) for f in dataclasses.fields(cls))
        _FIELD_HINTS[cls] = hints
    return hints


def check_fields(section: object, path: str) -> None:
    """Every field of the dataclass ``section`` holds a value of its declared type.

    ``bool``, ``int`` (not a bool), ``float`` (an int or a float, not a bool), ``str``,
    a nested section (an instance of its dataclass), ``X | None``, and ``Literal``
    choices (as :func:`check_choices`).  Ranges are the section's own checks; a field
    of any other type is left to them.  ``path`` names the section in messages
    ('drp', 'state_machine.stability'; '' for the root).
    """
    cls: type[Any] = type(section)
    for name, hint in _field_hints(cls):
        _check_type(getattr(section, name), hint, f"{path}.{name}" if path else name)


def _check_type(value: Any, hint: Any, where: str) -> None:
    origin = typing.get_origin(hint)
    if origin is Literal:
        if value not in typing.get_args(hint):
            raise ConfigError(f"{where} must be one of {list(typing.get_args(hint))}, "
                              f"got {short_repr(value)}")
        return
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(hint)
        if value is None and type(None) in args:
            return
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            _check_type(value, rest[0], where)
        return
    if hint is bool:
        ok, want = isinstance(value, bool), "true or false"
    elif hint is int:
        ok, want = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif hint is float:
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        want = "a number"
    elif hint is str:
        ok, want = isinstance(value, str), "a string"
    elif isinstance(hint, type) and dataclasses.is_dataclass(hint):
        ok, want = isinstance(value, hint), f"a {hint.__name__}"
    else:
        return
    if not ok:
        raise ConfigError(f"{where} must be {want}, got {short_repr(value)}")
