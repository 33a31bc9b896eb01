"""From the core's :class:`~adroc.types.Command` to ArduSub pilot input, and back.

The one mapping from the core's axes to the vehicle's is :func:`pilot_axes`;
everything else encodes or decodes its result:

* MANUAL_CONTROL (ArduSub's joystick message): x forward, y lateral, r yaw in
  +-1000; z throttle in 0..1000 with 500 neutral; pitch in the MAVLink 2
  extension field ``s`` (``enabled_extensions`` bit 0).
* RC_CHANNELS_OVERRIDE: ``1500 + pwm_per_unit_us * value`` on the channel a
  channel map gives each axis, rounded to the nearest microsecond (LoCO's
  pilot truncated with ``int()``, which is not symmetric about 1500).

Signs (ArduSub's pilot conventions, ``docs/sources.md#vehicle-link``): forward
+ ahead, lateral + to starboard, throttle + up, yaw + turns to starboard
(clockwise seen from above), pitch + nose up, roll + starboard down.  The
core's conventions (``adroc.types.Command``) are surge + forward, yaw + to
starboard, pitch + nose up, so every sign is kept; only the axis ADROC's pitch
drives is a choice (``vehicle_link.pitch_axis``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from adroc.config.vehicle_link import PitchAxis
from adroc.errors import ConfigError, InputError
from adroc.types import Command

AXES = ("pitch", "roll", "throttle", "yaw", "forward", "lateral")
"""ArduSub's pilot axes, in the order of its default RCMAP (RC1 .. RC6)."""

NEUTRAL_PWM_US = 1500
MIN_PWM_US, MAX_PWM_US = 1100, 1900
MANUAL_SCALE = 1000
"""MANUAL_CONTROL's full stick."""


@dataclass(frozen=True, slots=True)
class PilotAxes:
    """ArduSub pilot input, each axis in [-1, 1] (signs in the module docstring)."""

    forward: float = 0.0
    lateral: float = 0.0
    throttle: float = 0.0
    yaw: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0

    def get(self, axis: str) -> float:
        """The value of ``axis`` (one of :data:`AXES`)."""
        value: float = getattr(self, axis)
        return value

    def is_neutral(self) -> bool:
        """True when every axis is 0."""
        return all(self.get(a) == 0.0 for a in AXES)


NEUTRAL = PilotAxes()


def _capped(value: float, cap: float) -> float:
    return max(-cap, min(cap, value)) if math.isfinite(value) else 0.0


def pilot_axes(command: Command, pitch_axis: PitchAxis, cap: float) -> PilotAxes:
    """The vehicle's pilot axes for the core's ``command``: the one core-to-vehicle mapping.

    surge -> forward, yaw -> yaw, pitch -> throttle ('heave') or pitch ('pitch');
    each axis clamped symmetrically to [-cap, cap] (the paper's speed cap).
    """
    if not 0.0 < cap <= 1.0:
        raise ConfigError(f"cap must be in (0, 1], got {cap!r}")
    surge, yaw, pitch = (_capped(v, cap) for v in (command.surge, command.yaw, command.pitch))
    if pitch_axis == "heave":
        return PilotAxes(forward=surge, yaw=yaw, throttle=pitch)
    if pitch_axis == "pitch":
        return PilotAxes(forward=surge, yaw=yaw, pitch=pitch)
    raise ConfigError(f"pitch_axis must be 'pitch' or 'heave', got {pitch_axis!r}")


# -- MANUAL_CONTROL ------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class ManualControl:
    """MANUAL_CONTROL's fields: x, y, r in +-1000, z in 0..1000 (500 neutral), s (pitch)."""

    x: int
    y: int
    z: int
    r: int
    s: int = 0
    enabled_extensions: int = 0
    """Bit 0: ``s`` (pitch) is valid; bit 1: ``t`` (roll)."""


def manual_control(axes: PilotAxes) -> ManualControl:
    """Encode ``axes`` as MANUAL_CONTROL fields."""
    s = round(MANUAL_SCALE * axes.pitch)
    return ManualControl(
        x=round(MANUAL_SCALE * axes.forward), y=round(MANUAL_SCALE * axes.lateral),
        z=500 + round(500 * axes.throttle), r=round(MANUAL_SCALE * axes.yaw),
        s=s, enabled_extensions=1 if s else 0,
    )


