"""A diver's scripted motion: timed segments plus a slow, bounded drift.

Segments are :class:`Hover`, :class:`TurnTo` and :class:`SwimTo`; a script is
planned into legs of linear motion in position and heading, and
:class:`DriftParams` sets the Ornstein-Uhlenbeck wander laid on top.  The body
itself is in :mod:`adroc.sim.diver`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from adroc._validate import check_finite, check_non_negative, check_positive
from adroc.errors import ConfigError

Posture = Literal["arms_side", "arms_open", "finning"]
POSTURES: tuple[Posture, ...] = ("arms_side", "arms_open", "finning")

@dataclass(frozen=True, slots=True)
class DriftParams:
    """Slow drift of a hovering diver: an Ornstein-Uhlenbeck offset on position and heading.

    Assumption (no public figures): a diver holding station stays within about
    +-0.3 m horizontally and +-0.1 m vertically (2 sigma) and +-10 deg in heading,
    wandering on a ~8 s time scale.  Offsets are clipped at 3 sigma, so the walk
    is bounded.
    """

    position_sigma_m: tuple[float, float, float] = (0.15, 0.15, 0.05)
    """Stationary standard deviation of the (north, east, down) offset [m]."""
    heading_sigma_rad: float = math.radians(5.0)
    """Stationary standard deviation of the heading offset [rad]."""
    time_constant_s: float = 8.0
    """Correlation time of the drift [s]."""
    step_s: float = 0.1
    """Internal step; the drift is linearly interpolated between steps [s]."""

    def __post_init__(self) -> None:
        if len(self.position_sigma_m) != 3:
            raise ConfigError(
                f"drift.position_sigma_m needs 3 values, got {self.position_sigma_m!r}"
            )
        for v in (*self.position_sigma_m, self.heading_sigma_rad):
            check_non_negative(
                v, f"drift sigma {self.position_sigma_m!r}, {self.heading_sigma_rad!r}"
            )
        check_positive(self.time_constant_s, "drift.time_constant_s")
        check_positive(self.step_s, "drift.step_s")


@dataclass(frozen=True, slots=True)
class Hover:
    """Hold position and heading for ``duration_s`` [s] (infinite by default)."""

    duration_s: float = math.inf
    posture: Posture | None = None
    """Posture from the start of this segment on; None keeps the current one."""


@dataclass(frozen=True, slots=True)
class TurnTo:
    """Turn in place, the shorter way, to ``heading_rad`` (NED yaw of the chest normal)."""

    heading_rad: float
    rate_rad_s: float = math.radians(30.0)
    """Turn rate [rad/s] (assumption: an unhurried diver's turn)."""
    posture: Posture | None = None


@dataclass(frozen=True, slots=True)
class SwimTo:
    """Swim through NED waypoints [m] at ``speed_m_s`` (divers cruise at 0.2-0.5 m/s)."""

    waypoints_ned: tuple[tuple[float, float, float], ...]
    speed_m_s: float = 0.3
    face_travel: bool = True
    """Turn (at ``turn_rate_rad_s``) to face each leg's horizontal direction before swimming it."""
    turn_rate_rad_s: float = math.radians(30.0)
    posture: Posture | None = "finning"


Segment = Hover | TurnTo | SwimTo


def wrap_angle(angle_rad: float) -> float:
    """Wrap to (-pi, pi]."""
    a = math.fmod(angle_rad + math.pi, 2.0 * math.pi)
    return a + math.pi if a <= 0.0 else a - math.pi


@dataclass(frozen=True, slots=True)
class Leg:
    """One planned leg: linear motion in position and heading from ``t0`` to ``t1`` [s]."""

    t0: float
    t1: float
    p0: tuple[float, float, float]
    p1: tuple[float, float, float]
    psi0: float
    psi1: float
    posture: Posture


def plan_legs(
    script: Sequence[Segment], p: tuple[float, float, float], psi: float, posture: Posture
) -> list[Leg]:
    """Lay the script out in time as linear legs in position and (unwrapped) heading."""
    legs: list[Leg] = []
    t = 0.0

    def add(duration_s: float, p1: tuple[float, float, float], psi1: float) -> None:
        nonlocal t, p, psi
        legs.append(Leg(t, t + duration_s, p, p1, psi, psi1, posture))
        t, p, psi = t + duration_s, p1, psi1

    for i, seg in enumerate(script):
        posture = seg.posture if seg.posture is not None else posture
        if seg.posture is not None and seg.posture not in POSTURES:
            raise ConfigError(f"script[{i}].posture must be one of {POSTURES}, got {seg.posture!r}")
        if isinstance(seg, Hover):
            if not seg.duration_s > 0.0:
                raise ConfigError(f"script[{i}].duration_s must be > 0, got {seg.duration_s!r}")
            add(seg.duration_s, p, psi)
        elif isinstance(seg, TurnTo):
            rate = check_positive(seg.rate_rad_s, f"script[{i}].rate_rad_s")
            delta = wrap_angle(check_finite(seg.heading_rad, f"script[{i}].heading_rad") - psi)
            add(abs(delta) / rate, p, psi + delta)
        elif isinstance(seg, SwimTo):
            speed = check_positive(seg.speed_m_s, f"script[{i}].speed_m_s")
            rate = check_positive(seg.turn_rate_rad_s, f"script[{i}].turn_rate_rad_s")
            for wp in seg.waypoints_ned:
                if len(wp) != 3:
                    raise ConfigError(f"script[{i}] waypoint must be (n, e, d), got {wp!r}")
                n, e, d = (check_finite(v, f"script[{i}] waypoint {wp!r}") for v in wp)
                q = (n, e, d)
                dn, de, dd = q[0] - p[0], q[1] - p[1], q[2] - p[2]
                if seg.face_travel and math.hypot(dn, de) > 1e-6:
                    delta = wrap_angle(math.atan2(de, dn) - psi)
                    if abs(delta) > 1e-9:
                        add(abs(delta) / rate, p, psi + delta)
                add(math.sqrt(dn * dn + de * de + dd * dd) / speed, q, psi)
        else:
            raise ConfigError(f"script[{i}] must be Hover, TurnTo or SwimTo, got {seg!r}")
    legs.append(Leg(t, math.inf, p, p, psi, psi, posture))
    return legs
