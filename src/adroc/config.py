"""One typed, validated configuration tree, its presets and its loaders.

The tree is frozen dataclasses.  :func:`config_from_dict` builds it from plain
data (as read from TOML or YAML), rejecting unknown keys and out-of-range
values with a :class:`~adroc.errors.ConfigError` that names the key path and
the value.  Presets are data files in ``adroc/presets``.
"""

from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal, TypeVar

from adroc._loading import deep_merge, read_table
from adroc._validate import (
    check_choices,
    check_finite,
    check_in_range,
    check_int_in_range,
    check_non_negative,
    check_positive,
    short_repr,
)
from adroc.config_perception import DetectorConfig, PerceptionConfig, PoseConfig
from adroc.config_targeting import TargetingConfig  # plus-multi
from adroc.config_vehicle_link import VehicleLinkConfig
from adroc.errors import ConfigError

__all__ = [
    "AdrocConfig", "ControllerConfig", "DRPConfig", "DetectorConfig", "PIDConfig",
    "PerceptionConfig", "PoseConfig", "SearchConfig", "StabilityConfig", "StateMachineConfig",
    "PilotConfig", "WatchdogConfig",
    "config_from_dict", "config_to_dict", "load_config", "load_preset", "preset_names",
    "resolve_config", "VehicleLinkConfig", "TargetingConfig",
]  # fmt: skip

TargetPointMode = Literal["mean", "pose_only"]
StabilityPolicyName = Literal["mean_error", "window"]
LabelMatch = Literal["contains", "exact", "any"]
MissPolicy = Literal["clear", "hold"]
AgeFrom = Literal["capture", "arrival"]
DRPAgeFrom = Literal["observation", "estimate"]
TargetRounding = Literal["none", "truncate"]
ControllerUpdate = Literal["on_drp", "every_tick"]
DerivativeForm = Literal["filtered", "released"]
DeadzoneOn = Literal["error", "output"]
ApproachChecks = Literal["visible_first", "stable_first"]
PilotMode = Literal["hold", "relay"]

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

    def __post_init__(self) -> None:
        check_choices(self, "drp")
        check_in_range(self.rate_hz, "drp.rate_hz", 0.0, MAX_RATE_HZ, low_open=True)
        check_positive(self.observation_timeout_s, "drp.observation_timeout_s")
        check_in_range(self.box_target_ratio, "drp.box_target_ratio", 0.0, 1.0, low_open=True)
        check_in_range(self.pose_target_ratio, "drp.pose_target_ratio", 0.0, 1.0, low_open=True)
        check_in_range(self.min_box_confidence, "drp.min_box_confidence", 0.0, 1.0)
        check_in_range(self.min_shoulder_confidence, "drp.min_shoulder_confidence", 0.0, 1.0)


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

    def __post_init__(self) -> None:
        # Named by the class here; the loader names the key path (controller.surge...).
        self._check("PIDConfig")

    def _check(self, name: str) -> None:
        for gain in ("kp", "ki", "kd"):
            check_non_negative(getattr(self, gain), f"{name}.{gain}")
        check_non_negative(self.derivative_tau_s, f"{name}.derivative_tau_s")
        check_non_negative(self.integral_limit, f"{name}.integral_limit")
        check_non_negative(self.deadzone, f"{name}.deadzone")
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
    min_samples: int = 1
    """No output until this many DRPs have been seen since the last reset."""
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
    surge: PIDConfig = field(default_factory=lambda: PIDConfig(kp=0.5))
    yaw: PIDConfig = field(default_factory=lambda: PIDConfig(kp=0.8, kd=0.04))
    pitch: PIDConfig = field(default_factory=lambda: PIDConfig(kp=0.7, kd=0.21, sign=-1.0))

    def __post_init__(self) -> None:
        check_choices(self, "controller")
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

    policy: StabilityPolicyName = "window"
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

    def __post_init__(self) -> None:
        check_choices(self, "state_machine.stability")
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


