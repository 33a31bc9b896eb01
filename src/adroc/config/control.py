"""ADROC+ controller sections of the configuration tree (issue 15, items 3 and 4).

Each section here is a behaviour of :class:`adroc.core.controller.ApproachController`
that is OFF by default, so the ``paper`` and ``released-code`` presets are unchanged:

* :class:`GainScheduleConfig` (``controller.schedule``): each axis' gains scaled by a
  factor interpolated over the pseudo distance (the paper's "pseudo distance-relative
  tuning of the approach controller", §V-D);
* :class:`SurgeProfileConfig` (``controller.surge_profile``): surge from the
  distance-like error ``1/PD - 1`` through a constant-deceleration speed profile;
* :class:`YawFirstConfig` (``controller.yaw_first``): surge scaled down to zero at large
  bearing errors, so the robot turns to the diver before it drives (the paper's
  overshoot of the initial rotation, §V-B).

It lives beside :mod:`adroc.config`, at the bottom of the house, like
:mod:`adroc.config.perception`.
"""

from __future__ import annotations

from dataclasses import dataclass

from adroc._validate import check_fields, check_in_range, check_non_negative, check_positive
from adroc.errors import ConfigError

__all__ = ["GainScheduleConfig", "SurgeProfileConfig", "YawFirstConfig"]


@dataclass(frozen=True)
class GainScheduleConfig:
    """PD-scheduled gains: each axis' kp, ki and kd times a scale interpolated over PD.

    A two-point table per axis (scalars, so that every key is also a ROS 2 parameter):
    the scale is ``<axis>_at_low`` at PD <= ``pd_low`` (far from the diver),
    ``<axis>_at_high`` at PD >= ``pd_high``, and linear in between.  With ``pd_low = 0.2``,
    ``yaw_at_low = 0.5`` and the rest 1, the yaw gains are halved at five times the ideal
    distance and beyond (the paper's "pseudo distance-relative tuning", §V-D).
    """

    enabled: bool = False
    """Schedule the gains (off: every scale is 1)."""
    pd_low: float = 0.2
    """PD at and below which the ``*_at_low`` scales hold (> 0)."""
    pd_high: float = 1.0
    """PD at and above which the ``*_at_high`` scales hold (> pd_low)."""
    surge_at_low: float = 1.0
    """Scale of the surge gains at ``pd_low``."""
    surge_at_high: float = 1.0
    """Scale of the surge gains at ``pd_high``."""
    yaw_at_low: float = 1.0
    """Scale of the yaw gains at ``pd_low``."""
    yaw_at_high: float = 1.0
    """Scale of the yaw gains at ``pd_high``."""
    pitch_at_low: float = 1.0
    """Scale of the pitch gains at ``pd_low``."""
    pitch_at_high: float = 1.0
    """Scale of the pitch gains at ``pd_high``."""

    def __post_init__(self) -> None:
        path = "controller.schedule"
        check_fields(self, path)
        check_in_range(self.pd_low, f"{path}.pd_low", 0.0, 100.0, low_open=True)
        check_in_range(self.pd_high, f"{path}.pd_high", 0.0, 100.0, low_open=True)
        if self.pd_high <= self.pd_low:
            raise ConfigError(
                f"{path}.pd_high must be > pd_low ({self.pd_low!r}), got {self.pd_high!r}"
            )
        for axis in ("surge", "yaw", "pitch"):
            for end in ("low", "high"):
                key = f"{axis}_at_{end}"
                check_in_range(getattr(self, key), f"{path}.{key}", 0.0, 10.0)

    def scale(self, axis: str, pseudo_distance: float) -> float:
        """The scale of ``axis`` ('surge', 'yaw' or 'pitch') at ``pseudo_distance``."""
        low: float = getattr(self, f"{axis}_at_low")
        high: float = getattr(self, f"{axis}_at_high")
        if not pseudo_distance > self.pd_low:  # also NaN: the far end
            return low
        if pseudo_distance >= self.pd_high:
            return high
        w = (pseudo_distance - self.pd_low) / (self.pd_high - self.pd_low)
        return low + w * (high - low)