def axes_from_manual_control(x: int, y: int, z: int, r: int, s: int = 0,
                             enabled_extensions: int = 0) -> PilotAxes:
    """Decode MANUAL_CONTROL fields (the vehicle's side); out-of-range values are clamped."""
    def unit(v: float) -> float:
        return max(-1.0, min(1.0, v))

    pitch = unit(s / MANUAL_SCALE) if enabled_extensions & 1 else 0.0
    return PilotAxes(forward=unit(x / MANUAL_SCALE), lateral=unit(y / MANUAL_SCALE),
                     throttle=unit((z - 500) / 500), yaw=unit(r / MANUAL_SCALE),
                     pitch=pitch)


# -- RC override ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class ChannelMap:
    """Which RC channel (1-based) carries each pilot axis, and with which sign."""

    name: str
    channels: Mapping[str, tuple[int, float]]
    """axis -> (channel, sign)."""

    def __post_init__(self) -> None:
        used = [c for c, _ in self.channels.values()]
        if len(set(used)) != len(used):
            raise ConfigError(f"channel map {self.name!r} uses a channel twice: {used}")
        for axis, (channel, sign) in self.channels.items():
            if axis not in AXES or not 1 <= channel <= 8 or sign not in (1.0, -1.0):
                raise ConfigError(f"channel map {self.name!r}: bad entry {axis!r} -> "
                                  f"({channel!r}, {sign!r})")


CHANNEL_MAPS = {
    # ArduSub's default RCMAP_PITCH 1, _ROLL 2, _THROTTLE 3, _YAW 4, _FORWARD 5, _LATERAL 6.
    "ardusub": ChannelMap("ardusub", {a: (i + 1, 1.0) for i, a in enumerate(AXES)}),
    # LoCO's pilot: RC1 = RC2 = 1500, RC3 <- pitch command, RC4 <- yaw, RC5 <- -surge
    # (docs/sources.md#vehicle-link).  With pitch_axis 'heave' ADROC's pitch is the throttle
    # axis, which ArduSub's default RCMAP reads from RC3.
    "loco": ChannelMap("loco", {"pitch": (1, 1.0), "roll": (2, 1.0), "throttle": (3, 1.0),
                                "yaw": (4, 1.0), "forward": (5, -1.0)}),
}


def channel_map(name: str) -> ChannelMap:
    """A channel map by name (:data:`CHANNEL_MAPS`)."""
    try:
        return CHANNEL_MAPS[name]
    except KeyError:
        raise ConfigError(f"unknown channel map {name!r}; available: "
                          f"{', '.join(sorted(CHANNEL_MAPS))}") from None


def rc_override(axes: PilotAxes, cmap: ChannelMap, pwm_per_unit_us: float = 400.0) -> list[int]:
    """Eight RC override values [us]: mapped axes around 1500, the other channels 0.

    0 means "no override" in RC_CHANNELS_OVERRIDE (MAVLink 1 channels 1-8), so
    the autopilot keeps its own value there.  The axes must already be capped
    (see :func:`pilot_axes`); the result is also kept within 1100..1900.
    """
    out = [0] * 8
    for axis, (channel, sign) in cmap.channels.items():
        pwm = NEUTRAL_PWM_US + round(pwm_per_unit_us * sign * axes.get(axis))
        out[channel - 1] = max(MIN_PWM_US, min(MAX_PWM_US, pwm))
    return out


def axes_from_rc(channels: Sequence[int], reversed_channels: frozenset[int] = frozenset(),
                 pwm_per_unit_us: float = 400.0) -> PilotAxes:
    """Decode RC override channels with ArduSub's default RCMAP (the vehicle's side).

    0 and 65535 (UINT16_MAX, "ignore") leave an axis neutral; ``reversed_channels``
    (1-based) are read reversed, as ArduSub's ``RCn_REVERSED``.
    """
    if len(channels) < 6:
        raise InputError(f"RC override needs at least 6 channels, got {len(channels)}")
    values = {}
    for i, axis in enumerate(AXES):
        pwm = channels[i]
        if pwm in (0, 65535):
            values[axis] = 0.0
            continue
        v = max(-1.0, min(1.0, (pwm - NEUTRAL_PWM_US) / pwm_per_unit_us))
        values[axis] = -v if (i + 1) in reversed_channels else v
    return PilotAxes(**values)
