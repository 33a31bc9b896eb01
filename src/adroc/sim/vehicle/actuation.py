"""The actuation chain of an ArduSub vehicle: pilot input -> flight mode -> mixer -> ESC -> thrust.

The simulator's ``ideal`` actuation maps a Command linearly to thrust
(:mod:`adroc.sim.vehicle.thrusters`).  ``ardusub`` models the chain between LoCO's
pilot node and the water (sources and assumptions in ``docs/sources.md#actuation-chain``):

1. **Pilot mapping**: each axis becomes an RC value ``1500 + round(400 v)`` [us]
   (LoCO's pilot; MANUAL_CONTROL's +-1000 gives the same at unit gain).
2. **Flight mode** (ArduSub ``mode_manual.cpp``, ``mode_stabilize.cpp``):
   MANUAL passes the sticks to the mixer, yaw scaled by ``ACRO_YAW_P / 4.5``.
   STABILIZE takes the yaw stick (after its RC dead zone) as a yaw-rate target
   of ``stick x 45 deg x ACRO_YAW_P`` per second, integrated into a heading
   target (kept within ``max_heading_error_deg`` of the heading) that a P angle
   loop and a PI rate loop track.  When the stick returns to centre it commands
   zero rate for ``heading_settle_s`` (250 ms) while the heading to hold follows
   the vehicle, then holds the heading reached (ArduSub's guard against "bounce
   back").  Forward and throttle pass through.  Roll and pitch
   holds need roll/pitch thrusters, which neither packaged frame has.
3. **Mixer** (ArduSub's 6-DOF motor mix): each motor's output is its factors
   times the inputs, clipped to [-1, 1]; the factors are the profile's mixing
   columns (forward = surge, yaw, throttle = the vertical column).
4. **ESC and thruster**: motor output -> ``1500 + 400 x out`` [us]; no thrust within
   ``esc_deadband_us`` of 1500; beyond it thrust grows as ``s ** curve_exponent`` of
   the normalised offset ``s`` (``reverse_curve_exponent`` in reverse), up to the
   thruster's forward or (smaller) reverse maximum.

Timing: ADROC's commands (10 Hz) are relayed at the pilot's own ticks
(``link_rate_hz``, LoCO's pilot: 10 Hz) after ``latency_s``; the autopilot holds
the last value between them.  The chain runs once per physics step (the
autopilot's own loop runs at 400 Hz: an approximation at 50 Hz).  It sets the
thrust setpoints directly; the profile's first-order thruster lag follows.
Pure Python: the ``ardusub`` actuation runs on the simulator's step-by-step
(slower) path, not in the compiled kernels.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Literal

from adroc._validate import check_in_range, check_non_negative, check_positive
from adroc.errors import ConfigError

ActuationModel = Literal["ideal", "ardusub"]
ArduSubMode = Literal["stabilize", "manual"]
NEUTRAL_US = 1500.0
PWM_RANGE_US = 400.0
"""ArduSub's RC and motor range either side of neutral (1100..1900 us)."""
ACRO_YAW_P_DEFAULT = 4.5
STICK_ANGLE_DEG = 45.0
"""ArduSub's full-stick input (4500 centidegrees), which ACRO_YAW_P turns into deg/s."""


