"""Water profiles: the beam attenuation and contrast of a pool or a sea, and nothing else.

Contrast over a path of length R follows C(R) = C0 * exp(-c R), with c the
beam attenuation coefficient [1/m] and C0 the diver's inherent contrast
against the background (docs/sources.md#water).  The bundled profiles are
``adroc/sim/profiles/water/<name>.toml``, and each value there states its
source or says that it is an assumption.

A water profile names the perception profile that goes with it
(``perception = "clear"``: the detector's and pose estimator's figures, see
:mod:`adroc.sim.perception.profile`), so a scenario's ``pool = "cloudy"``
chooses both.  A user profile is a TOML file with the same keys;
``preset = "clear"`` at its top level starts from a bundled profile (or another file) and
overrides only the keys it names (see :mod:`adroc.sim.profile_files`; the older ``base =``
still works).  A ``perception``
path in a user file is relative to that file.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adroc._validate import check_in_range, check_non_negative
from adroc.errors import ConfigError
from adroc.sim.profile_files import build_flat, bundled_names, is_path, profile_data

_MOVED = ("detector", "pose", "lag", "reference_image_width_px")
"""Keys of the old combined water profile that now belong to a perception profile."""


@dataclass(frozen=True)
class WaterProfile:
    """One pool or sea: its optics, and the name of its perception profile."""

    name: str
    description: str
    beam_attenuation_per_m: float
    """Beam attenuation coefficient c [1/m]."""
    inherent_contrast: float
    """C0: the diver's contrast against the background at zero range."""
    perception: str
    """The perception profile that goes with this water: a bundled name or a path."""

    def __post_init__(self) -> None:
        check_non_negative(self.beam_attenuation_per_m, "beam_attenuation_per_m")
        check_in_range(self.inherent_contrast, "inherent_contrast", 0.0, 1.0, low_open=True)
        if not self.perception:
            raise ConfigError("perception must name a perception profile, got ''")

    def contrast(self, range_m: float) -> float:
        """Apparent contrast C0 * exp(-c R) at range ``range_m`` [m]."""
        return self.inherent_contrast * math.exp(-self.beam_attenuation_per_m * range_m)

    @property
    def black_target_visibility_m(self) -> float:
        """Horizontal visibility of a black target, about 4.6 / c [m] (docs/sources.md#water)."""
        c = self.beam_attenuation_per_m
        return math.inf if c == 0.0 else 4.6 / c


def water_profile_from_dict(data: Mapping[str, Any]) -> WaterProfile:
    """Build and validate a :class:`WaterProfile` from plain data (no ``base`` key)."""
    moved = [k for k in _MOVED if isinstance(data, Mapping) and k in data]
    if moved:
        raise ConfigError(f"{', '.join(moved)} no longer belong in a water profile: they are "
                          "a perception profile's (adroc/sim/profiles/perception/); name one "
                          "with perception = \"clear\" or a path")
    return build_flat(WaterProfile, data, "", {}, strings=("name", "description", "perception"))


def water_profile_names() -> list[str]:
    """Names of the bundled profiles (``clear``, ``cloudy``)."""
    return list(bundled_names("water"))


@functools.cache
def _bundled_profile(name: str) -> WaterProfile:
    """A bundled profile, parsed once per process (profiles are frozen)."""
    data, _ = profile_data("water", name)
    return water_profile_from_dict(data)


def load_water_profile(name_or_path: str | Path) -> WaterProfile:
    """Load a bundled profile by name (``"clear"``, ``"cloudy"``) or a TOML file by path.

    A relative ``perception`` path in a file is made relative to that file.

    Raises
    ------
    ConfigError
        For an unknown name, an unreadable or malformed file, or an unknown,
        missing or out-of-range key (the message names the key and value).
    """
    if not is_path(name_or_path):
        return _bundled_profile(str(name_or_path))
    data, path = profile_data("water", name_or_path)
    assert path is not None
    perception = data.get("perception")
    if isinstance(perception, str) and is_path(perception) and not Path(perception).is_absolute():
        data["perception"] = str(path.parent / perception)
    try:
        return water_profile_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"water profile {str(path)!r}: {exc}") from exc
