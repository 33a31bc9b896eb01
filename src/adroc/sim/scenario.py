"""A simulated trial's setting: geometry, diver, water, vehicle, disturbances."""

from __future__ import annotations

import math
from dataclasses import dataclass

from adroc._validate import check_in_range, check_non_negative
from adroc.errors import ConfigError
from adroc.sim.trial_rule import MAX_SEARCH_ENTRIES, TIME_LIMIT_S

DIVER_MOTIONS = ("hover", "static", "swim", "turn", "drift")
OTHER_MOTIONS = ("hover", "static", "cross")
MAX_OTHERS = 4
"""Most divers besides the target (issue 15 asks for 2-3 divers in all)."""

MAX_DISTANCE_M = 100.0
"""Farthest start [m]: the paper's longest range is 15 m (§V-D), and no camera sees a diver
at 100 m in the water profiles here (their visibility is a few metres to tens of metres)."""
MAX_TIME_LIMIT_S = 3600.0
"""Longest trial [s]: an hour, 30x the trials' 120 s limit and 100x the paper's longest mean
approach (33 s); per-episode buffers (the diver's planned legs) grow with it."""
MAX_WARMUP_S = 60.0
"""Longest perception warm-up before ADROC starts [s]."""
MAX_AFTER_CONCLUDE_S = 10.0
"""Longest run after CONCLUDE [s]: the diver's scripts are planned 10 s past the time limit."""
MIN_PHYSICS_DT_S = 1e-4
"""Shortest physics step [s] (10 kHz); smaller steps only cost time (the default is 0.02 s)."""


@dataclass(frozen=True, slots=True)
class DiverSpec:
    """A diver other than the target (:attr:`Scenario.others`), placed from the vehicle's start.

    ``bearing_deg`` is measured at the vehicle's start from the line towards the target
    (positive: to the east of it, starboard when facing the target), ``range_m`` from the
    vehicle's start; 0 deg and a range short of ``Scenario.distance_m`` puts the diver
    between the vehicle and the target.  The diver faces the vehicle's start.  Motions:
    'hover' (drift and posture changes as the target's), 'static' (still, arms at the
    sides), 'cross' (after ``delay_s`` swims ``cross_m`` along the NED heading
    ``heading_deg`` at ``speed_m_s``, then hovers).
    """

    bearing_deg: float = 0.0
    range_m: float = 3.0
    shoulder_width_m: float = 0.40
    height_m: float = 1.75
    motion: str = "hover"
    speed_m_s: float = 0.3
    heading_deg: float = 90.0
    delay_s: float = 0.0
    cross_m: float = 4.0

    def __post_init__(self) -> None:
        check_in_range(self.bearing_deg, "others.bearing_deg", -180.0, 180.0)
        check_in_range(self.range_m, "others.range_m", 0.0, MAX_DISTANCE_M, low_open=True)
        check_in_range(self.shoulder_width_m, "others.shoulder_width_m", 0.2, 0.7)
        check_in_range(self.height_m, "others.height_m", 1.0, 2.3)
        if self.motion not in OTHER_MOTIONS:
            raise ConfigError(
                f"others.motion must be one of {OTHER_MOTIONS}, got {self.motion!r}"
            )
        check_in_range(self.speed_m_s, "others.speed_m_s", 0.05, 2.0)
        check_in_range(self.heading_deg, "others.heading_deg", -360.0, 360.0)
        check_in_range(self.delay_s, "others.delay_s", 0.0, MAX_TIME_LIMIT_S)
        check_in_range(self.cross_m, "others.cross_m", 0.0, MAX_DISTANCE_M, low_open=True)


