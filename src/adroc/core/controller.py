"""The approach controller: three PID axes on the errors of eqs. 2-4 (paper §IV-C)."""

from __future__ import annotations

import math

from adroc.config import ControllerConfig
from adroc.config_control import SurgeProfileConfig, YawFirstConfig
from adroc.core.drp import is_fresh
from adroc.core.pid import PID
from adroc.types import DRP, Command


class ApproachController:
    """Visual servoing on the DRP: surge on 1 - PD, yaw and pitch on the target point.

    The controller computes on every update, enabled or not (as the paper
    describes), but :attr:`command` is non-zero only while it is enabled.  A DRP
    whose perception input is older than ``drp_timeout_s`` (the observation's age,
    not the estimate's), or none at all, gives a zero command and resets the PID
    states.  Every axis is capped to ±``speed_cap`` in both
    directions.

    The ADROC+ behaviours (each off by default, :mod:`adroc.config_control`): a gain
    schedule over PD (``schedule``), a constant-deceleration surge profile on
    ``1/PD - 1`` (``surge_profile``) and surge scaled down at large bearing errors
    (``yaw_first``).

    Parameters
    ----------
    config
        The ``controller`` section of the configuration.
    """

    def __init__(self, config: ControllerConfig) -> None:
        self._config = config
        self._drp_timeout_s = config.drp_timeout_s
        self._timeout_inclusive = config.drp_timeout_inclusive
        self._age_from_estimate = config.drp_age_from == "estimate"
        self._every_tick = config.update == "every_tick"
        self._min_samples = config.min_samples
        cap = float(config.speed_cap)  # a float, so every PID output is one
        forms = {"derivative": config.derivative, "deadzone_on": config.deadzone_on}
        self.surge = PID(config.surge, cap, **forms)
        self.yaw = PID(config.yaw, cap, **forms)
        self.pitch = PID(config.pitch, cap, **forms)
        self._cap = cap
        self._schedule = config.schedule if config.schedule.enabled else None
        self._profile = config.surge_profile if config.surge_profile.enabled else None
        self._yaw_first = config.yaw_first if config.yaw_first.enabled else None
        self._closing = ClosingSpeed()
        self.enabled = False
        self._raw = Command.zero()
        self._last_t: float | None = None
        self._last_drp_t: float | None = None

    @property
    def config(self) -> ControllerConfig:
        """The ``controller`` section of the configuration (fixed at construction)."""
        return self._config

    def reset(self) -> None:
        """Reset all three axes."""
        self.surge.reset()
        self.yaw.reset()
        self.pitch.reset()
        self._raw = Command.zero()
        self._last_t = None
        self._last_drp_t = None
        self._closing = ClosingSpeed()

    def enable(self, enabled: bool) -> None:
        """Switch motion on (APPROACH) or off (every other state)."""
        if enabled and not self.enabled and self._config.reset_on_enable:
            self.reset()
        self.enabled = enabled

    def _fresh(self, drp: DRP, t: float) -> bool:
        stamp = drp.timestamp_s if self._age_from_estimate else drp.observed_at_s
        return is_fresh(stamp, t, self._drp_timeout_s, self._timeout_inclusive)

    def update(self, drp: DRP | None, t: float) -> Command:
        """Compute the command at time ``t`` [s] from the newest DRP (or None).

        With ``update = "every_tick"`` the PIDs advance on every call with the newest
        DRP, new or not; else only on a new one.  A stale DRP gives zero, and resets
        the PIDs unless ``reset_on_timeout`` is off.
        """
        if drp is None or not self._fresh(drp, t):
            if self._config.reset_on_timeout:
                self.reset()
            else:
                self._raw = Command.zero()
            return self.command
        if (not self._every_tick and self._last_drp_t is not None
                and drp.timestamp_s == self._last_drp_t):
            return self.command  # nothing new to act on: hold the last output
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        self._last_drp_t = drp.timestamp_s
        e_fwd, e_yaw, e_pitch = drp.error_forward, drp.error_yaw, drp.error_pitch
        if not (math.isfinite(e_fwd) and math.isfinite(e_yaw) and math.isfinite(e_pitch)):
            self.reset()
            return self.command
        if self._schedule is None:
            u_s = self.surge.update(e_fwd, dt)
            u_y = self.yaw.update(e_yaw, dt)
            u_p = self.pitch.update(e_pitch, dt)
        else:
            pd = drp.pseudo_distance
            sch = self._schedule
            u_s = self.surge.update(e_fwd, dt, _interpolate(sch.pd, sch.surge, pd))
            u_y = self.yaw.update(e_yaw, dt, _interpolate(sch.pd, sch.yaw, pd))
            u_p = self.pitch.update(e_pitch, dt, _interpolate(sch.pd, sch.pitch, pd))
        if self._profile is not None:
            prof = self._profile
            pd = drp.pseudo_distance
            if prof.speed_gain > 0.0:
                v_m_s = self._closing.update(prof, pd, dt)
                pd = lead_pseudo_distance(prof, pd, v_m_s)
                u_s = surge_profile_command(prof, pd, self._cap)
                u_s = speed_feedback(prof, pd, v_m_s, u_s, self._cap)
            else:
                u_s = surge_profile_command(prof, pd, self._cap)
        if self._yaw_first is not None:
            u_s *= yaw_first_scale(self._yaw_first, e_yaw)
        if self.surge.samples < self._min_samples:
            self._raw = Command.zero()
        else:
            self._raw = Command(u_s, u_y, u_p)  # each already within ±speed_cap
        return self.command

    @property
    def raw_command(self) -> Command:
        """What the controller computes, whether enabled or not."""
        return self._raw

    @property
    def command(self) -> Command:
        """What the controller emits: the raw command while enabled, else zero."""
        return self._raw if self.enabled else Command.zero()


