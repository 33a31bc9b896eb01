"""The ``state_machine`` section: its stability test, its search, and the machine's own keys."""

from __future__ import annotations

from dataclasses import dataclass, field

from adroc._validate import (
    check_fields,
    check_in_range,
    check_int_in_range,
    check_non_negative,
    check_positive,
)
from adroc.config.common import (
    MAX_RATE_HZ,
    ApproachChecks,
    ConcludeBehaviour,
    DRPAgeFrom,
    StabilityPolicyName,
)
from adroc.errors import ConfigError


@dataclass(frozen=True)
class StabilityConfig:
    """When is the DRP "stable at the ideal position"? (paper §III-B)."""

    policy: StabilityPolicyName = "mean_error"
    """'mean_error': |mean of signed errors| over the last ``samples`` DRPs under tolerance
    (released code; lets an oscillation pass).  'window': every |error| over the last
    ``window_s`` seconds under tolerance."""
    samples: int = 5
    """DRPs averaged by 'mean_error'; minimum DRPs in the window for 'window'."""
    min_samples: int | None = None
    """'mean_error' judges once it has this many DRPs (at most ``samples``; unset: all
    ``samples``), averaging what it has (released code: 1)."""
    window_s: float = 1.0
    """Length of the 'window' policy's window [s]."""
    tolerance_x: float = 0.1
    tolerance_y: float = 0.1
    tolerance_pd: float = 0.1
    clear_on_transition: bool = True
    """Clear the error history on every state change (the released code did not)."""
    distinct_observations: bool = True
    """Judge only DRPs made from a new perception input: a DRP re-estimated from the same
    observation is not a second sample (else one frame followed by a stall can pass)."""
    # --- plus-filter: the 'filtered' policy (needs filter.kind = "kalman") ---
    exit_scale: float = 1.5
    """'filtered': hysteresis; the band is entered inside the tolerances and left only
    outside ``exit_scale`` times them (>= 1)."""
    max_std_x: float = 0.04
    """'filtered': the filter's std of the target x, as a fraction of the image width,
    must be under this to conclude."""
    max_std_y: float = 0.04
    """'filtered': likewise for the target y (fraction of the image height)."""
    max_std_pd: float = 0.05
    """'filtered': likewise for the PD.  The defaults sit above the steady-state stds of
    the default filter on 10 Hz pose frames (x 0.017-0.032, PD 0.034-0.046 after and
    before an update), so they hold back a filter that has not converged or predicts."""
    require_calibrated_box: bool = False
    """Every policy: a DRP whose PD came from an uncalibrated box (see ``calibration``)
    clears the history (restarts the window), so no conclusion rests on it."""
    require_frontal: bool = False
    """Every policy: a DRP whose pose PD was corrected for a turned diver
    (``calibration.head_foreshortening``) clears the history, so no conclusion rests on
    a turned diver's PD."""
    frontal_wait_s: float | None = None
    """With ``require_frontal``: refuse corrected DRPs only until this long [s] after the
    first one refused in an approach (a turning diver faces the robot again within it; a
    diver seen obliquely for good, e.g. drifting across the view, is then judged as is);
    None (default): for as long as they come."""
    # --- /plus-filter ---
    max_pd_rate_per_s: float = 0.0
    """Every policy (ADROC+, moving divers): the PD's least-squares slope over the DRPs
    judged (the last ``samples`` for 'mean_error', the window's for 'window', the last
    ``samples`` in the band for 'filtered') must be at most this [1/s] in magnitude, so
    a PD still sweeping through 1 (the vehicle closing on a diver whose PD reads low,
    e.g. a turned one) is not "stable"; 0 (default): no such test."""

    def __post_init__(self) -> None:
        check_fields(self, "state_machine.stability")  # types and Literal choices
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise ConfigError(
                f"state_machine.stability.samples must be an integer >= 1, got {self.samples!r}"
            )
        n = self.min_samples
        if n is not None and (isinstance(n, bool) or not isinstance(n, int)
                              or not 1 <= n <= self.samples):
            raise ConfigError(
                "state_machine.stability.min_samples must be an integer in "
                f"[1, samples = {self.samples}], got {n!r}"
            )
        check_positive(self.window_s, "state_machine.stability.window_s")
        check_positive(self.tolerance_x, "state_machine.stability.tolerance_x")
        check_positive(self.tolerance_y, "state_machine.stability.tolerance_y")
        check_positive(self.tolerance_pd, "state_machine.stability.tolerance_pd")
        check_in_range(self.exit_scale, "state_machine.stability.exit_scale", 1.0, 100.0)
        for name in ("max_std_x", "max_std_y", "max_std_pd"):
            check_positive(getattr(self, name), f"state_machine.stability.{name}")
        check_non_negative(self.max_pd_rate_per_s, "state_machine.stability.max_pd_rate_per_s")
        if self.frontal_wait_s is not None:
            check_positive(self.frontal_wait_s, "state_machine.stability.frontal_wait_s")
            if not self.require_frontal:
                raise ConfigError("state_machine.stability.frontal_wait_s needs "
                                  "require_frontal = true")