@dataclass(frozen=True)
class ActuationParams:
    """The ``[actuation]`` table of a vehicle profile (each figure's source is in the profile)."""

    model: ActuationModel = "ideal"
    """The profile's default actuation ('ideal': the simulator's linear map)."""
    thruster: str = ""
    """The thruster type, for the record (T100, T200)."""
    max_forward_n: float = 23.14
    """Thrust at 1900 us [N]."""
    max_reverse_n: float = 18.14
    """Magnitude of the thrust at 1100 us [N]."""
    esc_deadband_us: float = 25.0
    """No thrust while |PWM - 1500| <= this [us]."""
    curve_exponent: float = 1.25
    """Forward thrust ~ (normalised PWM offset beyond the deadband) ** this (T100: 1.25)."""
    reverse_curve_exponent: float | None = None
    """The same in reverse (None: ``curve_exponent``; T100: 1.5)."""
    mode: ArduSubMode = "stabilize"
    """Flight mode of the in-process simulator (a MAVLink vehicle takes its mode from the link)."""
    acro_yaw_p: float = 4.5
    """ACRO_YAW_P: STABILIZE's yaw-rate gain [(deg/s) per 45 deg of stick]; MANUAL's yaw scale."""
    yaw_dead_zone_us: float = 40.0
    """RC yaw dead zone [us] (ArduSub's default for the yaw channel)."""
    angle_yaw_p: float = 6.0
    """Heading loop P gain [(rad/s)/rad] (ArduSub's ATC_ANG_YAW_P default)."""
    rate_yaw_kp: float = 0.18
    """Yaw-rate loop P gain [output per rad/s]."""
    rate_yaw_ki: float = 0.018
    """Yaw-rate loop I gain [output per rad]."""
    rate_yaw_imax: float = 0.222
    """Yaw-rate loop integrator limit [output]."""
    max_heading_error_deg: float = 20.0
    """The heading target is kept within this of the heading, so it cannot run away [deg]
    (ArduPilot: 120 deg/s^2 over ATC_ANG_YAW_P)."""
    heading_settle_s: float = 0.25
    """After the yaw stick returns to centre: zero rate for this long, the heading to hold
    following the vehicle, then hold the heading reached [s] (ArduSub: 250 ms; 0: go back
    to the heading target instead)."""
    latency_s: float = 0.0
    """Pilot input delay between ADROC and the autopilot [s] (in-process simulator only)."""
    link_rate_hz: float = 10.0
    """The pilot relays the command to the autopilot at this rate [Hz] (0: continuously);
    in-process simulator only (a MAVLink vehicle gets what the link sends)."""
    link_phase_s: float = 0.05
    """Offset of the pilot's ticks from ADROC's clock [s]."""

    def __post_init__(self) -> None:
        if self.model not in ("ideal", "ardusub"):
            raise ConfigError(f"actuation.model must be 'ideal' or 'ardusub', got {self.model!r}")
        if self.mode not in ("stabilize", "manual"):
            raise ConfigError(f"actuation.mode must be 'stabilize' or 'manual', got "
                              f"{self.mode!r}")
        check_positive(self.max_forward_n, "actuation.max_forward_n")
        check_positive(self.max_reverse_n, "actuation.max_reverse_n")
        check_in_range(self.esc_deadband_us, "actuation.esc_deadband_us", 0.0, 200.0)
        check_in_range(self.curve_exponent, "actuation.curve_exponent", 0.5, 4.0)
        if self.reverse_curve_exponent is not None:
            check_in_range(self.reverse_curve_exponent, "actuation.reverse_curve_exponent",
                           0.5, 4.0)
        check_in_range(self.yaw_dead_zone_us, "actuation.yaw_dead_zone_us", 0.0, 200.0)
        for key in ("acro_yaw_p", "angle_yaw_p", "rate_yaw_kp"):
            check_positive(getattr(self, key), f"actuation.{key}")
        for key in ("rate_yaw_ki", "rate_yaw_imax", "latency_s", "link_rate_hz", "link_phase_s",
                    "heading_settle_s"):
            check_non_negative(getattr(self, key), f"actuation.{key}")
        check_in_range(self.max_heading_error_deg, "actuation.max_heading_error_deg", 0.0, 180.0,
                       low_open=True)

    @property
    def reverse_exponent(self) -> float:
        """The reverse curve's exponent: ``reverse_curve_exponent``, else ``curve_exponent``."""
        return self.curve_exponent if self.reverse_curve_exponent is None \
            else self.reverse_curve_exponent


