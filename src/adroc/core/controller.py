"""The approach controller: three PID axes on the errors of eqs. 2-4 (paper §IV-C)."""

from __future__ import annotations

import math

from adroc.config import ControllerConfig, YawFirstConfig
from adroc.core.degraded import ThrusterFaultDetector, ZigZag
from adroc.core.drp import is_fresh
from adroc.core.pid import PID
from adroc.core.surge_profile import (
    ClosingSpeed,
    ModelSpeed,
    lead_pseudo_distance,
    speed_feedback,
    surge_profile_command,
)
from adroc.types import DRP, Command


class ApproachController:
    """Visual servoing on the DRP: surge on 1 - PD, yaw and pitch on the target point.

    The controller computes on every update, enabled or not (as the paper
    describes), but :attr:`command` is non-zero only while it is enabled.  A DRP
    whose perception input is older than ``drp_timeout_s`` (the observation's age,
    not the estimate's), or none at all, gives a zero command and resets the PID
    states.  Every axis is capped to ±``speed_cap`` in both
    directions.

    The ADROC+ behaviours (each off by default, :mod:`adroc.config.control`): a gain
    schedule over PD (``schedule``), a constant-deceleration surge profile on
    ``1/PD - 1`` (``surge_profile``), surge scaled down at large bearing errors
    (``yaw_first``), a back-off when any PD says the diver is near (``proximity_guard``),
    a limit on how fast the PD it acts on may say the diver moved away
    (``max_recede_per_s``, :class:`RecedeLimit`) and, once a failed rear thruster is
    detected, a zig-zag on the other (``degraded``, :mod:`adroc.core.degraded`).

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
        self._model = ModelSpeed() if self._profile is not None \
            and self._profile.speed_gain > 0.0 and self._profile.speed_model_accel_m_s2 > 0.0 \
            else None
        """The predicted surge speed (``surge_profile.speed_model_accel_m_s2``), else None;
        it runs on the commands emitted in every state, and no reset forgets it (the vehicle
        does not stop because the controller forgot)."""
        guard = config.proximity_guard
        self._guard_pd = guard.max_pseudo_distance
        self._guard_reverse = guard.reverse_command * cap
        degraded = config.degraded
        self.fault_detector = ThrusterFaultDetector(degraded) if degraded.enabled else None
        """The failed-thruster detector of ``degraded.enabled`` (else None)."""
        self._zigzag = ZigZag(degraded, cap)
        self._recede = RecedeLimit(config.max_recede_per_s) if config.max_recede_per_s > 0.0 \
            else None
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
        if self.fault_detector is not None:  # a failed thruster stays failed
            self.fault_detector.reset()
        self._zigzag.reset()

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
        the PIDs unless ``reset_on_timeout`` is off.  A DRP whose PD is not a positive
        number, or whose errors are not finite, resets them and gives zero: a PD <= 0
        would read as a diver beyond every distance, and the paper's P term would
        surge at the cap.
        """
        if self._model is not None:
            assert self._profile is not None
            self._model.advance(self._profile, self.command.surge, t)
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
        pd = drp.pseudo_distance
        e_yaw, e_pitch = drp.error_yaw, drp.error_pitch  # eqs. 3-4
        if not (0.0 < pd < math.inf and math.isfinite(e_yaw) and math.isfinite(e_pitch)):
            self.reset()  # no distance has a PD <= 0: act on none (judged before any limit)
            return self.command
        if self._recede is not None:
            pd = self._recede.limit(pd, t)
        e_fwd = 1.0 - pd  # eq. 2, on the PD the limit allows
        if self._schedule is None:
            u_s = self.surge.update(e_fwd, dt)
            u_y = self.yaw.update(e_yaw, dt)
            u_p = self.pitch.update(e_pitch, dt)
        else:
            sch = self._schedule
            u_s = self.surge.update(e_fwd, dt, sch.scale("surge", pd))
            u_y = self.yaw.update(e_yaw, dt, sch.scale("yaw", pd))
            u_p = self.pitch.update(e_pitch, dt, sch.scale("pitch", pd))
        if self._profile is not None:
            prof = self._profile
            if prof.speed_gain > 0.0:
                v_m_s = self._closing.update(prof, pd, dt) if self._model is None \
                    else self._model.speed_m_s
                pd = lead_pseudo_distance(prof, pd, v_m_s)
                u_s = surge_profile_command(prof, pd, self._cap)
                u_s = speed_feedback(prof, u_s, v_m_s, self._cap)
            else:
                u_s = surge_profile_command(prof, pd, self._cap)
        if self._yaw_first is not None:
            u_s *= yaw_first_scale(self._yaw_first, e_yaw)
        if self._guard_pd > 0.0 and nearest_pseudo_distance(drp) > self._guard_pd:
            u_s = -self._guard_reverse  # the diver is much nearer than ideal: back off
        if self.surge.samples < self._min_samples:
            self._raw = Command.zero()
        elif self.fault_detector is not None:
            self._raw = self._degraded_command(e_yaw, drp.observed_at_s,
                                               Command(u_s, u_y, u_p), t)
        else:
            self._raw = Command(u_s, u_y, u_p)  # each already within ±speed_cap
        return self.command

    def _degraded_command(self, error_yaw: float, observed_at_s: float, healthy: Command,
                          t: float) -> Command:
        """``healthy``, or the zig-zag once a rear thruster is taken as failed."""
        detector = self.fault_detector
        assert detector is not None
        side = detector.update(error_yaw, observed_at_s, self.command, t)  # the acting command
        if side == 0:
            return healthy
        if self._zigzag.timed_out(t):  # it did not turn as a one-thruster vehicle must
            detector.withdraw(t)
            self._zigzag.reset()
            return healthy
        return self._zigzag.command(side, error_yaw, healthy.surge, healthy.pitch, t)

    @property
    def recede_limited(self) -> int:
        """How many DRPs' PDs ``max_recede_per_s`` held nearer than they read (0 when off)."""
        return 0 if self._recede is None else self._recede.limited

    @property
    def raw_command(self) -> Command:
        """What the controller computes, whether enabled or not."""
        return self._raw

    @property
    def command(self) -> Command:
        """What the controller emits: the raw command while enabled, else zero."""
        return self._raw if self.enabled else Command.zero()