@dataclass(frozen=True)
class SurgeProfileConfig:
    """Surge from a constant-deceleration profile on the distance-like error ``1/PD - 1``.

    With a pinhole camera PD = d_ideal / d, so ``e = 1/PD - 1 = (d - d_ideal) / d_ideal``
    (docs/sources.md#plus-control).  The desired closing speed is
    ``v = sqrt(2 a e d_nominal)`` (stopping from ``v`` at deceleration ``a`` takes exactly
    the remaining distance), and the command is the one whose steady speed is ``v``:
    ``u = (v / full_speed_m_s) ** (1 / speed_exponent)``; within ``brake_zone`` of the
    ideal distance ``u`` falls linearly to 0, and it never exceeds ``max_command`` (nor the
    speed cap).  Closer than ideal the profile reverses.
    """

    enabled: bool = False
    """Use the profile instead of the surge PID's output (the surge PID still counts samples)."""
    deceleration_m_s2: float = 0.3
    """The braking deceleration the profile plans for [m/s^2]."""
    nominal_ideal_distance_m: float = 1.5
    """The ideal distance the profile assumes to turn ``e`` into metres [m] (this
    simulator's divers: 1.31-1.91 m)."""
    full_speed_m_s: float = 1.5
    """The vehicle's steady surge speed at a full command [m/s] (LoCO: 1.5; see
    docs/sources.md#plus-control)."""
    speed_exponent: float = 0.5
    """Steady speed = full_speed_m_s * command ** speed_exponent (0.5: quadratic drag)."""
    brake_zone: float = 0.05
    """|e| under which the command falls linearly to 0 (avoids chatter at the setpoint)."""
    max_command: float = 1.0
    """Largest surge command the profile gives (the speed cap applies as well)."""
    speed_gain: float = 0.0
    """Feedback on the closing speed: plus this times (planned - measured speed) /
    full_speed_m_s, so a vehicle faster than the profile brakes with reverse thrust
    (0: the profile alone).  The speed is -nominal_ideal_distance_m * d(1/PD - 1)/dt."""
    speed_tau_s: float = 0.3
    """Time constant of the first-order filter on the measured closing speed [s]."""
    lead_s: float = 0.0
    """With ``speed_gain``: plan on the distance this far ahead at the measured speed [s]
    (perception latency plus a control period; 0: on the measured distance)."""
    speed_model_accel_m_s2: float = 0.0
    """> 0: the speed ``speed_gain`` feeds back is not measured from the PD's rate but
    predicted from this controller's own surge commands, by a model of the vehicle:
    ``dv/dt = a (s(u) - sign(v) (v / full_speed_m_s)^2)`` with ``s(u) = sign(u)
    |u|^(2 speed_exponent)`` (the thrust whose steady speed the profile assumes) and
    ``a`` this [m/s^2], full thrust over mass (LoCO: 2 x 23.15 N / 13.2 kg = 3.5;
    docs/sources.md#plus-control).  The prediction has none of the PD's noise, so a vehicle
    faster than planned brakes with reverse thrust without hunting; it knows nothing the
    model lacks (a current, a failed thruster, an ESC's deadband).  0: measured."""

    def __post_init__(self) -> None:
        path = "controller.surge_profile"
        check_fields(self, path)
        check_positive(self.deceleration_m_s2, f"{path}.deceleration_m_s2")
        check_positive(self.nominal_ideal_distance_m, f"{path}.nominal_ideal_distance_m")
        check_positive(self.full_speed_m_s, f"{path}.full_speed_m_s")
        check_in_range(self.speed_exponent, f"{path}.speed_exponent", 0.1, 2.0)
        check_non_negative(self.brake_zone, f"{path}.brake_zone")
        check_in_range(self.max_command, f"{path}.max_command", 0.0, 1.0, low_open=True)
        check_in_range(self.speed_gain, f"{path}.speed_gain", 0.0, 100.0)
        check_positive(self.speed_tau_s, f"{path}.speed_tau_s")
        check_in_range(self.lead_s, f"{path}.lead_s", 0.0, 5.0)
        check_in_range(self.speed_model_accel_m_s2, f"{path}.speed_model_accel_m_s2",
                       0.0, 100.0)
        if self.speed_model_accel_m_s2 > 0.0 and self.speed_gain == 0.0:
            raise ConfigError(f"{path}.speed_model_accel_m_s2 needs speed_gain > 0 (the "
                              f"predicted speed is only used as the speed fed back)")


@dataclass(frozen=True)
class YawFirstConfig:
    """Turn before driving: surge scaled down at large bearing errors.

    The surge command is multiplied by 1 while |error_yaw| (|target x - centre| / image
    width, at most 0.5 in the image) is at most ``start``, by 0 from ``stop`` on, and
    linearly in between.
    """

    enabled: bool = False
    """Scale the surge by the bearing error."""
    start: float = 0.1
    """|error_yaw| up to which surge is not reduced."""
    stop: float = 0.25
    """|error_yaw| from which surge is zero (> start)."""

    def __post_init__(self) -> None:
        path = "controller.yaw_first"
        check_fields(self, path)
        check_in_range(self.start, f"{path}.start", 0.0, 1.0)
        check_in_range(self.stop, f"{path}.stop", 0.0, 1.0)
        if self.stop <= self.start:
            raise ConfigError(
                f"{path}.stop must be > start ({self.start!r}), got {self.stop!r}"
            )


@dataclass(frozen=True)
class ProximityGuardConfig:
    """Back off when any PD says the diver is much nearer than ideal.

    With a pinhole camera ``PD = d_ideal / d`` (docs/sources.md#plus-control), so a PD
    above ``max_pseudo_distance`` means the diver is nearer than
    ``d_ideal / max_pseudo_distance``.  The guard looks at the DRP's PD and at both PDs
    it carries (box and pose, unfiltered), the nearest of them: the filter's gate and lag
    must not hide a diver who is suddenly close.  While it fires the surge command is
    ``-reverse_command x speed_cap``, whatever the surge loop or profile said; yaw and
    pitch are left as they are.  0 (the default): off.
    """

    max_pseudo_distance: float = 0.0
    """PD above which the vehicle backs off (e.g. 1.5: nearer than 2/3 of the ideal
    distance); 0: off."""
    reverse_command: float = 1.0
    """The back-off surge as a fraction of the speed cap (0, 1]."""

    def __post_init__(self) -> None:
        path = "controller.proximity_guard"
        check_fields(self, path)
        check_non_negative(self.max_pseudo_distance, f"{path}.max_pseudo_distance")
        if 0.0 < self.max_pseudo_distance <= 1.0:
            raise ConfigError(
                f"{path}.max_pseudo_distance must be 0 (off) or > 1 (nearer than ideal), "
                f"got {self.max_pseudo_distance!r}"
            )
        check_in_range(self.reverse_command, f"{path}.reverse_command", 0.0, 1.0,
                       low_open=True)