def actuation_params(table: Mapping[str, Any] | None) -> ActuationParams:
    """Validate a profile's ``[actuation]`` table (empty or None: the defaults)."""
    data = dict(table or {})
    known = {f.name for f in fields(ActuationParams)}
    for key, value in data.items():
        if key not in known:
            raise ConfigError(f"unknown key actuation.{key} (value {value!r}); "
                              f"known: {', '.join(sorted(known))}")
    for key, value in data.items():
        if key not in ("model", "mode", "thruster") and (
            isinstance(value, bool) or not isinstance(value, int | float)
        ):
            raise ConfigError(f"actuation.{key} must be a number, got {value!r}")
    return ActuationParams(**data)


def rc_us(value: float) -> float:
    """The RC value of a normalised pilot axis, relative to 1500 [us] (integer microseconds)."""
    return float(round(PWM_RANGE_US * max(-1.0, min(1.0, value))))


def dead_zoned(offset_us: float, dead_zone_us: float) -> float:
    """A stick's normalised input after its dead zone (ArduSub's ``control_in``), in [-1, 1]."""
    magnitude = abs(offset_us) - dead_zone_us
    if magnitude <= 0.0:
        return 0.0
    return math.copysign(min(1.0, magnitude / (PWM_RANGE_US - dead_zone_us)), offset_us)


def esc_thrust_n(motor_out: float, p: ActuationParams) -> float:
    """Thrust [N] of one thruster at a normalised motor output in [-1, 1]."""
    offset = PWM_RANGE_US * max(-1.0, min(1.0, motor_out))
    magnitude = abs(offset) - p.esc_deadband_us
    if magnitude <= 0.0:
        return 0.0
    s = magnitude / (PWM_RANGE_US - p.esc_deadband_us)
    if offset > 0.0:
        return float(p.max_forward_n * s**p.curve_exponent)
    return float(-p.max_reverse_n * s**p.reverse_exponent)


class ArduSubChain:
    """The chain for one vehicle: pilot axes and the vehicle's yaw state -> thrust setpoints.

    Parameters
    ----------
    mixing
        The profile's mixing rows (surge, yaw, vertical) per thruster.
    params
        The profile's ``[actuation]`` table.
    dt_s
        The step the chain is called at [s].
    """

    def __init__(self, mixing: list[tuple[float, float, float]], params: ActuationParams,
                 dt_s: float) -> None:
        self.mixing = [tuple(float(v) for v in row) for row in mixing]
        self.params = params
        self.dt_s = check_positive(dt_s, "dt_s")
        self.reset()

    def reset(self) -> None:
        """Clear the integrator and the heading target."""
        self.integral = 0.0
        self.heading_target_rad: float | None = None
        self.since_stick_s = math.inf
        """Time since the yaw stick was last off centre [s]."""
        self.hold_heading_rad: float | None = None
        """The heading to hold once ``heading_settle_s`` has passed (None: none yet)."""
        self.yaw_out = 0.0

    def yaw_output(self, stick: float, mode: ArduSubMode, yaw_rad: float, r_rad_s: float) -> float:
        """The yaw input to the mixer, in [-1, 1], for a normalised yaw stick."""
        p = self.params
        offset = rc_us(stick)
        if mode == "manual":  # STABILIZE, entered again, holds the heading it is entered at
            self.heading_target_rad = self.hold_heading_rad = None
            self.since_stick_s = math.inf
            return max(-1.0, min(1.0, offset / PWM_RANGE_US * p.acro_yaw_p / ACRO_YAW_P_DEFAULT))
        target_rate = math.radians(dead_zoned(offset, p.yaw_dead_zone_us) * STICK_ANGLE_DEG
                                   * p.acro_yaw_p)
        if self.heading_target_rad is None:
            self.heading_target_rad = yaw_rad
        if target_rate != 0.0:
            self.since_stick_s = 0.0
        elif p.heading_settle_s > 0.0:
            self.since_stick_s += self.dt_s
            if self.since_stick_s <= p.heading_settle_s:
                self.hold_heading_rad = yaw_rad  # the heading to hold follows the vehicle
            elif self.hold_heading_rad is not None:
                self.heading_target_rad = self.hold_heading_rad
        limit = math.radians(p.max_heading_error_deg)
        target = self.heading_target_rad + target_rate * self.dt_s
        error = math.remainder(target - yaw_rad, math.tau)
        error = max(-limit, min(limit, error))
        self.heading_target_rad = yaw_rad + error
        rate_demand = target_rate + p.angle_yaw_p * error
        rate_error = rate_demand - r_rad_s
        self.integral = max(-p.rate_yaw_imax, min(p.rate_yaw_imax,
                                                  self.integral + p.rate_yaw_ki * rate_error
                                                  * self.dt_s))
        return max(-1.0, min(1.0, p.rate_yaw_kp * rate_error + self.integral))

    def thrust_n(self, forward: float, yaw: float, throttle: float, mode: ArduSubMode,
                 yaw_rad: float, r_rad_s: float) -> list[float]:
        """Thrust setpoint of each thruster [N] for the pilot axes (each in [-1, 1])."""
        self.yaw_out = y = self.yaw_output(yaw, mode, yaw_rad, r_rad_s)
        f = rc_us(forward) / PWM_RANGE_US
        t = rc_us(throttle) / PWM_RANGE_US
        out = []
        for a, b, c in self.mixing:
            motor = max(-1.0, min(1.0, a * f + b * y + c * t))
            out.append(esc_thrust_n(motor, self.params))
        return out


