"""A MAVLink connection to an ArduSub autopilot, as a ground station holds it (pymavlink).

:class:`MavlinkLink` opens a connection URL, sends the ground station's
heartbeat, waits for the vehicle's, sets the flight mode, arms and disarms
(each answered by COMMAND_ACK), sends pilot input, and keeps what the vehicle
last reported (:class:`VehicleStatus`).  Every time is read from the injected
``clock`` [s], so a simulated vehicle run N times faster is talked to in its own time.
ArduSub's mode numbers and commands: ``docs/sources.md#vehicle-link``.
"""

from __future__ import annotations

import math
import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from adroc._optional import require
from adroc.bridges.pilot import ManualControl
from adroc.errors import AdrocError, InputError

GCS_FAILSAFE_ACTIONS = ("disabled", "warn", "disarm")
"""ArduSub's actions on a lost ground-station heartbeat (``FS_GCS_ENABLE`` 0, 1, 2) that the
simulated vehicle applies (docs/sources.md#vehicle-link)."""
ARDUSUB_MODES = {"stabilize": 0, "acro": 1, "alt_hold": 2, "poshold": 16, "manual": 19}
"""ArduSub's custom mode numbers (``ArduSub/defines.h``, control_mode_t)."""
MAV_CMD_DO_SET_MODE = 176
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_TYPE_GCS = 6
MAV_TYPE_SUBMARINE = 12
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4
MAV_RESULT_ACCEPTED = 0
GCS_SYSTEM_ID = 255
GCS_COMPONENT_ID = 190  # MAV_COMP_ID_MISSIONPLANNER, as ground stations use

_NET = re.compile(r"^(udpin|udpout|udp|tcp|tcpin):([^:]+):(\d+)$")


def open_mavutil() -> Any:
    """The ``pymavlink.mavutil`` module, set to MAVLink 2 (its dialect is chosen per connection).

    mavutil picks the MAVLink 2 message set (MANUAL_CONTROL's extension fields)
    only when ``MAVLINK20`` is in the environment as a connection is made.
    """
    os.environ["MAVLINK20"] = "1"
    return require("pymavlink.mavutil", "robot", "pymavlink")


class LinkError(AdrocError, RuntimeError):
    """The vehicle did not answer, or refused a command."""


def parse_connection(url: str) -> tuple[str, int | None]:
    """Check a connection URL; return (pymavlink device string, baud or None).

    Accepted: ``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``udp:HOST:PORT``
    (= udpin), ``tcp:HOST:PORT``, ``tcpin:HOST:PORT``, and a serial device
    ``/dev/ttyACM0``, ``/dev/serial/by-id/...`` or ``COM3``, with an optional ``,BAUD``
    as MAVProxy's ``--master`` takes it.
    """
    text = url.strip()
    m = _NET.match(text)
    if m:
        port = int(m.group(3))
        if not 0 < port < 65536:
            raise InputError(f"connection {url!r}: port must be in 1..65535, got {port}")
        return text, None
    device, _, baud = text.partition(",")
    if device.startswith("/dev/") or re.fullmatch(r"COM\d+", device):
        if baud and not baud.isdigit():
            raise InputError(f"connection {url!r}: the baud rate must be a number, got {baud!r}")
        return device, int(baud) if baud else 115200
    raise InputError(
        f"connection {url!r} is not a MAVLink URL: use udpin:HOST:PORT, udpout:HOST:PORT, "
        "tcp:HOST:PORT or a serial device such as /dev/ttyACM0[,115200]"
    )


@dataclass(slots=True)
class VehicleStatus:
    """What the vehicle last reported, with the link-clock time each report arrived [s]."""

    heartbeat_at_s: float = -math.inf
    system_id: int = 0
    component_id: int = 0
    armed: bool = False
    custom_mode: int = -1
    attitude: tuple[float, float, float] | None = None
    """ATTITUDE roll, pitch, yaw [rad]."""
    position_ned_m: tuple[float, float, float] | None = None
    """LOCAL_POSITION_NED x, y, z [m], relative to the vehicle's origin."""
    pose_at_s: float = -math.inf
    """Link-clock time of the newest ATTITUDE or LOCAL_POSITION_NED [s]."""
    time_boot_s: float = 0.0
    """The vehicle's own clock in its newest timed message [s]."""


