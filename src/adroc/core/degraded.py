"""Approaching on one rear thruster: detection and a zig-zag (``controller.degraded``).

A vehicle that yaws by differential rear thrust has, per rear thruster, the setpoint
``surge + yaw`` (port) or ``surge - yaw`` (starboard).  When one fails, every force the
other makes comes with a fixed torque: forward thrust turns the nose towards the dead
side, reverse thrust away from it, and any constant command drives a circle.

:class:`ThrusterFaultDetector` tells this from what the core sees: its own commands and
the diver's image bearing.  Where the healthy vehicle and a one-thruster one would turn
opposite ways (or the healthy one not at all), the bearing says which it is.

:class:`ZigZag` then drives the survivor alone: strong pulses in the direction the
approach wants, weak ones back, each held until the bearing error has crossed to the
other side of the image centre.  A turn rate grows as the square root of thrust and the
surge impulse as thrust, so a cycle with no net turn still nets progress.

Sides are signs: ``+1`` the port thruster failed (forward thrust moves the diver towards
the image's right), ``-1`` the starboard one (towards the left).
"""

from __future__ import annotations

import math

from adroc.config import DegradedConfig
from adroc.types import Command

PORT_FAILED = 1
"""The port thruster failed: the starboard one's forward thrust turns the nose to port."""
STARBOARD_FAILED = -1
"""The starboard thruster failed: the port one's forward thrust turns the nose to starboard."""
SIDE_NAMES = {PORT_FAILED: "port", STARBOARD_FAILED: "starboard"}
"""The thruster each side names, as the fault events and the diagnostics say it."""
WITHDRAWN = "withdrawn"
"""The event of a detection taken back; the others are ``"<side name> failed"``."""


def survivor_setpoint(side: int, surge: float, yaw: float) -> float:
    """The surviving thruster's setpoint when ``side`` failed (``surge -+ yaw``)."""
    return surge - yaw if side == PORT_FAILED else surge + yaw