@dataclass(frozen=True)
class SearchConfig:
    """The SEARCH behaviour, chosen by name (see :mod:`adroc.core.search`)."""

    behaviour: str = "pulsed_yaw"
    """Name of a registered search behaviour: 'pulsed_yaw', 'pulsed_yaw_ticks',
    'constant_yaw', 'sweep', 'last_seen' or 'expanding'."""
    yaw: float = 0.2
    """Yaw command while turning (sign chooses the direction)."""
    on_s: float = 1.0
    """'pulsed_yaw': turn for this long [s] ..."""
    off_s: float = 1.1
    """... then hold still for this long [s]."""
    on_ticks: int = 10
    """'pulsed_yaw_ticks': turn for this many state-machine ticks ..."""
    off_ticks: int = 11
    """... then hold still for this many; the first turn comes on the tick after SEARCH is
    entered (released code: 10 on, 11 off, a 2.1 s period at 10 Hz)."""
    restart_on_entry: bool = True
    """'pulsed_yaw_ticks': restart the pattern at every SEARCH entry (released code: the
    counter runs on across entries, so a later SEARCH may begin in its still phase)."""
    # -- plus-control (issue 15): 'sweep', 'last_seen' and 'expanding' (core/search.py) --
    hfov_deg: float = 64.0
    """The camera's horizontal field of view [deg] (the simulated LoCO: 80 deg in air,
    64 deg in water behind a flat port; docs/sources.md#camera)."""
    detector_rate_hz: float = 15.0
    """The detector's frame rate [Hz] (paper §V-C: 15 fps)."""
    frames_in_view: int = 30
    """A continuous sweep turns slowly enough that a diver stays in view for at least this
    many detector frames: rate = hfov / (frames_in_view / detector_rate_hz)."""
    yaw_rate_full_rad_s: float = 0.77
    """The vehicle's steady yaw rate at a full yaw command [rad/s] (LoCO: 0.77; see
    docs/sources.md#plus-control for LoCO's and BlueROV2's)."""
    yaw_rate_exponent: float = 0.5
    """Steady yaw rate = yaw_rate_full_rad_s * command ** yaw_rate_exponent (0.5:
    quadratic drag; 1: a rate loop such as ArduSub's STABILIZE)."""
    expand_first_deg: float = 45.0
    """'expanding': the first sweep's half-width about the last-seen bearing [deg] ..."""
    expand_step_deg: float = 45.0
    """... and how much each later sweep widens [deg]; past 180 deg it keeps turning."""
    handover_min_observations: int = 3
    """SEARCH is handed the last DRP only when the APPROACH before it saw at least this many
    distinct observations (a lone false positive must not choose the direction; the
    controller's ``min_samples`` in ``paper`` is 3 likewise)."""
    surge_while_turning: float = 0.0
    """The surge command while the search turns (its yaw is not 0); 0: none, as in the
    paper.  A vehicle that yaws on two thrusters whose reverse thrust is weaker than their
    forward thrust creeps forward as it turns in place: LoCO on T100s behind ArduSub's
    STABILIZE at 0.30-0.35 m/s, which about -0.08 cancels (docs/sources.md#plus-control).
    Capped by ``controller.speed_cap`` as every command is."""

    def __post_init__(self) -> None:
        # 'behaviour' is checked against the registry when the machine is built (ConfigError).
        check_fields(self, "state_machine.search")
        check_in_range(self.hfov_deg, "state_machine.search.hfov_deg", 0.0, 180.0,
                       low_open=True)
        check_in_range(self.detector_rate_hz, "state_machine.search.detector_rate_hz", 0.0,
                       MAX_RATE_HZ, low_open=True)
        check_int_in_range(self.frames_in_view, "state_machine.search.frames_in_view", 1,
                           100_000)
        check_positive(self.yaw_rate_full_rad_s, "state_machine.search.yaw_rate_full_rad_s")
        check_in_range(self.yaw_rate_exponent, "state_machine.search.yaw_rate_exponent",
                       0.1, 2.0)
        check_in_range(self.expand_first_deg, "state_machine.search.expand_first_deg", 0.0,
                       180.0, low_open=True)
        check_in_range(self.expand_step_deg, "state_machine.search.expand_step_deg", 0.0,
                       180.0, low_open=True)
        check_int_in_range(self.handover_min_observations,
                           "state_machine.search.handover_min_observations", 1, 100_000)
        check_in_range(self.surge_while_turning, "state_machine.search.surge_while_turning",
                       -1.0, 1.0)
        for name in ("on_ticks", "off_ticks"):
            check_int_in_range(getattr(self, name), f"state_machine.search.{name}", 0, 10_000)
        if self.on_ticks + self.off_ticks == 0:
            raise ConfigError("state_machine.search.on_ticks + off_ticks must be > 0, got 0")
        check_in_range(self.yaw, "state_machine.search.yaw", -1.0, 1.0)
        check_positive(self.on_s, "state_machine.search.on_s")
        check_non_negative(self.off_s, "state_machine.search.off_s")