@dataclass(frozen=True)
class SearchConfig:
    """The SEARCH behaviour, chosen by name (see :mod:`adroc.core.search`)."""

    behaviour: str = "pulsed_yaw"
    """Name of a registered search behaviour: 'pulsed_yaw', 'pulsed_yaw_ticks' or
    'constant_yaw'."""
    yaw: float = 0.2
    """Yaw command while turning (sign chooses the direction)."""
    on_s: float = 1.0
    """'pulsed_yaw': turn for this long [s] ..."""
    off_s: float = 1.0
    """... then hold still for this long [s]."""
    on_ticks: int = 10
    """'pulsed_yaw_ticks': turn for this many state-machine ticks ..."""
    off_ticks: int = 11
    """... then hold still for this many; the first turn comes on the tick after SEARCH is
    entered (released code: 10 on, 11 off, a 2.1 s period at 10 Hz)."""
    restart_on_entry: bool = True
    """'pulsed_yaw_ticks': restart the pattern at every SEARCH entry (released code: the
    counter runs on across entries, so a later SEARCH may begin in its still phase)."""

    def __post_init__(self) -> None:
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

    def __post_init__(self) -> None:
        check_choices(self, "state_machine")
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
        check_choices(self, "pilot")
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
        name = "watchdog.max_clock_jump_s"
        check_in_range(self.max_clock_jump_s, name, 0.0, 10.0, low_open=True)
        name = "watchdog.perception_timeout_s"
        check_in_range(self.perception_timeout_s, name, 0.0, 60.0, low_open=True)
        check_in_range(self.max_frame_lead_s, "watchdog.max_frame_lead_s", 0.0, 10.0)
        check_int_in_range(self.max_pending_frames, "watchdog.max_pending_frames", 1, 100_000)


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

    def replace(self, **changes: Any) -> AdrocConfig:
        """Return a copy with dotted-path overrides, e.g. ``{'drp.box_target_ratio': 0.25}``."""
        data = config_to_dict(self)
        for dotted, value in changes.items():
            _set_dotted(data, dotted.replace("__", "."), value)
        return config_from_dict(data)


T = TypeVar("T")


def _set_dotted(data: dict[str, Any], dotted: str, value: Any) -> None:
    keys = dotted.split(".")
    node = data
    for key in keys[:-1]:
        child = node.get(key)
        if not isinstance(child, dict):
            raise ConfigError(f"unknown configuration key {dotted!r}")
        node = child
    if keys[-1] not in node:
        raise ConfigError(f"unknown configuration key {dotted!r}")
    node[keys[-1]] = value


def _build(cls: type[T], data: Mapping[str, Any], path: str) -> T:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path or 'configuration'} must be a table, got {short_repr(data)}")
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        where = f"{path}.{key}" if path else str(key)
        if key not in known:
            raise ConfigError(
                f"unknown configuration key {where!r} (value {short_repr(value)}); "
                f"known keys here: {', '.join(sorted(known))}"
            )
        kwargs[key] = _coerce(hints[key], value, where)
    try:
        return cls(**kwargs)
    except TypeError as exc:  # pragma: no cover - guarded by the key check above
        raise ConfigError(f"{path}: {exc}") from exc
    except ConfigError as exc:  # a section that names itself by class: name the key path
        own = f"{cls.__name__}."
        if path and str(exc).startswith(own):
            raise ConfigError(f"{path}.{str(exc)[len(own):]}") from None
        raise


def _coerce(hint: Any, value: Any, where: str) -> Any:
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, where)  # type: ignore[arg-type]
    origin = typing.get_origin(hint)
    if origin is Literal:
        return value  # each section checks its choices in __post_init__ (check_choices)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where} must be a number, got {short_repr(value)}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer, got {short_repr(value)}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, got {short_repr(value)}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {short_repr(value)}")
        return value
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if type(None) in typing.get_args(hint) and (value is None or value == "none"):
            return None  # an optional section or value switched off
        if len(args) == 1:
            return _coerce(args[0], value, where)
        return value  # pragma: no cover - no wider unions in the tree
    return value  # pragma: no cover


def config_from_dict(data: Mapping[str, Any]) -> AdrocConfig:
    """Build and validate an :class:`AdrocConfig` from plain data."""
    return _build(AdrocConfig, data, "")


def config_to_dict(config: AdrocConfig) -> dict[str, Any]:
    """Plain-data form of a configuration (round-trips through :func:`config_from_dict`)."""
    return dataclasses.asdict(config)


def load_config(path: str | Path) -> AdrocConfig:
    """Load and validate a configuration file (TOML or YAML).

    A top-level ``preset = "paper"`` key starts from that preset and applies
    the file's other keys on top of it.
    """
    data = read_table(path, what="configuration file")
    base = data.pop("preset", None)
    if base is None:
        return config_from_dict(data)
    if not isinstance(base, str):
        raise ConfigError(f"preset must be a preset name, got {short_repr(base)}")
    merged = deep_merge(config_to_dict(load_preset(base)), data)
    return config_from_dict(merged)


def preset_names() -> list[str]:
    """Names of the bundled presets."""
    root = resources.files("adroc") / "presets"
    return sorted(p.name[: -len(".toml")] for p in root.iterdir() if p.name.endswith(".toml"))


def load_preset(name: str) -> AdrocConfig:
    """Load a bundled preset by name (``paper``, ``released-code``)."""
    names = preset_names()
    if name not in names:
        raise ConfigError(f"unknown preset {name!r}; available: {', '.join(names)}")
    resource = resources.files("adroc") / "presets" / f"{name}.toml"
    return config_from_dict(tomllib.loads(resource.read_text(encoding="utf-8")))


def resolve_config(preset: str | None = None, config_path: str | Path | None = None) -> AdrocConfig:
    """The configuration a command line asks for: a file, else a preset, else ``paper``."""
    if config_path is not None:
        return load_config(config_path)
    return load_preset(preset or "paper")