def _interpolate(xs: tuple[float, ...], ys: tuple[float, ...], x: float) -> float:
    """Piecewise-linear ys over xs at x, held beyond the ends; 1 when ys is empty."""
    if not ys:
        return 1.0
    if x <= xs[0]:
        return ys[0]
    for k in range(1, len(xs)):
        if x <= xs[k]:
            w = (x - xs[k - 1]) / (xs[k] - xs[k - 1])
            return ys[k - 1] + w * (ys[k] - ys[k - 1])
    return ys[-1]


def surge_profile_command(config: SurgeProfileConfig, pseudo_distance: float, cap: float) -> float:
    """The surge command of the constant-deceleration profile at ``pseudo_distance``.

    ``e = 1/PD - 1`` (``(d - d_ideal) / d_ideal`` for a pinhole camera); the desired
    closing speed ``sqrt(2 a |e| d_nominal)`` is turned into the command whose steady
    speed it is, linear to 0 inside the braking zone, signed as ``e``, and limited to
    ``min(max_command, cap)``.  A PD that is not a positive finite number gives 0.
    """
    if not (math.isfinite(pseudo_distance) and pseudo_distance > 0.0):
        return 0.0
    e = 1.0 / pseudo_distance - 1.0
    magnitude = abs(e)
    zone = config.brake_zone
    planned = max(magnitude, zone)
    speed_m_s = math.sqrt(2.0 * config.deceleration_m_s2 * planned
                          * config.nominal_ideal_distance_m)
    ratio = min(speed_m_s / config.full_speed_m_s, 1.0)
    u = float(ratio ** (1.0 / config.speed_exponent))
    if magnitude < zone:
        u *= magnitude / zone
    u = min(u, config.max_command, cap)
    return u if e >= 0.0 else -u


def yaw_first_scale(config: YawFirstConfig, error_yaw: float) -> float:
    """Surge's factor at bearing error ``error_yaw``: 1 up to ``start``, 0 from ``stop``."""
    a = abs(error_yaw)
    if a <= config.start:
        return 1.0
    if a >= config.stop:
        return 0.0
    return (config.stop - a) / (config.stop - config.start)


def _planned_speed_m_s(config: SurgeProfileConfig, e: float) -> float:
    """The profile's closing speed [m/s] at distance-like error ``e`` (signed as ``e``)."""
    planned = max(abs(e), config.brake_zone)
    v = math.sqrt(2.0 * config.deceleration_m_s2 * planned * config.nominal_ideal_distance_m)
    if abs(e) < config.brake_zone:
        v *= abs(e) / config.brake_zone if config.brake_zone > 0.0 else 1.0
    return v if e >= 0.0 else -v


class ClosingSpeed:
    """The closing speed [m/s] from the rate of ``e = 1/PD - 1``, filtered.

    ``v = -d_nominal de/dt`` through a first-order filter of time constant ``speed_tau_s``.
    """

    def __init__(self) -> None:
        self._e: float | None = None
        self.speed_m_s = 0.0

    def update(self, config: SurgeProfileConfig, pseudo_distance: float, dt: float) -> float:
        """Take the newest PD ``dt`` [s] after the last one; return the filtered speed."""
        if not (math.isfinite(pseudo_distance) and pseudo_distance > 0.0):
            return self.speed_m_s
        e = 1.0 / pseudo_distance - 1.0
        if self._e is not None and dt > 0.0:
            raw = -config.nominal_ideal_distance_m * (e - self._e) / dt
            alpha = dt / (config.speed_tau_s + dt)
            self.speed_m_s += alpha * (raw - self.speed_m_s)
        self._e = e
        return self.speed_m_s


def lead_pseudo_distance(config: SurgeProfileConfig, pseudo_distance: float,
                         speed_m_s: float) -> float:
    """The PD ``lead_s`` ahead at the measured closing speed (perception's latency)."""
    if config.lead_s == 0.0 or not (math.isfinite(pseudo_distance) and pseudo_distance > 0.0
                                    and math.isfinite(speed_m_s)):
        return pseudo_distance
    e = 1.0 / pseudo_distance - 1.0 - config.lead_s * speed_m_s / config.nominal_ideal_distance_m
    return 1.0 / (1.0 + e) if e > -0.9 else 10.0  # 10: ten times closer than ideal


def speed_feedback(config: SurgeProfileConfig, pseudo_distance: float, speed_m_s: float,
                   u: float, cap: float) -> float:
    """``u`` plus ``speed_gain`` times the closing speed's shortfall from the profile's.

    Faster than planned gives less thrust, down to reverse (active braking); the result
    stays within ``min(max_command, cap)`` both ways.
    """
    if not (math.isfinite(pseudo_distance) and pseudo_distance > 0.0
            and math.isfinite(speed_m_s)):
        return u
    e = 1.0 / pseudo_distance - 1.0
    shortfall = (_planned_speed_m_s(config, e) - speed_m_s) / config.full_speed_m_s
    limit = min(config.max_command, cap)
    return max(-limit, min(limit, u + config.speed_gain * shortfall))