@dataclass(frozen=True)
class StateMachineConfig:
    """ADROC state machine (paper §III-B)."""

    rate_hz: float = 10.0
    """State machine update rate [Hz] (paper: 10)."""
    visible_timeout_s: float = 1.0
    """The diver is visible when a DRP is younger than this [s]."""
    visible_timeout_inclusive: bool = True
    """A DRP exactly ``visible_timeout_s`` old still counts as visible (released: not)."""
    drp_age_from: DRPAgeFrom = "observation"
    """Judge visibility from the DRP's newest observation (safe) or from when it was
    estimated (released code)."""
    approach_checks: ApproachChecks = "visible_first"
    """In APPROACH, test "diver lost" before "stable" (ours) or after (released code)."""
    stability: StabilityConfig = field(default_factory=StabilityConfig)
    search: SearchConfig = field(default_factory=SearchConfig)
    conclude_behaviour: ConcludeBehaviour = "stop"
    """At CONCLUDE: 'stop' commands zero (the paper); 'hold' keeps the approach controller
    regulating x, y and PD to the target (station keeping; plus-control).  The
    perception-stale watchdog still zeroes every command."""
    hold_max_surge: float | None = None
    """None: at CONCLUDE with 'hold' the controller's surge goes out as it is, up to the
    speed cap (the default).  Set: a forward surge is cut to at most this while holding;
    backing away is left as it is.  CONCLUDE is reached within the stability band of the
    ideal distance, so holding there needs only small corrections; a large forward command
    then means a misread PD (a cut box, a filter that ran away) more often than a diver who
    swam off, and it drives the vehicle at the diver."""

    def __post_init__(self) -> None:
        check_fields(self, "state_machine")  # types and Literal choices
        if self.hold_max_surge is not None:
            # (0 excluded: a ROS 2 parameter file writes "not set" as 0)
            check_in_range(self.hold_max_surge, "state_machine.hold_max_surge", 0.0, 1.0,
                           low_open=True)
        check_in_range(self.rate_hz, "state_machine.rate_hz", 0.0, MAX_RATE_HZ, low_open=True)
        check_positive(self.visible_timeout_s, "state_machine.visible_timeout_s")
