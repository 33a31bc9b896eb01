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
from typing import Any

from adroc._validate import (
    check_fields,
    check_finite,
    check_in_range,
    check_int_in_range,
    check_non_negative,
    check_positive,
)
from adroc.config.common import (
    MAX_RATE_HZ,
    AgeFrom,
    ControllerUpdate,
    DeadzoneOn,
    DerivativeForm,
    DRPAgeFrom,
    EdgeBoxPD,
    LabelMatch,
    MissPolicy,
    PilotMode,
    TargetPointMode,
    TargetRounding,
)
from adroc.config.control import (
    GainScheduleConfig,
    ProximityGuardConfig,
    SurgeProfileConfig,
    YawFirstConfig,
)
from adroc.config.degraded import DegradedConfig
from adroc.config.filtering import CalibrationConfig, FilterConfig
from adroc.config.perception import PerceptionConfig
from adroc.config.state_machine import StateMachineConfig
from adroc.config.targeting import TargetingConfig
from adroc.config.vehicle_link import VehicleLinkConfig
from adroc.errors import ConfigError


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
    proximity_guard: ProximityGuardConfig = field(default_factory=ProximityGuardConfig)
    """Full reverse while any PD says the diver is much nearer than ideal."""
    degraded: DegradedConfig = field(default_factory=DegradedConfig)
    """Detect a failed rear thruster; then approach on the other in a zig-zag."""
    max_recede_per_s: float = 0.0
    """How fast the PD the controller acts on may say the diver moved away, in ideal
    distances a second (its ``1 / PD`` grows at most this fast; a nearer reading is taken
    at once).  A diver cannot recede faster than the vehicle backs off plus a swim, so a
    PD that suddenly reads far (a diver seen side on, or very near) does not send the
    vehicle forward at once.  Only the controller is limited: the state machine's
    stability test reads the filter's PD.  Kept across the controller's resets (the
    allowance grows with the time since).  0 (the default): off."""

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
        check_in_range(self.max_recede_per_s, "controller.max_recede_per_s", 0.0, 100.0)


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
                det.class_filter not in self.drp.diver_label):
            raise ConfigError(
                f"perception.detector.class_filter {det.class_filter!r} drops the boxes the DRP "
                f"looks for (drp.diver_label {self.drp.diver_label!r}): the detector keeps only "
                "classes whose name contains it; make the two agree, or set class_filter = ''"
            )

    def replace(self, **changes: Any) -> AdrocConfig:
        """Return a copy with dotted-path overrides, e.g. ``{'drp.box_target_ratio': 0.25}``."""
        from adroc.config.tree import replace_dotted  # the builder sits above the sections

        return replace_dotted(self, changes)
