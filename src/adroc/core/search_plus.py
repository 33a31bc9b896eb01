"""ADROC+ SEARCH strategies (issue 15, item 4), registered in :mod:`adroc.core.search`.

All three turn at one rate, chosen so that a diver stays in view for at least
``frames_in_view`` detector frames while the view sweeps past:

    rate = hfov / (frames_in_view / detector_rate_hz)

and the yaw command is the one whose steady turn rate that is, from the vehicle's
command-to-rate model ``rate = yaw_rate_full_rad_s * command ** yaw_rate_exponent``
(docs/sources.md#plus-control).

* :class:`ContinuousSweep` turns at that rate, in the direction of ``yaw``'s sign;
* :class:`LastSeenTurn` turns towards the bearing where the diver was last seen (the
  last DRP the state machine hands over on entry; the sign of ``yaw`` without one);
* :class:`ExpandingSweep` sweeps back and forth about the last-seen bearing with a
  half-width growing by ``expand_step_deg`` per sweep, from ``expand_first_deg``, keeping
  its heading by dead reckoning on its own commands; once the half-width passes 180°
  it keeps turning one way, and so it does from the start when it is handed no DRP
  (nothing seen yet: no bearing to expand about).
"""

from __future__ import annotations

import math

from adroc.config import SearchConfig
from adroc.types import DRP, Command


def sweep_rate_rad_s(config: SearchConfig) -> float:
    """The turn rate [rad/s] that keeps a diver in view for ``frames_in_view`` frames."""
    return math.radians(config.hfov_deg) * config.detector_rate_hz / config.frames_in_view


def yaw_command_for_rate(config: SearchConfig, rate_rad_s: float) -> float:
    """The yaw command (0..1) whose steady turn rate is ``rate_rad_s`` (1 if out of reach)."""
    ratio = min(abs(rate_rad_s) / config.yaw_rate_full_rad_s, 1.0)
    return float(ratio ** (1.0 / config.yaw_rate_exponent))


def rate_for_yaw_command(config: SearchConfig, command: float) -> float:
    """The steady turn rate [rad/s] of a yaw command (the inverse of the above)."""
    return float(config.yaw_rate_full_rad_s * min(abs(command), 1.0) ** config.yaw_rate_exponent)


def last_seen_bearing_rad(drp: DRP, hfov_deg: float) -> float:
    """The bearing of a DRP's target point from the optical axis [rad], + to starboard."""
    half_width_px = 0.5 * drp.image_width_px
    focal_px = half_width_px / math.tan(math.radians(hfov_deg) / 2.0)
    offset_px = drp.target_x_px - half_width_px
    if not math.isfinite(offset_px):
        return 0.0
    return math.atan2(offset_px, focal_px)


def _direction(config: SearchConfig) -> float:
    return -1.0 if config.yaw < 0.0 else 1.0


class ContinuousSweep:
    """Turn continuously at the field-of-view rate, in the direction of ``yaw``'s sign."""

    def __init__(self, config: SearchConfig) -> None:
        self.rate_rad_s = sweep_rate_rad_s(config)
        magnitude = yaw_command_for_rate(config, self.rate_rad_s)
        self._turn = Command(yaw=_direction(config) * magnitude)

    def enter(self, t: float, last_drp: DRP | None = None) -> None:
        """Nothing to restart: the sweep is the same from every entry."""

    def tick(self, t: float) -> None:
        """Nothing to advance."""

    def command(self, t: float) -> Command:
        """The sweep's constant turn."""
        return self._turn


class LastSeenTurn:
    """Turn at the field-of-view rate towards where the diver was last seen."""

    def __init__(self, config: SearchConfig) -> None:
        self.rate_rad_s = sweep_rate_rad_s(config)
        self._magnitude = yaw_command_for_rate(config, self.rate_rad_s)
        self._default = _direction(config)
        self._command = Command(yaw=self._default * self._magnitude)

    def enter(self, t: float, last_drp: DRP | None = None) -> None:
        """Choose the direction: the side of the image the last DRP's target was on."""
        direction = self._default
        if last_drp is not None:
            e = last_drp.error_yaw
            if math.isfinite(e) and e != 0.0:
                direction = 1.0 if e > 0.0 else -1.0
        self._command = Command(yaw=direction * self._magnitude)

    def tick(self, t: float) -> None:
        """Nothing to advance: the turn holds its direction."""

    def command(self, t: float) -> Command:
        """The turn chosen on entry."""
        return self._command


class ExpandingSweep:
    """Sweeps of growing half-width about the last-seen bearing, by dead reckoning.

    The heading (relative to the heading at entry, + to starboard) is integrated from
    the modelled rate of the behaviour's own command at every state-machine tick.
    """

    def __init__(self, config: SearchConfig) -> None:
        self._config = config
        self.rate_rad_s = sweep_rate_rad_s(config)
        self._magnitude = yaw_command_for_rate(config, self.rate_rad_s)
        # The rate the command actually gives (it may be capped at a full command).
        self._modelled_rate = rate_for_yaw_command(config, self._magnitude)
        self._first = math.radians(config.expand_first_deg)
        self._step = math.radians(config.expand_step_deg)
        self.enter(0.0)

    def enter(self, t: float, last_drp: DRP | None = None) -> None:
        """Centre the pattern on the last-seen bearing; first sweep towards its side."""
        centre = 0.0
        direction = _direction(self._config)
        half_width = 2.0 * math.pi  # no bearing to expand about: keep turning
        if last_drp is not None:
            half_width = self._first
            centre = last_seen_bearing_rad(last_drp, self._config.hfov_deg)
            if centre != 0.0:
                direction = 1.0 if centre > 0.0 else -1.0
        self.centre_rad = centre
        self.heading_rad = 0.0
        self.half_width_rad = half_width
        self.direction = direction
        self.sweeps = 0
        self._last_t = t

    def tick(self, t: float) -> None:
        """Advance the dead-reckoned heading; turn back at the end of each sweep."""
        dt = t - self._last_t
        self._last_t = t
        if not (math.isfinite(dt) and dt > 0.0):
            return
        self.heading_rad += self.direction * self._modelled_rate * dt
        if self.half_width_rad > math.pi:
            return  # the pattern has covered the circle: keep turning
        end = self.centre_rad + self.direction * self.half_width_rad
        if self.direction * (self.heading_rad - end) >= 0.0:
            self.direction = -self.direction
            self.half_width_rad += self._step
            self.sweeps += 1

    def command(self, t: float) -> Command:
        """Turn in the current sweep's direction."""
        return Command(yaw=self.direction * self._magnitude)