class MavlinkLink:
    """One MAVLink connection to one vehicle.

    Parameters
    ----------
    url
        Connection URL (:func:`parse_connection`).
    clock
        The time [s] every timeout and report is measured in.
    sleep
        Wait this many clock seconds (a scaled clock scales its sleeps).
    """

    def __init__(self, url: str, *, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        self.device, self.baud = parse_connection(url)
        self.url = url
        self.clock, self.sleep = clock, sleep
        self.vehicle = VehicleStatus()
        self.sent: dict[str, int] = {}
        """Messages sent, by type."""
        self._conn: Any = None
        self._acks: dict[int, int] = {}

    def open(self) -> None:
        """Open the connection (MAVLink 2)."""
        mavutil = open_mavutil()
        kwargs: dict[str, Any] = {"source_system": GCS_SYSTEM_ID,
                                  "source_component": GCS_COMPONENT_ID, "dialect": "ardupilotmega"}
        if self.baud is not None:
            kwargs["baud"] = self.baud
        try:
            self._conn = mavutil.mavlink_connection(self.device, **kwargs)
        except Exception as exc:  # OSError, serial.SerialException, socket errors
            raise LinkError(f"cannot open connection {self.url!r}: {exc}") from exc
        self._conn.mav.WIRE_PROTOCOL_VERSION = "2.0"

    def close(self) -> None:
        """Close the connection (idempotent)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close`."""
        return self._conn is not None

    @property
    def mav(self) -> Any:
        """The connection's MAVLink encoder (after :meth:`open`)."""
        if self._conn is None:
            raise LinkError("the link is not open")
        return self._conn.mav

    def _count(self, name: str) -> None:
        self.sent[name] = self.sent.get(name, 0) + 1

    # -- receiving -----------------------------------------------------------------------
    def poll(self) -> int:
        """Read every message waiting (no blocking); return how many were read."""
        n = 0
        while True:
            msg = self._conn.recv_match(blocking=False) if self._conn is not None else None
            if msg is None:
                return n
            n += 1
            self._take(msg)

    def _take(self, msg: Any) -> None:
        kind = msg.get_type()
        now = self.clock()
        v = self.vehicle
        if kind == "HEARTBEAT":
            if msg.type == MAV_TYPE_GCS:
                return  # another ground station
            v.heartbeat_at_s = now
            v.system_id, v.component_id = msg.get_srcSystem(), msg.get_srcComponent()
            v.armed = bool(msg.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)
            v.custom_mode = int(msg.custom_mode)
        elif kind == "ATTITUDE":
            v.attitude = (float(msg.roll), float(msg.pitch), float(msg.yaw))
            v.pose_at_s, v.time_boot_s = now, msg.time_boot_ms / 1000.0
        elif kind == "LOCAL_POSITION_NED":
            v.position_ned_m = (float(msg.x), float(msg.y), float(msg.z))
            v.pose_at_s, v.time_boot_s = now, msg.time_boot_ms / 1000.0
        elif kind == "COMMAND_ACK":
            self._acks[int(msg.command)] = int(msg.result)

    # -- sending -------------------------------------------------------------------------
    def send_heartbeat(self) -> None:
        """The ground station's heartbeat (ArduSub's GCS failsafe watches for it)."""
        self.mav.heartbeat_send(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE)
        self._count("HEARTBEAT")

    def send_manual_control(self, mc: ManualControl) -> None:
        """One MANUAL_CONTROL to the vehicle."""
        self.mav.manual_control_send(self.vehicle.system_id, mc.x, mc.y, mc.z, mc.r, 0,
                                     enabled_extensions=mc.enabled_extensions, s=mc.s)
        self._count("MANUAL_CONTROL")

    def send_rc_override(self, channels: list[int]) -> None:
        """One RC_CHANNELS_OVERRIDE (channels 1-8 [us]; 0 leaves a channel alone)."""
        self.mav.rc_channels_override_send(self.vehicle.system_id, self.vehicle.component_id,
                                           *channels[:8])
        self._count("RC_CHANNELS_OVERRIDE")

    # -- session -------------------------------------------------------------------------
    def wait_vehicle(self, timeout_s: float) -> None:
        """Send heartbeats at 1 Hz until the vehicle's heartbeat arrives; LinkError on timeout."""
        start = self.clock()
        next_beat = start
        while self.vehicle.heartbeat_at_s == -math.inf:
            now = self.clock()
            if now >= next_beat:
                self.send_heartbeat()
                next_beat += 1.0
            if now - start > timeout_s:
                raise LinkError(
                    f"no vehicle heartbeat on {self.url!r} within {timeout_s:g} s: is the vehicle "
                    "on, and is it sending to this address and port?"
                )
            self.poll()
            self.sleep(0.01)

    def command(self, command: int, params: tuple[float, ...], what: str,
                timeout_s: float = 3.0) -> None:
        """Send COMMAND_LONG and wait for its COMMAND_ACK; LinkError unless accepted."""
        p = (*params, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)[:7]
        self._acks.pop(command, None)
        start = self.clock()
        next_try = start
        while command not in self._acks:
            now = self.clock()
            if now - start > timeout_s:
                raise LinkError(f"the vehicle did not acknowledge {what} within {timeout_s:g} s")
            if now >= next_try:  # resend once a second, as ground stations do
                self.mav.command_long_send(self.vehicle.system_id, self.vehicle.component_id,
                                           command, 0, *p)
                self._count("COMMAND_LONG")
                next_try += 1.0
            self.poll()
            self.sleep(0.01)
        result = self._acks.pop(command)
        if result != MAV_RESULT_ACCEPTED:
            raise LinkError(f"the vehicle refused {what} (MAV_RESULT {result})")

    def set_mode(self, name: str) -> None:
        """Set an ArduSub flight mode by name."""
        if name not in ARDUSUB_MODES:
            raise InputError(f"unknown ArduSub mode {name!r}; known: {', '.join(ARDUSUB_MODES)}")
        self.command(MAV_CMD_DO_SET_MODE,
                     (float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(ARDUSUB_MODES[name])),
                     f"mode {name.upper()}")

    def arm(self, armed: bool) -> None:
        """Arm (True) or disarm (False) the motors."""
        self.command(MAV_CMD_COMPONENT_ARM_DISARM, (1.0 if armed else 0.0,),
                     "arming" if armed else "disarming")
        self.vehicle.armed = armed
