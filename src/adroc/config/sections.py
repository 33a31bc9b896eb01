"""The sections of the configuration tree: frozen dataclasses that validate themselves.

Every section checks all its fields in ``__post_init__``, however it is built
(from a file through :mod:`adroc.config.tree`, or in Python), so an invalid
section cannot exist.  The defaults are the ``paper`` preset's values:
``AdrocConfig()`` is that preset but for its ``name`` and ``description``
(``adroc/presets/paper.toml`` states and annotates the values; a test keeps the
two equal field by field).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from adroc._validate import (
    check_fields,
    check_finite,
    check_in_range,
    check_int_in_range,
    check_non_negative,
    check_positive,
)
from adroc.config.control import GainScheduleConfig, SurgeProfileConfig, YawFirstConfig
from adroc.config.perception import PerceptionConfig
from adroc.config.targeting import TargetingConfig
from adroc.config.vehicle_link import VehicleLinkConfig
from adroc.errors import ConfigError

TargetPointMode = Literal["mean", "pose_only"]
StabilityPolicyName = Literal["mean_error", "window", "filtered"]
FilterKind = Literal["none", "kalman"]
LabelMatch = Literal["contains", "exact", "any"]
MissPolicy = Literal["clear", "hold"]
AgeFrom = Literal["capture", "arrival"]
DRPAgeFrom = Literal["observation", "estimate"]
TargetRounding = Literal["none", "truncate"]
EdgeBoxPD = Literal["use", "ignore"]
ControllerUpdate = Literal["on_drp", "every_tick"]
DerivativeForm = Literal["filtered", "released"]
DeadzoneOn = Literal["error", "output"]
ApproachChecks = Literal["visible_first", "stable_first"]
PilotMode = Literal["hold", "relay"]
ConcludeBehaviour = Literal["stop", "hold"]

MAX_RATE_HZ = 1000.0
"""Upper bound of every component rate [Hz]: with ``watchdog.max_clock_jump_s`` it bounds
the ticks one :meth:`Adroc.step <adroc.core.adroc.Adroc.step>` can run."""


@dataclass(frozen=True)
class DRPConfig:
    """Diver-relative position estimator (paper §IV-B)."""

    rate_hz: float = 20.0
    """How often a DRP is estimated [Hz] (paper: 20)."""
    observation_timeout_s: float = 1.0
    """Perception inputs older than this are ignored [s]."""
    box_target_ratio: float = 0.3
    """target_shoulder_ratio for the box-width PD (paper: 0.3)."""
    pose_target_ratio: float = 0.2
    """target_shoulder_ratio for the shoulder-width PD (paper: 0.2)."""
    target_point: TargetPointMode = "mean"
    """'mean': box centroid and shoulder midpoint averaged when both exist (paper);
    'pose_only': the shoulder midpoint alone whenever a pose exists (released code)."""
    diver_label: str = "diver"
    """Class label of divers in detector output."""
    label_match: LabelMatch = "contains"
    """How ``diver_label`` is matched: substring (released code), exact, or any label."""
    min_box_confidence: float = 0.0
    """Boxes under this confidence are ignored."""
    min_shoulder_confidence: float = 0.1
    """Shoulder joints under this confidence are treated as missing."""
    miss: MissPolicy = "clear"
    """A detector output with no diver box (``boxes=()``, or only other classes), or a pose
    output with no person (``shoulders=()``): 'clear' forgets the last one at once; 'hold'
    keeps it until it times out (the released node, since darknet_ros publishes nothing
    when it detects nothing)."""
    age_from: AgeFrom = "capture"
    """Age an observation from its capture timestamp, or from its arrival (the time handed
    to :meth:`Adroc.observe <adroc.core.adroc.Adroc.observe>`; released code)."""
    timeout_inclusive: bool = True
    """An observation exactly ``observation_timeout_s`` old is still used (released: not)."""
    target_rounding: TargetRounding = "none"
    """'truncate': the target point is cut to whole pixels (released code's int32 field)."""
    edge_box_pd: EdgeBoxPD = "use"
    """'ignore' (ADROC+): a box cut by the image's left or right border, or spanning its whole
    height, gives no PD. Its width is then only a lower bound on the diver's apparent width, so
    its PD says "farther than this" (paper eq. 1 assumes the whole box). With no pose either,
    such a frame gives no DRP, so the controller does not surge on a diver filling the view."""
    edge_margin_fraction: float = 0.01
    """How near a border a box edge counts as cut [fraction of the image width or height]."""

    def __post_init__(self) -> None:
        check_fields(self, "drp")  # types and Literal choices
        check_in_range(self.rate_hz, "drp.rate_hz", 0.0, MAX_RATE_HZ, low_open=True)
        check_positive(self.observation_timeout_s, "drp.observation_timeout_s")
        check_in_range(self.box_target_ratio, "drp.box_target_ratio", 0.0, 1.0, low_open=True)
        check_in_range(self.pose_target_ratio, "drp.pose_target_ratio", 0.0, 1.0, low_open=True)
        check_in_range(self.min_box_confidence, "drp.min_box_confidence", 0.0, 1.0)
        check_in_range(self.min_shoulder_confidence, "drp.min_shoulder_confidence", 0.0, 1.0)
        check_in_range(self.edge_margin_fraction, "drp.edge_margin_fraction", 0.0, 0.25)


@dataclass(frozen=True)
class PIDConfig:
    """One PID axis of the approach controller."""

    kp: float = 0.0
    ki: float = 0.0
    kd: float = 0.0
    derivative_tau_s: float = 0.1
    """Time constant of the first-order filter on the derivative term [s] (0 = unfiltered)."""
    integral_limit: float = 1.0
    """Anti-windup: |ki * integral| never exceeds this."""
    deadzone: float = 0.0
    """Errors with |error| below this are treated as zero."""
    sign: float = 1.0
    """Output sign, +1 or -1: maps the error's sign onto the vehicle's axis."""
    # -- plus-control (issue 15): integral rules, off by default --
    integral_zone: float | None = None
    """Integrate only while |error| is below this (None: always; e.g. only near the
    setpoint, so the integral does not wind up during the far approach)."""
    conditional_integration: bool = False
    """Do not integrate while the output is saturated and the error would drive it
    further (anti-windup by conditional integration, beside ``integral_limit``)."""

    def __post_init__(self) -> None:
        # Named by the class here; the loader names the key path (controller.surge...).
        self._check("PIDConfig")

    def _check(self, name: str) -> None:
        check_fields(self, name)
        for gain in ("kp", "ki", "kd"):
            check_non_negative(getattr(self, gain), f"{name}.{gain}")
        check_non_negative(self.derivative_tau_s, f"{name}.derivative_tau_s")
        check_non_negative(self.integral_limit, f"{name}.integral_limit")
        check_non_negative(self.deadzone, f"{name}.deadzone")
        if self.integral_zone is not None:
            check_positive(self.integral_zone, f"{name}.integral_zone")
        if not isinstance(self.conditional_integration, bool):
            raise ConfigError(f"{name}.conditional_integration must be true or false, "
                              f"got {self.conditional_integration!r}")
        if check_finite(self.sign, f"{name}.sign") not in (1.0, -1.0):
            raise ConfigError(f"{name}.sign must be +1 or -1, got {self.sign!r}")


@dataclass(frozen=True)
class ControllerConfig:
    """Approach controller (paper §IV-C)."""

    rate_hz: float = 10.0
    """Controller update rate [Hz] (paper: 10)."""
    drp_timeout_s: float = 1.0
    """A DRP older than this gives a zero command [s]."""
    speed_cap: float = 0.6
    """Every axis is clamped to [-speed_cap, speed_cap] (paper: 60 %)."""
    min_samples: int = 3
    """No output until this many DRPs have been seen since the last reset (released code: 3)."""
    reset_on_enable: bool = True
    """Reset the PID states when APPROACH is entered, so no stale derivative kicks."""
    reset_on_timeout: bool = True
    """Reset the PID states when the DRP times out (released code: keep the history, and
    resume at once, with a derivative taken across the gap, when DRPs return)."""
    update: ControllerUpdate = "on_drp"
    """'on_drp': the PIDs advance only on a DRP made from a new observation; 'every_tick':
    on every controller tick with the newest DRP, new or not (released code, where
    ``min_samples`` then counts ticks)."""
    derivative: DerivativeForm = "filtered"
    """'filtered': kd times a first-order-filtered de/dt; 'released': the released PID's
    form, whose derivative term works out to kd^2 times a filtered de/dt."""
    deadzone_on: DeadzoneOn = "error"
    """Where each axis' ``deadzone`` applies: to the error, or to the output (released)."""
    drp_age_from: DRPAgeFrom = "observation"
    """Judge the DRP's age from its newest observation (safe), or from when it was
    estimated (released code, which adds the DRP node's timeout to this one)."""
    drp_timeout_inclusive: bool = True
    """A DRP exactly ``drp_timeout_s`` old is still used (released: not)."""
    # The gains: the released code's (the paper: "tuned separately"); presets state only
    # what differs.  The pitch sign: diver below centre (image y down) -> bow down.
    surge: PIDConfig = field(default_factory=lambda: PIDConfig(kp=0.5, deadzone=1e-5))
    yaw: PIDConfig = field(default_factory=lambda: PIDConfig(kp=0.8, kd=0.04, deadzone=1e-3))
    pitch: PIDConfig = field(
        default_factory=lambda: PIDConfig(kp=0.7, kd=0.21, deadzone=1e-4, sign=-1.0)
    )
    # -- plus-control (issue 15): each off by default (adroc.config.control) --
    schedule: GainScheduleConfig = field(default_factory=GainScheduleConfig)
    """PD-scheduled gains: each axis' gains times a scale interpolated over PD."""
    surge_profile: SurgeProfileConfig = field(default_factory=SurgeProfileConfig)
    """Surge from a constant-deceleration profile on 1/PD - 1 instead of the surge PID."""
    yaw_first: YawFirstConfig = field(default_factory=YawFirstConfig)
    """Surge scaled down to zero at large bearing errors: turn to the diver first."""

    def __post_init__(self) -> None:
        check_fields(self, "controller")  # types and Literal choices
        check_in_range(self.rate_hz, "controller.rate_hz", 0.0, MAX_RATE_HZ, low_open=True)
        check_positive(self.drp_timeout_s, "controller.drp_timeout_s")
        check_in_range(self.speed_cap, "controller.speed_cap", 0.0, 1.0, low_open=True)
        if isinstance(self.min_samples, bool) or not isinstance(self.min_samples, int):
            raise ConfigError(
                f"controller.min_samples must be an integer, got {self.min_samples!r}"
            )
        if self.min_samples < 1:
            raise ConfigError(f"controller.min_samples must be >= 1, got {self.min_samples!r}")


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
    # --- /plus-filter ---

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

    def __post_init__(self) -> None:
        check_fields(self, "state_machine")  # types and Literal choices
        check_in_range(self.rate_hz, "state_machine.rate_hz", 0.0, MAX_RATE_HZ, low_open=True)
        check_positive(self.visible_timeout_s, "state_machine.visible_timeout_s")


@dataclass(frozen=True)
class PilotConfig:
    """How the command reaches the vehicle's autopilot (see :mod:`adroc.core.pilot`)."""

    mode: PilotMode = "hold"
    """'hold': the command of the last tick, held (adroc); 'relay': at ``rate_hz``, the
    newest command published since the previous pilot tick, else neutral (LoCO's pilot)."""
    rate_hz: float = 10.0
    """The relay's rate [Hz] (LoCO's pilot: 10)."""

    def __post_init__(self) -> None:
        check_fields(self, "pilot")  # types and Literal choices
        check_in_range(self.rate_hz, "pilot.rate_hz", 0.0, MAX_RATE_HZ, low_open=True)


@dataclass(frozen=True)
class WatchdogConfig:
    """What the runner does when its clock or perception misbehaves (README, "Reliability")."""

    max_clock_jump_s: float = 1.0
    """A step further than this from the previous one, forwards or backwards, is a clock
    fault [s]: counted, answered with a zero command, and the schedules re-anchored."""
    perception_timeout_s: float = 1.0
    """No perception frame (with or without a diver) stamped within this long before
    the current time: perception is stale and every command is zero [s]."""
    max_frame_lead_s: float = 0.5
    """Frames stamped further than this ahead of the runner's clock are rejected [s]."""
    max_pending_frames: int = 256
    """Frames handed in but not yet due; beyond this the two oldest are merged into one."""

    def __post_init__(self) -> None:
        check_fields(self, "watchdog")
        name = "watchdog.max_clock_jump_s"
        check_in_range(self.max_clock_jump_s, name, 0.0, 10.0, low_open=True)
        name = "watchdog.perception_timeout_s"
        check_in_range(self.perception_timeout_s, name, 0.0, 60.0, low_open=True)
        check_in_range(self.max_frame_lead_s, "watchdog.max_frame_lead_s", 0.0, 10.0)
        check_int_in_range(self.max_pending_frames, "watchdog.max_pending_frames", 1, 100_000)


# --- plus-filter: the DRP filter and the online box calibration ---
@dataclass(frozen=True)
class FilterConfig:
    """The DRP filter between the estimator and its consumers (see :mod:`adroc.core.filters`).

    ``kalman``: per axis (target x and y as fractions of the image, PD) a
    constant-velocity Kalman filter driven by the last command.  The ``*_per_command``
    gains are model assumptions (docs/sources.md#plus-filter), not measured figures.
    """

    kind: FilterKind = "none"
    """'none': raw DRPs (the paper); 'kalman': the filter."""
    target_noise: float = 0.02
    """Std of a target-point measurement, as a fraction of the image size."""
    box_pd_noise: float = 0.08
    """Std of a box-width PD measurement."""
    pose_pd_noise: float = 0.05
    """Std of a shoulder-width PD measurement."""
    target_accel_noise: float = 0.5
    """Process noise: white-acceleration density of the target point [image/s^2/sqrt(Hz)]."""
    pd_accel_noise: float = 0.3
    """Process noise: white-acceleration density of the PD [1/s^2/sqrt(Hz)]."""
    initial_rate_std: float = 0.3
    """Std of the unknown rates when the filter (re)starts [1/s]."""
    yaw_per_command: float = 0.7
    """Image widths per second the target moves left per unit of yaw command (assumption:
    LoCO's 0.77 rad/s turn in place at full command over its 64° in-water field of view)."""
    pitch_per_command: float = 0.0
    """Image heights per second the target moves down per unit of pitch command (0: no
    effect measurable per command in simulated approaches)."""
    surge_per_command: float = 0.0
    """PD per second gained per unit of surge, at PD = 1 (scaled by PD^2: PD is 1/distance);
    0: surge acts through the vehicle's slow acceleration, which the PD rate state follows."""
    gate_probability: float = 0.999
    """Measurements outside this chi-square probability are rejected as outliers."""
    max_rejections: int = 5
    """After this many rejected measurements in a row the filter restarts from the next."""
    max_predict_s: float = 0.0
    """Without a new observation the filter predicts for at most this long [s] (0: it
    emits nothing new until the next observation, and the consumers hold the last DRP as
    in the paper).  Off by default because measured to hurt in the simulated pool: on
    development seed 2 (243 trials) 95.5 % succeed without prediction, 94.7 % with 0.15 s
    and 87.2 % with 0.5 s, most of the difference in search failures (README, ADROC+)."""
    restart_after_s: float = 1.0
    """An observation more than this long after the previous one restarts the filter
    from it [s]: after a long gap the old rates and covariance say nothing."""

    def __post_init__(self) -> None:
        check_fields(self, "filter")
        for name in ("target_noise", "box_pd_noise", "pose_pd_noise", "target_accel_noise",
                     "pd_accel_noise", "initial_rate_std"):
            check_positive(getattr(self, name), f"filter.{name}")
        for name in ("yaw_per_command", "pitch_per_command", "surge_per_command"):
            check_in_range(getattr(self, name), f"filter.{name}", 0.0, 100.0)
        p = check_in_range(self.gate_probability, "filter.gate_probability", 0.5, 1.0)
        if p == 1.0:
            raise ConfigError("filter.gate_probability must be < 1, got 1.0")
        check_int_in_range(self.max_rejections, "filter.max_rejections", 1, 10_000)
        check_in_range(self.max_predict_s, "filter.max_predict_s", 0.0, 10.0)
        check_in_range(self.restart_after_s, "filter.restart_after_s", 0.0, 60.0, low_open=True)


@dataclass(frozen=True)
class CalibrationConfig:
    """Online box calibration: learn this diver's box/shoulder width ratio (core/calibration)."""

    online: bool = False
    """Learn the ratio while box and shoulders are both seen, and use it for the box PD."""
    min_pairs: int = 15
    """Paired frames needed before the learned ratio is used."""
    window: int = 60
    """The ratio is the median of the last this many accepted pairs."""
    max_pair_dt_s: float = 0.05
    """A box and a pose pair up when stamped at most this far apart [s]."""
    min_ratio: float = 0.8
    """Box/shoulder width ratios outside [min_ratio, max_ratio] are rejected."""
    max_ratio: float = 4.0
    gate: float = 0.25
    """Once calibrated, a pair further than this fraction from the median is rejected."""
    reset_on_lost: bool = True
    """Forget the learned ratio when the diver is lost (SEARCH entered): the next diver
    found may be another one.  A clock fault always forgets it."""

    def __post_init__(self) -> None:
        check_fields(self, "calibration")
        check_int_in_range(self.min_pairs, "calibration.min_pairs", 1, 100_000)
        check_int_in_range(self.window, "calibration.window", 1, 100_000)
        if self.window < self.min_pairs:
            raise ConfigError(
                f"calibration.window must be >= min_pairs ({self.min_pairs}), got {self.window}"
            )
        check_in_range(self.max_pair_dt_s, "calibration.max_pair_dt_s", 0.0, 10.0)
        check_positive(self.min_ratio, "calibration.min_ratio")
        if not check_finite(self.max_ratio, "calibration.max_ratio") > self.min_ratio:
            raise ConfigError(
                f"calibration.max_ratio must be > min_ratio ({self.min_ratio}), "
                f"got {self.max_ratio!r}"
            )
        check_positive(self.gate, "calibration.gate")
# --- /plus-filter ---


@dataclass(frozen=True)
class AdrocConfig:
    """The whole ADROC configuration tree."""

    name: str = "custom"
    description: str = ""
    drp: DRPConfig = field(default_factory=DRPConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    state_machine: StateMachineConfig = field(default_factory=StateMachineConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    """Which real perception backends ``adroc video`` runs (the simulator has its own models)."""
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    """Clock faults, stale perception and frames from the future."""
    pilot: PilotConfig = field(default_factory=PilotConfig)
    """How the command is handed on: held, or relayed at a fixed rate."""
    vehicle_link: VehicleLinkConfig = field(default_factory=VehicleLinkConfig)
    """How ``adroc mavlink`` flies an ArduSub vehicle."""
    targeting: TargetingConfig = field(default_factory=TargetingConfig)  # plus-multi
    """Which diver to approach among several, and how they are told apart."""
    filter: FilterConfig = field(default_factory=FilterConfig)  # plus-filter
    """The DRP filter (off by default: the paper's raw DRP)."""
    calibration: CalibrationConfig = field(default_factory=CalibrationConfig)  # plus-filter
    """Online box calibration (off by default)."""

    def __post_init__(self) -> None:
        check_fields(self, "")  # each section has checked its own fields
        if self.state_machine.stability.policy == "filtered" and self.filter.kind == "none":
            raise ConfigError(
                'state_machine.stability.policy = "filtered" needs a filter '
                '(filter.kind = "kalman"), got filter.kind = "none"'
            )
        det = self.perception.detector
        if det is not None and self.drp.label_match != "any" and (
                det.class_filter not in self.drp.diver_label):  # fmt: skip
            raise ConfigError(
                f"perception.detector.class_filter {det.class_filter!r} drops the boxes the DRP "
                f"looks for (drp.diver_label {self.drp.diver_label!r}): the detector keeps only "
                "classes whose name contains it; make the two agree, or set class_filter = ''"
            )

    def replace(self, **changes: Any) -> AdrocConfig:
        """Return a copy with dotted-path overrides, e.g. ``{'drp.box_target_ratio': 0.25}``."""
        from adroc.config.tree import replace_dotted  # the builder sits above the sections

        return replace_dotted(self, changes)
