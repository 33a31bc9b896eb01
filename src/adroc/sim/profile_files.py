"""Where the simulator's profiles come from: one resolver, "bundled name or path", for all kinds.

Three kinds of profile ship with the package, one folder each under
``adroc/sim/profiles/``:

- ``vehicles/``: a vehicle's mass, damping and thrusters (``--vehicle loco``);
- ``water/``: a pool's or a sea's optics (``pool = "clear"``); the water file
  names the perception profile that goes with it (``perception = "clear"``);
- ``perception/``: the simulated detector's and pose estimator's figures and the
  system lag (rates, latency, stalls).

A profile is named either by a bundled name (``"loco"``, ``"clear"``) or by the
path of a TOML file.  A file may start from a bundled profile of its kind with
``preset = "NAME"`` (or a path; the older ``base =`` still works) at its top level and
override only the keys it names.  The
kinds' builders (:func:`adroc.sim.vehicle.profile.load_vehicle_profile`,
:func:`adroc.sim.water.load_water_profile`,
:func:`adroc.sim.perception.profile.load_perception_profile`) turn the data into
validated dataclasses.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

from adroc._validate import check_finite
from adroc.config.files import DataFiles
from adroc.errors import ConfigError

KINDS = {"vehicle": "vehicles", "water": "water", "perception": "perception"}
"""Profile kind -> its folder under ``adroc/sim/profiles``."""

_FILES = {
    kind: DataFiles(what=f"{kind} profile", kind=f"{kind} profile", package="adroc",
                    folder=f"sim/profiles/{folder}", suffixes=(".toml",), legacy_key="base")
    for kind, folder in KINDS.items()
}
"""The one builder for data files (:class:`adroc.config.files.DataFiles`), one family a kind."""


def _files(kind: str) -> DataFiles:
    if kind not in _FILES:
        raise ValueError(f"unknown profile kind {kind!r}; known: {', '.join(KINDS)}")
    return _FILES[kind]


def bundled_names(kind: str) -> tuple[str, ...]:
    """Names of the bundled profiles of ``kind`` (``"vehicle"``, ``"water"``, ``"perception"``)."""
    return _files(kind).names()


def is_path(name_or_path: str | Path) -> bool:
    """Whether ``name_or_path`` names a file (a Path, a name with a suffix or a separator)."""
    return _FILES["vehicle"].is_path(name_or_path)


def bundled_data(kind: str, name: str) -> dict[str, Any]:
    """The data of the bundled profile ``name`` of ``kind`` (a fresh dict each call)."""
    return _files(kind).load(name)


def profile_data(kind: str, name_or_path: str | Path) -> tuple[dict[str, Any], Path | None]:
    """The data of a profile named by bundled name or path, and the file's path (None if bundled).

    A file's ``preset = "NAME or path"`` (the older ``base =`` still works, with a
    DeprecationWarning) is resolved here: the profile it names, of the same kind, with the
    file's keys laid over it (tables merged key by key).

    Raises
    ------
    ConfigError
        For an unknown name, an unreadable or malformed file, a bad ``preset`` or a cycle.
    """
    files = _files(kind)
    data = files.load(name_or_path)
    return data, (Path(name_or_path) if files.is_path(name_or_path) else None)


_T = TypeVar("_T")


def build_flat(cls: type[_T], data: Mapping[str, Any], where: str,
               sections: Mapping[str, type[Any]], strings: tuple[str, ...] = ("name", "description")
               ) -> _T:
    """Build a dataclass of numbers (and ``strings``) and ``sections`` (dataclasses of numbers).

    Unknown, missing or mistyped keys are named with their path (``detector.rate_hz``).
    """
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
            if fields[name].default is not dataclasses.MISSING:
                continue  # a newer, optional key: its default
            raise ConfigError(f"missing key {prefix}{name}")
        value = data[name]
        if name in sections and not where:
            kwargs[name] = build_flat(sections[name], value, name, {})
        elif name in strings:
            if not isinstance(value, str):
                raise ConfigError(f"{prefix}{name} must be a string, got {value!r}")
            kwargs[name] = value
        else:
            kwargs[name] = check_finite(value, f"{prefix}{name}")
    return cls(**kwargs)
