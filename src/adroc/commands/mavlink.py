"""``adroc mavlink``: fly an ArduSub vehicle (BlueROV2, LoCO) with ADROC over MAVLink."""

from __future__ import annotations

import argparse
import json
import logging
from typing import Any, get_args

from adroc._cliargs import backend_name
from adroc.config.vehicle_link import (
    ChannelMapName,
    FlightMode,
    PilotOutput,
    PitchAxis,
    VehicleLinkConfig,
)
from adroc.sim.scenario import Scenario

_LINK_FLAGS = (("connection", "connection"), ("mode", "mode"), ("rate", "rate_hz"),
               ("output", "output"), ("channel_map", "channel_map"),
               ("pitch_axis", "pitch_axis"))


def register(sub: Any) -> None:
    """Add the ``mavlink`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "mavlink",
        help="fly an ArduSub vehicle with ADROC over MAVLink (real video or a simulated camera)",
        description=(
            "Connect to an ArduSub autopilot, set the flight mode, arm with --arm, and stream "
            "ADROC's commands as MANUAL_CONTROL or RC overrides, with failsafes (neutral on "
            "exit, on stale commands or perception, and while the vehicle's heartbeat is lost; "
            "silence if ADROC's loop stalls). Input: --video (the real perception pipeline) or "
            "--perception sim (a camera simulated from the pose the vehicle reports). Flags "
            "override the configuration's [vehicle_link] section."
        ),
    )
    p.add_argument("--connection", help="udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or "
                   "a serial device /dev/ttyACM0[,BAUD] (default: vehicle_link.connection)")
    link = VehicleLinkConfig()  # what the flags default to (unless a configuration says)
    p.add_argument("--mode", choices=get_args(FlightMode),
                   help=f"ArduSub flight mode (default vehicle_link.mode, {link.mode})")
    p.add_argument("--arm", action="store_true", help="arm at start, disarm before exiting")
    p.add_argument("--rate", type=float, help="command rate [Hz], at least 10 (default "
                   f"vehicle_link.rate_hz, {link.rate_hz:g})")
    p.add_argument("--output", choices=get_args(PilotOutput),
                   help=f"pilot input message (default vehicle_link.output, {link.output})")
    p.add_argument("--channel-map", choices=get_args(ChannelMapName),
                   help="RC channels for --output rc-override (default "
                   f"vehicle_link.channel_map, {link.channel_map})")
    p.add_argument("--pitch-axis", choices=get_args(PitchAxis),
                   help="vehicle axis ADROC's pitch drives (default vehicle_link.pitch_axis, "
                   f"{link.pitch_axis})")
    src = p.add_argument_group("input (one of)")
    src.add_argument("--video", metavar="FILE|DIR|INDEX",
                     help="video file, image folder or camera index through real perception")
    src.add_argument("--perception", choices=["sim"],
                     help="'sim': a camera simulated from the vehicle's reported pose")
    for flag, kind in (("--detector", "detector"), ("--pose", "pose")):
        p.add_argument(flag, type=backend_name(kind), default=None, metavar="NAME",
                       help="as in adroc video")
    for flag in ("--cfg", "--weights", "--names", "--model", "--detector-model", "--pose-model"):
        p.add_argument(flag, default=None, help="as in adroc video")
    p.add_argument("--fps", type=float, default=None, help="frame rate of an image folder")
    sim = p.add_argument_group("--perception sim scenario (as adroc simulate)")
    s = Scenario()
    sim.add_argument("--distance", type=float, default=s.distance_m, help="initial distance [m]")
    sim.add_argument("--angle", type=float, default=s.angle_deg,
                     help="initial heading offset [deg]")
    sim.add_argument("--pool", default=s.pool, help="water profile (clear, cloudy, or a path)")
    sim.add_argument("--shoulder-width", type=float, default=s.shoulder_width_m,
                     help="diver shoulders [m]")
    sim.add_argument("--vehicle", default=s.vehicle, help="vehicle profile (its camera mount)")
    sim.add_argument("--seed", type=int, default=0, help="random seed")
    p.add_argument("--speed", type=float, default=1.0,
                   help="the vehicle's clock runs this many times real time (a simulated "
                   "vehicle's --speed); every rate and timeout is in its time")
    p.add_argument("--duration", type=float, default=None, help="stop after this long [s]")
    p.add_argument("--preset", default=None, help="ADROC preset (default paper)")
    p.add_argument("--config", default=None, help="configuration file (TOML/YAML)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run, class_filter=None, confidence=None, detector_rate_hz=None,
                   pose_rate_hz=None, crop_to_box=False, threads=None)


def _config(args: argparse.Namespace) -> Any:
    from adroc.config import resolve_config

    config = resolve_config(args.preset, args.config)
    changes = {f"vehicle_link.{key}": getattr(args, flag) for flag, key in _LINK_FLAGS
               if getattr(args, flag) is not None}
    return config.replace(**changes) if changes else config


DEGRADED_THROUGH_ARDUSUB = (
    "controller.degraded is on: its model of a healthy vehicle assumes the linear thrust map, "
    "and behind ArduSub's STABILIZE chain it takes a healthy vehicle's thruster as failed in "
    "some simulated trials (README, 'A failed rear thruster'); consider "
    "[controller.degraded] enabled = false")


def link_warnings(config: Any) -> list[str]:
    """What a pilot should be told before flying ``config`` through ArduSub."""
    return [DEGRADED_THROUGH_ARDUSUB] if config.controller.degraded.enabled else []


def _video_producer(args: argparse.Namespace, config: Any) -> tuple[Any, list[Any]]:
    from adroc.bridges.mavlink_inputs import VideoProducer
    from adroc.commands.video import _choose
    from adroc.perception.registry import make_detector, make_pose_estimator
    from adroc.perception.sources import open_source
    from adroc.replay.pipeline import Pipeline

    det_cfg, pose_cfg = _choose(args, config.perception)
    source = open_source(args.video, fps=args.fps)
    closers: list[Any] = [source.close]
    detector = make_detector(det_cfg) if det_cfg is not None else None
    pose = make_pose_estimator(pose_cfg) if pose_cfg is not None else None
    for backend in (detector, pose):
        if backend is not None:
            backend.setup()
            closers.append(backend.shutdown)
    pipeline = Pipeline(config, detector, pose,
                        detector_rate_hz=det_cfg.rate_hz if det_cfg else 15.0,
                        pose_rate_hz=pose_cfg.rate_hz if pose_cfg else 10.0, replay=True)
    closers.append(pipeline.close)
    live = args.video.isdigit()
    return VideoProducer(pipeline, source, live=live), closers


def run(args: argparse.Namespace) -> int:
    """Build the input, connect, fly; print the summary."""
    from adroc.bridges.mavlink import ScaledClock, run_link
    from adroc.errors import InputError

    if (args.video is None) == (args.perception is None):
        raise InputError("give exactly one input: --video FILE|DIR|INDEX or --perception sim")
    if not args.speed > 0:
        raise InputError(f"--speed must be > 0, got {args.speed!r}")
    if args.duration is not None and not args.duration > 0:
        raise InputError(f"--duration must be > 0, got {args.duration!r}")
    logging.basicConfig(level=logging.WARNING, format="adroc mavlink: %(message)s")
    config = _config(args)
    for warning in link_warnings(config):
        logging.getLogger("adroc.mavlink").warning("%s", warning)
    closers: list[Any] = []
    if args.perception == "sim":
        from adroc.bridges.mavlink_inputs import SimProducer
        from adroc.sim.scenario import Scenario

        scenario = Scenario(distance_m=args.distance, angle_deg=args.angle, pool=args.pool,
                            shoulder_width_m=args.shoulder_width, vehicle=args.vehicle)
        producer: Any = SimProducer(config, scenario, seed=args.seed)
    else:
        producer, closers = _video_producer(args, config)
    try:
        code, summary = run_link(config, producer, arm=args.arm,
                                 clock=ScaledClock(args.speed), duration_s=args.duration)
    finally:
        for close in reversed(closers):
            close()
    if args.json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return code