class ThrusterFaultDetector:
    """Evidence, per side, that a rear thruster has failed; latched once it suffices.

    :meth:`update` takes the bearing error (``error_yaw``, image widths, positive with
    the diver to the right) and the command that has been acting since the last update.
    Under "``side`` failed" the bearing moves at ``side * sign(c)`` (``c`` the survivor's
    setpoint); healthy, at ``-sign(yaw)``.  Evidence is gathered only where the two do
    not agree.
    """

    def __init__(self, config: DegradedConfig) -> None:
        self._config = config
        self.failed_side = 0
        """The side taken as failed (:data:`PORT_FAILED`, :data:`STARBOARD_FAILED`), or 0."""
        self.evidence_s = {PORT_FAILED: 0.0, STARBOARD_FAILED: 0.0}
        """Evidence per side [s]."""
        self.events: list[tuple[float, str]] = []
        """Every decision, in order: (time [s], ``"port failed"``, ``"starboard failed"``
        or ``"withdrawn"``), so that a log can say when and why the approach changed."""
        self.reset()

    def reset(self) -> None:
        """Forget the filters (a gap in the bearing); the evidence and the latch stay."""
        self._last_t: float | None = None
        self._last_obs_s: float | None = None
        self._settled_s = math.inf
        self._last_error = 0.0
        self._rate = 0.0
        self._surge = 0.0
        self._yaw = 0.0

    def withdraw(self, t: float) -> None:
        """At ``t`` [s] the vehicle does not behave as a one-thruster one: no side is failed."""
        if self.failed_side != 0:
            self.events.append((t, WITHDRAWN))
        self.failed_side = 0
        self.evidence_s = {PORT_FAILED: 0.0, STARBOARD_FAILED: 0.0}

    @property
    def bearing_rate(self) -> float:
        """The low-passed rate of the bearing error [image widths/s]."""
        return self._rate

    def update(self, error_yaw: float, observed_at_s: float, command: Command,
               t: float) -> int:
        """Take the bearing observed at ``observed_at_s`` and the command acting until ``t``.

        Only a new observation moves the bearing rate (a filter's prediction between
        observations, or past the image border, says nothing about the vehicle).
        Returns the failed side (0: none).
        """
        cfg = self._config
        if self._last_t is not None and t > self._last_t:
            w = 1.0 - math.exp(-(t - self._last_t) / cfg.tau_s)
            self._surge += w * (command.surge - self._surge)
            self._yaw += w * (command.yaw - self._yaw)
        if self._last_t is None:  # the commands before were not this controller's
            self._settled_s = t + 2.0 * cfg.tau_s
        self._last_t = t
        if self._last_obs_s is None or not observed_at_s > self._last_obs_s:
            if self._last_obs_s is None:
                self._last_obs_s, self._last_error = observed_at_s, error_yaw
            return self.failed_side
        dt = observed_at_s - self._last_obs_s
        w = 1.0 - math.exp(-dt / cfg.tau_s)
        self._rate += w * ((error_yaw - self._last_error) / dt - self._rate)
        self._last_obs_s, self._last_error = observed_at_s, error_yaw
        if self.failed_side == 0 and t >= self._settled_s:
            for side in (PORT_FAILED, STARBOARD_FAILED):
                self._weigh(side, dt)
            if self.failed_side != 0:
                self.events.append((t, f"{SIDE_NAMES[self.failed_side]} failed"))
        return self.failed_side

    def _weigh(self, side: int, dt: float) -> None:
        cfg = self._config
        c = survivor_setpoint(side, self._surge, self._yaw)
        if abs(c) < cfg.min_setpoint:
            return
        turn = side * math.copysign(1.0, c)  # the bearing's direction under this hypothesis
        if -self._yaw * turn > 0.0:  # the healthy vehicle would move it the same way
            return
        rate = self._rate * turn
        if rate > cfg.max_bearing_rate * math.sqrt(abs(c)):
            return  # faster than one thruster can turn the vehicle: pushed from outside
        if rate >= cfg.min_bearing_rate:
            self.evidence_s[side] += dt
        elif rate <= -cfg.min_bearing_rate:  # clearly the way the healthy vehicle turns
            self.evidence_s[side] = max(0.0, self.evidence_s[side] - dt)
        if self.evidence_s[side] >= cfg.detect_s:
            self.failed_side = side


class ZigZag:
    """A relay on the bearing error that drives one thruster in strong and weak pulses."""

    def __init__(self, config: DegradedConfig, speed_cap: float) -> None:
        self._config = config
        self._cap = speed_cap
        self.reset()

    def reset(self) -> None:
        """Start afresh: the next phase is chosen from the bearing."""
        self._phase = 0  # +1: the phase moving the diver right; -1: left; 0: not chosen
        self._phase_start_s = 0.0

    def timed_out(self, t: float) -> bool:
        """Whether the current phase has run ``phase_timeout_s`` without turning back."""
        return self._phase != 0 and t - self._phase_start_s > self._config.phase_timeout_s

    def command(self, side: int, error_yaw: float, surge: float, pitch: float,
                t: float) -> Command:
        """The command at ``t`` [s]: a pulse of the survivor as surge, and ``pitch``.

        ``surge`` is what the approach wants (positive: closer); ``side`` the failed one.
        """
        cfg = self._config
        h = cfg.switch_error
        if self._phase == 0 or self._phase * error_yaw >= h:
            # Turn back: move the diver towards the centre and past it.
            phase = -1 if error_yaw > 0.0 else 1
            if phase != self._phase:
                self._phase, self._phase_start_s = phase, t
        forward = self._phase == side  # forward thrust moves the diver the failed side's way
        if abs(error_yaw) >= cfg.recover_error:  # near the image border: turn back fast
            magnitude = self._cap
        else:
            strong = min(max(abs(surge), cfg.min_pulse), self._cap)
            weak = min(max(cfg.weak_ratio * abs(surge), cfg.min_pulse), strong)
            magnitude = strong if forward == (surge >= 0.0) else weak
        return Command(magnitude if forward else -magnitude, 0.0, pitch)