class ActuatedVehicle:
    """The chain in front of a :class:`~adroc.sim.vehicle.model.Vehicle`, in-process.

    ADROC's command is the pilot input (surge -> forward, yaw -> yaw, pitch ->
    the vertical column, as ``adroc mavlink`` maps it with ``pitch_axis = 'heave'``),
    delayed by ``latency_s`` and relayed at the pilot's ticks (``link_rate_hz``, offset
    ``link_phase_s``); :meth:`apply` is called before every physics step.
    """

    def __init__(self, vehicle: Any, params: ActuationParams) -> None:
        self.vehicle = vehicle
        self.params = params
        self.chain = ArduSubChain([t.mixing for t in vehicle.profile.thrusters], params,
                                  vehicle.dt_s)
        self._queue: deque[tuple[float, Any]] = deque()
        self._current: Any = None
        self._sent: Any = None
        self._period = 1.0 / params.link_rate_hz if params.link_rate_hz > 0 else 0.0
        self._next_send = params.link_phase_s

    def apply(self, command: Any, t_s: float) -> None:
        """Set the thrust setpoints for the next step from ``command`` given at ``t_s`` [s]."""
        queue = self._queue
        queue.append((t_s, command))
        due = t_s - self.params.latency_s + 1e-9
        while queue and queue[0][0] <= due:
            self._current = queue.popleft()[1]
        if self._period == 0.0:
            self._sent = self._current
        elif t_s + 1e-9 >= self._next_send:  # a pilot tick: relay the newest command
            self._sent = self._current
            while self._next_send <= t_s + 1e-9:
                self._next_send += self._period
        cmd = self._sent
        v = self.vehicle
        state = v.kernel_arrays[0]
        if cmd is None:
            thrust = [0.0] * len(v.profile.thrusters)
        else:
            thrust = self.chain.thrust_n(cmd.surge, cmd.yaw, cmd.pitch, self.params.mode,
                                         float(state[5]), float(state[11]))
        v.set_thrust_setpoints_n(thrust)


def actuated(vehicle: Any, model: str | None) -> ActuatedVehicle | None:
    """The chain for ``vehicle`` if ``model`` (or, when None, its profile) asks for 'ardusub'."""
    params = actuation_params(vehicle.profile.actuation)
    chosen = params.model if model is None else model
    if chosen not in ("ideal", "ardusub"):
        raise ConfigError(f"actuation must be 'ideal' or 'ardusub', got {chosen!r}")
    return ActuatedVehicle(vehicle, params) if chosen == "ardusub" else None
