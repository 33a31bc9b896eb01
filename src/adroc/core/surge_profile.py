"""The constant-deceleration surge profile of ADROC+ (issue 15; ``controller.surge_profile``).

With a pinhole camera PD = d_ideal / d, so ``e = 1/PD - 1 = (d - d_ideal) / d_ideal``
(docs/sources.md#plus-control).  The profile plans the closing speed that stops exactly
at the ideal distance when braking at ``deceleration_m_s2``, and commands the surge whose
steady speed that is; optionally it measures the closing speed from the rate of ``e``,
plans a little ahead of perception's latency, and brakes actively when faster than planned;
or it predicts that speed from its own commands by a model of the vehicle (:class:`ModelSpeed`).
"""

from __future__ import annotations

import math

from adroc.config import SurgeProfileConfig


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


class ModelSpeed:
    """The surge speed [m/s] a model of the vehicle predicts from the commands it was sent.

    ``dv/dt = a (s(u) - sign(v) (v / full_speed_m_s)^2)``, ``s(u) = sign(u)
    |u|^(2 speed_exponent)``, ``a = speed_model_accel_m_s2``: quadratic drag against the
    thrust whose steady speed is the profile's.  Integrated in steps of at most
    :attr:`STEP_S`; a gap longer than :attr:`MAX_GAP_S` (a stall, a clock fault) is taken
    as that long, by when the model has long settled; a clock that does not advance (or
    is not finite) only re-anchors it.
    """

    STEP_S = 0.01
    MAX_GAP_S = 2.0

    def __init__(self) -> None:
        self.speed_m_s = 0.0
        self._t: float | None = None

    def advance(self, config: SurgeProfileConfig, surge: float, t: float) -> float:
        """Advance to time ``t`` [s] with ``surge``, the command acting since the last call."""
        last, self._t = self._t, t
        if last is None or not (math.isfinite(t) and t > last and math.isfinite(surge)):
            return self.speed_m_s
        gap = min(t - last, self.MAX_GAP_S)
        steps = max(1, math.ceil(gap / self.STEP_S - 1e-9))  # 0.05 s: 5 steps, not 6
        h = gap / steps
        a, full = config.speed_model_accel_m_s2, config.full_speed_m_s
        thrust = math.copysign(abs(surge) ** (2.0 * config.speed_exponent), surge)
        v = self.speed_m_s
        for _ in range(steps):
            v += h * a * (thrust - math.copysign((v / full) ** 2, v))
        self.speed_m_s = v
        return v


def lead_pseudo_distance(config: SurgeProfileConfig, pseudo_distance: float,
                         speed_m_s: float) -> float:
    """The PD ``lead_s`` ahead at the measured closing speed (perception's latency)."""
    if config.lead_s == 0.0 or not (math.isfinite(pseudo_distance) and pseudo_distance > 0.0
                                    and math.isfinite(speed_m_s)):
        return pseudo_distance
    e = 1.0 / pseudo_distance - 1.0 - config.lead_s * speed_m_s / config.nominal_ideal_distance_m
    return 1.0 / (1.0 + e) if e > -0.9 else 10.0  # 10: ten times closer than ideal


def speed_feedback(config: SurgeProfileConfig, u: float, speed_m_s: float, cap: float) -> float:
    """The profile's command ``u`` plus ``speed_gain`` times the closing speed's shortfall.

    The planned speed is the steady speed of ``u`` itself,
    ``full_speed_m_s * |u| ** speed_exponent`` (signed as ``u``).  Faster than planned gives
    less thrust, down to reverse (active braking); the result stays within
    ``min(max_command, cap)`` both ways.
    """
    if not math.isfinite(speed_m_s):
        return u
    planned_m_s = math.copysign(config.full_speed_m_s * abs(u) ** config.speed_exponent, u)
    shortfall = (planned_m_s - speed_m_s) / config.full_speed_m_s
    limit = min(config.max_command, cap)
    return max(-limit, min(limit, u + config.speed_gain * shortfall))
