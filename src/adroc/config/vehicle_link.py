"""The ``vehicle_link`` section of the configuration tree: flying an ArduSub vehicle over MAVLink.

Part of :class:`adroc.config.AdrocConfig` (a ``[vehicle_link]`` table in a
configuration file); :mod:`adroc.bridges.mavlink` reads it.  It lives in
:mod:`adroc.config`, at the bottom of the house, so the tree needs nothing
from the bridges room.  ArduSub's conventions are in ``docs/sources.md#vehicle-link``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from adroc._validate import check_fields, check_in_range, check_positive
from adroc.errors import ConfigError

FlightMode = Literal["stabilize", "manual", "acro", "alt_hold", "poshold"]
PilotOutput = Literal["manual-control", "rc-override"]
ChannelMapName = Literal["ardusub", "loco"]
PitchAxis = Literal["pitch", "heave"]

MIN_RATE_HZ = 10.0
"""The lowest streaming rate accepted [Hz]: LoCO's pilot streamed at 10 Hz."""


@dataclass(frozen=True)
class VehicleLinkConfig:
    """How ``adroc mavlink`` talks to the autopilot and turns a Command into pilot input."""

    connection: str = "udpin:0.0.0.0:14550"
    """MAVLink connection URL: ``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``tcp:HOST:PORT``
    or a serial device ``/dev/ttyACM0[,BAUD]`` (default: listen where ArduSub's companion
    sends, the ground station port 14550)."""
    mode: FlightMode = "stabilize"
    """Flight mode set at start (LoCO's pilot used STABILIZE)."""
    rate_hz: float = 10.0
    """How often the pilot input is sent [Hz], at least 10."""
    output: PilotOutput = "manual-control"
    """'manual-control': MANUAL_CONTROL (x, y, r in +-1000, z 0..1000 with 500 neutral);
    'rc-override': RC_CHANNELS_OVERRIDE through ``channel_map``."""
    channel_map: ChannelMapName = "ardusub"
    """'ardusub': ArduSub's default RCMAP (RC1 pitch, RC2 roll, RC3 throttle, RC4 yaw,
    RC5 forward, RC6 lateral); 'loco': LoCO's pilot (RC3 <- pitch command, RC4 <- yaw,
    RC5 <- -surge; needs ``pitch_axis = 'heave'``)."""
    pitch_axis: PitchAxis = "heave"
    """Which vehicle axis ADROC's pitch command drives: 'heave' (the throttle stick: LoCO's
    front vertical thruster, a BlueROV2's vertical pair) or 'pitch' (the pitch stick)."""
    pwm_per_unit_us: float = 400.0
    """RC override: microseconds from 1500 per unit command (LoCO's pilot: 400)."""
    connect_timeout_s: float = 10.0
    """How long to wait for the vehicle's first heartbeat [s]."""
    heartbeat_timeout_s: float = 2.0
    """Vehicle heartbeat older than this: neutral and 'link lost' until it returns [s]."""
    command_timeout_s: float = 0.5
    """ADROC's command older than this is stale: send neutral [s]."""
    perception_timeout_s: float = 1.0
    """No perception frame for this long: send neutral [s]."""
    stall_timeout_s: float = 2.0
    """ADROC's loop silent for this long: stop streaming, so ArduSub's own pilot-input
    failsafe engages [s]."""

    def __post_init__(self) -> None:
        check_fields(self, "vehicle_link")  # types and Literal choices
        if not isinstance(self.connection, str) or not self.connection.strip():
            raise ConfigError(
                f"vehicle_link.connection must be a connection URL, got {self.connection!r}"
            )
        if check_positive(self.rate_hz, "vehicle_link.rate_hz") < MIN_RATE_HZ:
            raise ConfigError(f"vehicle_link.rate_hz must be >= {MIN_RATE_HZ:g}, got "
                              f"{self.rate_hz!r}")
        check_in_range(self.pwm_per_unit_us, "vehicle_link.pwm_per_unit_us", 0.0, 400.0,
                       low_open=True)
        for key in ("connect_timeout_s", "heartbeat_timeout_s", "command_timeout_s",
                    "perception_timeout_s", "stall_timeout_s"):
            check_positive(getattr(self, key), f"vehicle_link.{key}")
        if self.stall_timeout_s < self.command_timeout_s:
            raise ConfigError(
                f"vehicle_link.stall_timeout_s ({self.stall_timeout_s!r}) must be >= "
                f"vehicle_link.command_timeout_s ({self.command_timeout_s!r}): a stale command "
                "is answered with neutral before streaming stops"
            )
        if (self.output == "rc-override" and self.channel_map == "loco"
                and self.pitch_axis != "heave"):
            raise ConfigError(
                "vehicle_link.channel_map 'loco' has no pitch channel (LoCO's pilot put the "
                "pitch command on RC3, the throttle): set vehicle_link.pitch_axis = 'heave'"
            )