@dataclass(frozen=True, slots=True)
class Scenario:
    """Where a trial starts and what happens in it.

    Geometry: the diver hovers at the NED origin (at ``depth_m``), facing the
    vehicle's start; the vehicle starts ``distance_m`` due south of the diver,
    level, with its heading turned ``angle_deg`` away from the line to the
    diver.  The turn is to port, so the diver lies to starboard, the way the
    default search behaviour turns (the paper does not say which way its
    robot was turned; see the README).
    """

    distance_m: float = 6.0
    angle_deg: float = 0.0
    pool: str = "clear"
    """Water/perception profile: a bundled name or a TOML path."""
    shoulder_width_m: float = 0.40
    diver_height_m: float = 1.75
    scuba: bool = False
    diver_motion: str = "hover"
    """'hover' (slow drift and posture changes), 'static' (no drift, arms at the sides),
    'swim' (swims across the vehicle's view at ``diver_speed_m_s``), 'turn' (hovers, turning in
    place 60° either way and back), 'drift' (drifts sideways across the view at
    ``diver_speed_m_s``, still facing the vehicle)."""
    diver_speed_m_s: float = 0.3
    posture_changes: bool = True
    """While hovering, the diver now and then opens the arms or fins (:mod:`adroc.sim.env`)."""
    vehicle: str = "loco"
    """Vehicle profile: a bundled name or a TOML path."""
    actuation: str | None = None
    """'ideal' (the linear map), 'ardusub' (:mod:`adroc.sim.vehicle.actuation`), or None: the
    profile's ``actuation.model``."""
    depth_m: float = 2.0
    time_limit_s: float = TIME_LIMIT_S
    """Time limit counted from ADROC's start [s]."""
    warmup_s: float = 1.0
    """Perception runs this long before ADROC starts, as on a robot whose perception is
    already up when the approach is requested; all reported times count from ADROC's start."""
    physics_dt_s: float = 0.02
    current_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    push_deg: float = 0.0
    """Yaw push during APPROACH [deg]: positive to port ("to the left", as in the paper)."""
    push_delay_s: float = 3.0
    """Seconds after the first APPROACH at which the push starts."""
    push_duration_s: float = 1.0
    thruster_failure: int | None = None
    """Index of a thruster that fails at ``thruster_failure_time_s``."""
    thruster_failure_time_s: float = 0.0
    after_conclude_s: float = 0.0
    """Run on this long after CONCLUDE [s], ADROC still in the loop (its CONCLUDE behaviour:
    zero thrust, or station keeping with ``conclude_behaviour = "hold"``), to see where the
    vehicle comes to rest and how near the diver it coasts.  0: stop at CONCLUDE (the trial
    rule reads the distance at that instant; :class:`adroc.sim.closed_loop.AfterConclude`)."""
    max_search_entries: int | None = MAX_SEARCH_ENTRIES
    """Stop once SEARCH has been entered more than this many times after the first APPROACH
    (the paper's trial rule); None runs to CONCLUDE or the time limit."""
    others: tuple[DiverSpec, ...] = ()
    """Divers besides the target (:class:`DiverSpec`); the target is the diver above.
    Empty (the default): the one-diver world, unchanged; otherwise
    :class:`adroc.sim.crowd_env.CrowdEnv` (docs/sources.md#multi-diver-simulator)."""

    def __post_init__(self) -> None:
        check_in_range(self.distance_m, "scenario.distance_m", 0.0, MAX_DISTANCE_M, low_open=True)
        if self.actuation not in (None, "ideal", "ardusub"):
            raise ConfigError(
                f"scenario.actuation must be 'ideal' or 'ardusub', got {self.actuation!r}"
            )
        check_in_range(self.angle_deg, "scenario.angle_deg", -180.0, 180.0)
        check_in_range(self.shoulder_width_m, "scenario.shoulder_width_m", 0.2, 0.7)
        check_in_range(self.diver_height_m, "scenario.diver_height_m", 1.0, 2.3)
        if self.diver_motion not in DIVER_MOTIONS:
            raise ConfigError(
                f"scenario.diver_motion must be one of {DIVER_MOTIONS}, got {self.diver_motion!r}"
            )
        check_in_range(self.diver_speed_m_s, "scenario.diver_speed_m_s", 0.0, 2.0)
        check_non_negative(self.depth_m, "scenario.depth_m")
        check_in_range(self.time_limit_s, "scenario.time_limit_s", 0.0, MAX_TIME_LIMIT_S,
                       low_open=True)
        check_in_range(self.warmup_s, "scenario.warmup_s", 0.0, MAX_WARMUP_S)
        check_in_range(self.after_conclude_s, "scenario.after_conclude_s", 0.0,
                       MAX_AFTER_CONCLUDE_S)
        check_in_range(self.physics_dt_s, "scenario.physics_dt_s", MIN_PHYSICS_DT_S, 0.02)
        if len(self.current_ned_m_s) != 3:
            raise ConfigError(
                f"scenario.current_ned_m_s needs 3 values, got {self.current_ned_m_s!r}"
            )
        for i, c in enumerate(self.current_ned_m_s):
            check_in_range(c, f"scenario.current_ned_m_s[{i}]", -3.0, 3.0)
        check_in_range(self.push_deg, "scenario.push_deg", -180.0, 180.0)
        check_in_range(self.push_delay_s, "scenario.push_delay_s", 0.0, MAX_TIME_LIMIT_S)
        check_in_range(self.push_duration_s, "scenario.push_duration_s", 0.0, MAX_TIME_LIMIT_S,
                       low_open=True)
        if self.thruster_failure is not None and (
            isinstance(self.thruster_failure, bool) or not isinstance(self.thruster_failure, int)
            or self.thruster_failure < 0
        ):
            raise ConfigError(
                f"scenario.thruster_failure must be a thruster index, got {self.thruster_failure!r}"
            )
        check_non_negative(self.thruster_failure_time_s, "scenario.thruster_failure_time_s")
        entries = self.max_search_entries
        if entries is not None and (
            isinstance(entries, bool) or not isinstance(entries, int) or entries < 0
        ):
            raise ConfigError(
                f"scenario.max_search_entries must be >= 0, got {self.max_search_entries!r}"
            )

        if len(self.others) > MAX_OTHERS or not all(
            isinstance(o, DiverSpec) for o in self.others
        ):
            raise ConfigError(
                f"scenario.others must be up to {MAX_OTHERS} DiverSpec, got {self.others!r}"
            )

    @property
    def start_heading_rad(self) -> float:
        """Initial vehicle heading (NED yaw): north (towards the diver) minus the angle."""
        return -math.radians(self.angle_deg)