class RecedeLimit:
    """The PD the controller acts on, which may say the diver receded only so fast.

    In ideal distances (``1 / PD``: 1 at the ideal distance, 2 twice as far), the output
    grows by at most ``rate`` a second since the last output; a nearer reading is taken
    at once, and one within the limit is returned unchanged.  A PD at or below 0 reads as
    infinitely far.  NaN is returned as it is (the controller then resets), and a clock
    that went back gives the reading unlimited (there is no time to allow for).
    """

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self._last: tuple[float, float] | None = None  # (time [s], ideal distances)
        self.limited = 0
        """How many readings were held nearer than they said."""

    def limit(self, pd: float, t: float) -> float:
        """The PD at ``t`` [s] for the reading ``pd``: ``pd``, or nearer if it receded too fast."""
        if math.isnan(pd):
            return pd
        d = 1.0 / pd if pd > 0.0 else math.inf
        last = self._last
        if last is not None and t >= last[0]:
            allowed = last[1] + self.rate * (t - last[0])
            if d > allowed:
                d, pd = allowed, (1.0 / allowed if allowed > 0.0 else math.inf)
                self.limited += 1
        self._last = (t, d)
        return pd


def nearest_pseudo_distance(drp: DRP) -> float:
    """The largest (nearest) of the DRP's PD and the box and pose PDs it carries."""
    pds = [drp.pseudo_distance]
    if drp.components is not None:
        pds += [p for p in (drp.components.box_pd, drp.components.pose_pd)
                if p is not None and math.isfinite(p)]
    return max(pds)


def yaw_first_scale(config: YawFirstConfig, error_yaw: float) -> float:
    """Surge's factor at bearing error ``error_yaw``: 1 up to ``start``, 0 from ``stop``."""
    a = abs(error_yaw)
    if a <= config.start:
        return 1.0
    if a >= config.stop:
        return 0.0
    return (config.stop - a) / (config.stop - config.start)
