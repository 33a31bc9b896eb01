"""``adroc sim-vehicle``: a simulated ArduSub vehicle on a MAVLink connection, as SITL is."""

from __future__ import annotations

import argparse
import json
import logging
import signal
from types import FrameType
from typing import Any, get_args

from adroc.bridges.mavlink_link import GCS_FAILSAFE_ACTIONS
from adroc.sim.vehicle.actuation import ActuationModel


def register(sub: Any) -> None:
    """Add the ``sim-vehicle`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "sim-vehicle",
        help="a simulated ArduSub vehicle that speaks MAVLink (for adroc mavlink)",
        description=(
            "Run the simulator's vehicle as ArduSub SITL would: heartbeats as a submarine, "
            "COMMAND_ACK for mode and arming, MANUAL_CONTROL and RC_CHANNELS_OVERRIDE as "
            "pilot input, ATTITUDE and LOCAL_POSITION_NED streamed, the pilot-input timeout "
            "applied. SITL sends to the ground station: use e.g. "
            "--connection udpout:127.0.0.1:14550 with adroc mavlink --connection "
            "udpin:0.0.0.0:14550."
        ),
    )
    p.add_argument("--connection", required=True, help="udpout:HOST:PORT, udpin:, tcp:, serial")
    p.add_argument("--vehicle", default="loco", help="vehicle profile (loco, bluerov2, path)")
    p.add_argument("--actuation", choices=get_args(ActuationModel), default="ideal",
                   help="pilot input to thrust: the simulator's linear map, or ArduSub's chain")
    p.add_argument("--speed", type=float, default=1.0, help="run N times faster than real time")
    p.add_argument("--stream-rate", type=float, default=20.0,
                   help="ATTITUDE and LOCAL_POSITION_NED rate [Hz], 10..50")
    p.add_argument("--pilot-timeout", type=float, default=3.0,
                   help="pilot input older than this becomes neutral [s] (FS_PILOT_TIMEOUT)")
    p.add_argument("--gcs-failsafe", choices=GCS_FAILSAFE_ACTIONS, default="warn",
                   help="action on ground-station heartbeat loss (FS_GCS_ENABLE)")
    p.add_argument("--rc-reversed", type=int, nargs="*", default=[], metavar="CH",
                   help="RC channels read reversed (RCn_REVERSED), e.g. 5 for LoCO's pilot")
    p.add_argument("--duration", type=float, default=None, help="stop after this long [s]")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the simulated vehicle until the duration, SIGINT or SIGTERM."""
    from adroc.bridges.sim_vehicle import SimVehicle, SimVehicleOptions

    logging.basicConfig(level=logging.WARNING, format="adroc sim-vehicle: %(message)s")
    options = SimVehicleOptions(
        vehicle=args.vehicle, actuation=args.actuation, speed=args.speed,
        stream_rate_hz=args.stream_rate, pilot_timeout_s=args.pilot_timeout,
        gcs_failsafe=args.gcs_failsafe, rc_reversed=frozenset(args.rc_reversed),
        duration_s=args.duration,
    )
    sim = SimVehicle(args.connection, options)

    def stop(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, stop)
    try:
        sim.open()
        sim.run()
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, old)
        sim.close()
    summary = {"time_s": round(sim.time_s, 3), "armed": sim.armed, **sim.counts,
               "final_pose_ned": [round(x, 4) for x in sim.vehicle.eta.tolist()]}
    print(json.dumps(summary) if args.json else summary, flush=True)
    return 0
