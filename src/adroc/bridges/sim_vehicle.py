"""A simulated ArduSub vehicle that speaks MAVLink, as ArduSub SITL does, for ``adroc sim-vehicle``.

It steps the simulator's vehicle dynamics (:class:`adroc.sim.vehicle.model.Vehicle`)
in real time or ``speed`` times faster, and on its connection:

* sends HEARTBEAT at 1 Hz as MAV_TYPE_SUBMARINE / MAV_AUTOPILOT_ARDUPILOTMEGA,
  with the armed flag and ArduSub's custom mode number;
* answers MAV_CMD_DO_SET_MODE and MAV_CMD_COMPONENT_ARM_DISARM with COMMAND_ACK
  (and takes SET_MODE);
* takes MANUAL_CONTROL and RC_CHANNELS_OVERRIDE (ArduSub's default RCMAP) as pilot input;
* streams ATTITUDE and LOCAL_POSITION_NED (relative to its start, which is the
  NED origin with heading 0) at ``stream_rate_hz`` of its own time;
* applies the autopilot's failsafes: disarmed means no thrust; pilot input
  older than ``pilot_timeout_s`` is replaced by neutral (FS_PILOT_TIMEOUT);
  with ``gcs_failsafe`` 'disarm', a ground-station heartbeat lost for
  ``gcs_timeout_s`` disarms (FS_GCS_ENABLE 2, FS_GCS_TIMEOUT).

Pilot input becomes thrust through an actuation model: 'ideal' is the
simulator's linear map (forward -> surge, yaw -> yaw, throttle -> the profile's
vertical column, the one ``adroc simulate`` drives with pitch);
'ardusub' is :mod:`adroc.sim.vehicle.actuation` (flight mode, mixer, ESC, thruster curve).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

from adroc.bridges.mavlink_link import (
    ARDUSUB_MODES,
    GCS_FAILSAFE_ACTIONS,
    MAV_CMD_COMPONENT_ARM_DISARM,
    MAV_CMD_DO_SET_MODE,
    MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    MAV_MODE_FLAG_SAFETY_ARMED,
    MAV_RESULT_ACCEPTED,
    MAV_TYPE_GCS,
    MAV_TYPE_SUBMARINE,
    open_mavutil,
    parse_connection,
)
from adroc.bridges.pilot import NEUTRAL, PilotAxes, axes_from_manual_control, axes_from_rc
from adroc.errors import InputError
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import load_vehicle_profile
from adroc.types import Command

log = logging.getLogger("adroc.sim_vehicle")
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_STATE_STANDBY, MAV_STATE_ACTIVE = 3, 4
MAV_RESULT_FAILED, MAV_RESULT_UNSUPPORTED = 4, 3
MAV_MODE_FLAG_MANUAL_INPUT_ENABLED = 64
VEHICLE_SYSTEM_ID, VEHICLE_COMPONENT_ID = 1, 1


@dataclass(slots=True)
class SimVehicleOptions:
    """Settings of the simulated vehicle (times in its own clock)."""

    vehicle: str = "loco"
    actuation: str = "ideal"
    speed: float = 1.0
    stream_rate_hz: float = 20.0
    pilot_timeout_s: float = 3.0
    gcs_failsafe: str = "warn"
    gcs_timeout_s: float = 5.0
    dt_s: float = 0.02
    rc_reversed: frozenset[int] = field(default_factory=frozenset)
    duration_s: float | None = None

    def __post_init__(self) -> None:
        if not self.speed > 0 or not math.isfinite(self.speed):
            raise InputError(f"--speed must be a positive number, got {self.speed!r}")
        if not 10.0 <= self.stream_rate_hz <= 50.0:
            raise InputError(f"--stream-rate must be in 10..50 Hz, got {self.stream_rate_hz!r}")
        if self.actuation not in ("ideal", "ardusub"):
            raise InputError(f"--actuation must be ideal or ardusub, got {self.actuation!r}")
        if self.gcs_failsafe not in GCS_FAILSAFE_ACTIONS:
            raise InputError(f"--gcs-failsafe must be disabled, warn or disarm, got "
                             f"{self.gcs_failsafe!r}")
        for ch in self.rc_reversed:
            if not 1 <= ch <= 8:
                raise InputError(f"--rc-reversed channels must be in 1..8, got {ch!r}")


def ideal_command(axes: PilotAxes) -> Command:
    """The 'ideal' actuation: today's linear map, throttle on the profile's vertical column."""
    return Command(surge=axes.forward, yaw=axes.yaw, pitch=axes.throttle)


class SimVehicle:
    """The simulated autopilot and vehicle on one MAVLink connection."""

    def __init__(self, url: str, options: SimVehicleOptions) -> None:
        self.url, self.options = url, options
        self.device, self.baud = parse_connection(url)
        self.profile = load_vehicle_profile(options.vehicle)
        self.vehicle = Vehicle(self.profile, options.dt_s)
        self.vehicle.reset([0.0] * 6)
        self.armed = False
        self.mode = ARDUSUB_MODES["manual"]
        self.axes = NEUTRAL
        self.pilot_at_s = -math.inf
        self.gcs_at_s = -math.inf
        self.counts = {"manual_control": 0, "rc_override": 0, "pilot_timeouts": 0,
                       "gcs_failsafes": 0, "acks": 0}
        self._pilot_failsafe = False
        self._gcs_failsafe = False
        self._conn: Any = None
        self._actuation: Any = None
        if options.actuation == "ardusub":
            from adroc.sim.vehicle.actuation import ArduSubChain, actuation_params

            self._actuation = ArduSubChain([t.mixing for t in self.profile.thrusters],
                                           actuation_params(self.profile.actuation), options.dt_s)

    @property
    def time_s(self) -> float:
        """The vehicle's clock [s]."""
        return self.vehicle.time_s

    # -- messages ------------------------------------------------------------------------
    def open(self) -> None:
        """Open the connection."""
        mavutil = open_mavutil()
        kwargs: dict[str, Any] = {"source_system": VEHICLE_SYSTEM_ID,
                                  "source_component": VEHICLE_COMPONENT_ID,
                                  "dialect": "ardupilotmega"}
        if self.baud is not None:
            kwargs["baud"] = self.baud
        self._conn = mavutil.mavlink_connection(self.device, **kwargs)
        self._conn.mav.WIRE_PROTOCOL_VERSION = "2.0"

    def close(self) -> None:
        """Close the connection."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    def _ack(self, command: int, result: int) -> None:
        self._conn.mav.command_ack_send(command, result)
        self.counts["acks"] += 1

    def _set_mode(self, number: int) -> int:
        if number not in ARDUSUB_MODES.values():
            return MAV_RESULT_FAILED
        self.mode = number
        return MAV_RESULT_ACCEPTED

    def _take(self, msg: Any) -> None:
        kind, now = msg.get_type(), self.time_s
        if kind == "HEARTBEAT" and msg.type == MAV_TYPE_GCS:
            self.gcs_at_s = now
        elif kind == "MANUAL_CONTROL":
            self.axes = axes_from_manual_control(msg.x, msg.y, msg.z, msg.r,
                                                 getattr(msg, "s", 0),
                                                 getattr(msg, "enabled_extensions", 0))
            self.pilot_at_s = now
            self.counts["manual_control"] += 1
        elif kind == "RC_CHANNELS_OVERRIDE":
            chans = [getattr(msg, f"chan{i}_raw") for i in range(1, 9)]
            self.axes = axes_from_rc(chans, self.options.rc_reversed)
            self.pilot_at_s = now
            self.counts["rc_override"] += 1
        elif kind == "COMMAND_LONG":
            if msg.command == MAV_CMD_DO_SET_MODE:
                self._ack(msg.command, self._set_mode(int(msg.param2)))
            elif msg.command == MAV_CMD_COMPONENT_ARM_DISARM:
                self.armed = msg.param1 >= 0.5
                log.warning("%s", "armed" if self.armed else "disarmed")
                self._ack(msg.command, MAV_RESULT_ACCEPTED)
            else:
                self._ack(msg.command, MAV_RESULT_UNSUPPORTED)
        elif kind == "SET_MODE" and msg.base_mode & MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self._set_mode(int(msg.custom_mode))

    def _send_heartbeat(self) -> None:
        base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if self.armed:
            base |= MAV_MODE_FLAG_SAFETY_ARMED
        state = MAV_STATE_ACTIVE if self.armed else MAV_STATE_STANDBY
        self._conn.mav.heartbeat_send(MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                                      self.mode, state)

    def _send_pose(self) -> None:
        v = self.vehicle
        ms = int(round(1000.0 * v.time_s))
        n, e, d, roll, pitch, yaw = v.eta.tolist()
        u, vv, w, p, q, r = v.nu.tolist()
        yaw_wrapped = math.atan2(math.sin(yaw), math.cos(yaw))
        self._conn.mav.attitude_send(ms, roll, pitch, yaw_wrapped, p, q, r)
        # NED velocity from the body velocity (yaw only: roll and pitch stay small).
        c, s = math.cos(yaw), math.sin(yaw)
        self._conn.mav.local_position_ned_send(ms, n, e, d, c * u - s * vv, s * u + c * vv, w)

    # -- the autopilot -------------------------------------------------------------------
    def _pilot_input(self) -> PilotAxes:
        """The pilot input after the failsafes (neutral when disarmed or timed out)."""
        o, now = self.options, self.time_s
        timed_out = now - self.pilot_at_s > o.pilot_timeout_s
        if timed_out and not self._pilot_failsafe and self.pilot_at_s > -math.inf:
            self.counts["pilot_timeouts"] += 1
            log.warning("pilot input timeout (%.1f s): neutral", o.pilot_timeout_s)
        self._pilot_failsafe = timed_out
        gcs_lost = now - self.gcs_at_s > o.gcs_timeout_s and self.gcs_at_s > -math.inf
        if gcs_lost and not self._gcs_failsafe and o.gcs_failsafe != "disabled":
            self.counts["gcs_failsafes"] += 1
            log.warning("ground station heartbeat lost (%.1f s)", o.gcs_timeout_s)
            if o.gcs_failsafe == "disarm":
                self.armed = False
        self._gcs_failsafe = gcs_lost
        return NEUTRAL if timed_out or not self.armed else self.axes

    def step(self) -> None:
        """One physics step with the current pilot input."""
        axes = self._pilot_input()
        mode = "stabilize" if self.mode == ARDUSUB_MODES["stabilize"] else "manual"
        if self._actuation is not None:
            eta, nu = self.vehicle.eta, self.vehicle.nu
            if not self.armed:
                self._actuation.reset()
            self.vehicle.set_thrust_setpoints_n(self._actuation.thrust_n(
                axes.forward, axes.yaw, axes.throttle, mode, float(eta[5]), float(nu[5])))
        else:
            self.vehicle.set_command(ideal_command(axes))
        self.vehicle.step()

    def run(self) -> None:
        """Run until the duration (if any) or until interrupted."""
        o = self.options
        if self._conn is None:
            self.open()
        every = max(1, round(1.0 / (o.stream_rate_hz * o.dt_s)))
        beat_every = max(1, round(1.0 / o.dt_s))
        start = time.monotonic()
        k = 0
        while o.duration_s is None or self.time_s < o.duration_s:
            while (msg := self._conn.recv_match(blocking=False)) is not None:
                self._take(msg)
            if k % beat_every == 0:
                self._send_heartbeat()
            if k % every == 0:
                self._send_pose()
            self.step()
            k += 1
            delay = start + self.time_s / o.speed - time.monotonic()
            if delay > 0:
                time.sleep(delay)
