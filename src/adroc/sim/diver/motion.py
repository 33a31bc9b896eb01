"""A diver's scripted motion: timed segments plus a slow, bounded drift.

Segments are :class:`Hover`, :class:`TurnTo` and :class:`SwimTo`; a script is
planned into legs of linear motion in position and heading, and
:class:`DriftParams` sets the Ornstein-Uhlenbeck wander laid on top.  The body
itself is in :mod:`adroc.sim.diver.model`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

from adroc._validate import check_finite, check_non_negative, check_positive
from adroc.errors import ConfigError
from adroc.sim._jit import compiled, jitable
from adroc.sim._layout import Layout
from adroc.sim.vehicle.dynamics import FloatArray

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
    script: Sequence[Segment], p: tuple[float, float, float], psi: float, posture: Posture,
    t0: float = 0.0,
) -> list[Leg]:
    """Lay the script out in time as linear legs in position and (unwrapped) heading.

    The script starts at ``t0`` [s]; the last leg (the end state, held for ever)
    is where a continuation of the script would start.
    """
    legs: list[Leg] = []
    t = t0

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


# -- the motion as a kernel on flat float arrays -------------------------------------------
# The diver's state vector (offsets).  Legs are rows (t0, t1, p0 (3), p1 (3), psi0, psi1,
# posture index); the drift's standard normals come in rows of NORMAL_BLOCK.
# The offsets are declared with adroc.sim._layout.
_DS = Layout("diver state")
D_T = _DS.field("D_T")  # the world's time [s]
D_EVAL_T = _DS.field("D_EVAL_T")  # the time the motion was last evaluated at [s]
D_LEG = _DS.field("D_LEG")  # the current leg
D_OU_T = _DS.field("D_OU_T")  # the drift's last step [s]
D_PREV = _DS.field("D_PREV", 4)  # drift offsets (n, e, d, heading) at the last two drift steps
D_NEXT = _DS.field("D_NEXT", 4)
D_POS = _DS.field("D_POS", 3)  # evaluated shoulder midpoint
D_PSI = _DS.field("D_PSI")  # evaluated heading
D_POSTURE = _DS.field("D_POSTURE")  # evaluated posture index
D_BLOCK = _DS.field("D_BLOCK")  # normals: current row
D_LEFT = _DS.field("D_LEFT")  # normals: how many of the current row are unused
D_DRIFT = _DS.field("D_DRIFT")  # 1.0 when drifting
D_STEP = _DS.field("D_STEP")  # the drift step [s]
D_OUK = _DS.field("D_OUK", 13)  # a, then b sigma, -3 sigma, 3 sigma for n, e, d, heading
D_FIN_HZ = _DS.field("D_FIN_HZ")
D_FIN_AMP = _DS.field("D_FIN_AMP")
N_DIVER_STATE = _DS.size
_DS.check(globals())
NORMAL_BLOCK = 1024


class DiverArrays(NamedTuple):
    """The diver's arrays, as the world kernel takes them (owner: ``Diver``)."""

    state: FloatArray
    """The diver state vector (offsets above)."""
    legs: FloatArray
    """The planned legs, one row each."""
    normals: FloatArray
    """Blocks of normals for the drift."""
    columns: FloatArray
    """The posture templates' silhouette columns."""


@jitable
def drift_step(ds: FloatArray, normals: FloatArray) -> None:
    """One Ornstein-Uhlenbeck step: each offset x -> a x + b sigma z, clipped to +-3 sigma."""
    if ds[D_LEFT] < 4.0:
        ds[D_BLOCK] += 1.0
        ds[D_LEFT] = NORMAL_BLOCK
    row = normals[int(ds[D_BLOCK])]
    k = int(ds[D_LEFT])
    a = ds[D_OUK]
    for j in range(4):
        ds[D_PREV + j] = ds[D_NEXT + j]
    for j in range(4):  # the normals are used from the end of the row
        b, lo, hi = ds[D_OUK + 1 + 3 * j], ds[D_OUK + 2 + 3 * j], ds[D_OUK + 3 + 3 * j]
        x = a * ds[D_PREV + j] + b * row[k - 1 - j]
        ds[D_NEXT + j] = max(lo, min(hi, x))
    ds[D_LEFT] = k - 4


@jitable
def drift_normals_short(ds: FloatArray, n_blocks: int, t: float) -> bool:
    """Whether evaluating the drift at ``t`` [s] could need more normals than ``n_blocks`` rows."""
    if ds[D_DRIFT] == 0.0:
        return False
    steps = math.floor((t - ds[D_OU_T]) / ds[D_STEP]) + 2.0
    left = ds[D_LEFT] // 4.0 + (n_blocks - 1.0 - ds[D_BLOCK]) * (NORMAL_BLOCK // 4)
    return bool(steps > left)


@jitable
def evaluate_motion(ds: FloatArray, legs: FloatArray, normals: FloatArray) -> None:
    """Evaluate position, heading and posture at the time ``ds[D_T]`` (once per time)."""
    t = ds[D_T]
    if t == ds[D_EVAL_T]:
        return
    ds[D_EVAL_T] = t
    i = int(ds[D_LEG])
    last = len(legs) - 1  # the last leg lasts for ever
    while i < last and t >= legs[i, 1]:
        i += 1
    ds[D_LEG] = i
    leg = legs[i]
    span = leg[1] - leg[0]
    f = 0.0 if not math.isfinite(span) or span <= 0.0 else (t - leg[0]) / span
    n = leg[2] + f * (leg[5] - leg[2])
    e = leg[3] + f * (leg[6] - leg[3])
    d = leg[4] + f * (leg[7] - leg[4])
    psi = leg[8] + f * (leg[9] - leg[8])
    if ds[D_DRIFT] != 0.0:
        step = ds[D_STEP]
        while t > ds[D_OU_T] + step:
            ds[D_OU_T] += step
            drift_step(ds, normals)
        w = (t - ds[D_OU_T]) / step
        p, q = D_PREV, D_NEXT
        n = n + ds[p] + w * (ds[q] - ds[p])
        e = e + ds[p + 1] + w * (ds[q + 1] - ds[p + 1])
        d = d + ds[p + 2] + w * (ds[q + 2] - ds[p + 2])
        psi += ds[p + 3] + w * (ds[q + 3] - ds[p + 3])
    ds[D_POS], ds[D_POS + 1], ds[D_POS + 2] = n, e, d
    ds[D_PSI] = psi
    ds[D_POSTURE] = leg[10]


@jitable
def leg_swing(ds: FloatArray) -> tuple[float, float]:
    """(cos phi - 1, sin phi) of the legs' finning swing phi at the evaluated time (0 if still)."""
    if ds[D_POSTURE] != 2.0:  # POSTURES.index("finning")
        return 0.0, 0.0
    phi = ds[D_FIN_AMP] * math.sin(2.0 * math.pi * ds[D_FIN_HZ] * ds[D_T])
    return math.cos(phi) - 1.0, math.sin(phi)


evaluate_motion_compiled = compiled(evaluate_motion)
""":func:`evaluate_motion` compiled by numba (lazily), or the function itself without numba."""
