"""``adroc ros2``: run ADROC as the ROS 2 node ``adroc`` (see README.md, "ROS 2").

The node subscribes to ``image`` and publishes ``cmd_vel``; it starts idle and
is started with the ``~/start`` service.  ROS arguments go after ``--ros-args``
as usual (``-p use_sim_time:=true``, ``--params-file params.yaml``, remappings).
With ``--mavlink URL`` the node's command is also flown on an ArduSub vehicle
(:mod:`adroc.bridges.ros2.vehicle`).
"""

from __future__ import annotations

import argparse
from typing import Any, get_args

from adroc.config.vehicle_link import FlightMode, PilotOutput, VehicleLinkConfig


def register(sub: Any) -> None:
    """Add the ``ros2`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "ros2",
        help="run ADROC as a ROS 2 node (image in, cmd_vel out)",
        description=(
            "Run the ROS 2 node 'adroc': it subscribes to 'image', runs the perception "
            "backends of the configuration at their rates, and publishes cmd_vel "
            "(geometry_msgs/Twist, REP 103), ~/state, ~/drp, ~/debug_image and /diagnostics. "
            "It starts idle: call ~/start (std_srvs/Trigger).  Every configuration key is a "
            "ROS parameter.  With --mavlink URL the command is flown on an ArduSub vehicle, with "
            "the failsafes of adroc mavlink.  Needs the ros2 extra."
        ),
    )
    p.add_argument("--preset", default=None, help="ADROC preset (default: paper)")
    p.add_argument("--config", default=None, help="configuration file (TOML/YAML)")
    p.add_argument("--compressed", action="store_true",
                   help="subscribe to sensor_msgs/CompressedImage instead of Image")
    p.add_argument("--record", default=None, metavar="RUN.mcap",
                   help="record perception frames, DRPs, states, transitions and commands "
                   "(ROS 2 messages in MCAP; needs the replay extra)")
    p.add_argument("--record-images-hz", type=float, default=0.0,
                   help="with --record, also store camera images at this rate [Hz] (0: none)")
    # -- the vehicle link (issue 13, "Bridge to the vehicle") --
    link = p.add_argument_group("vehicle link (flags override the configuration's [vehicle_link])")
    link.add_argument("--mavlink", default=None, metavar="URL",
                      help="fly cmd_vel's command on an ArduSub vehicle over MAVLink, with the "
                      "failsafes of adroc mavlink: udpin:HOST:PORT, udpout:HOST:PORT, "
                      "tcp:HOST:PORT or /dev/ttyACM0[,BAUD] (needs the robot extra)")
    defaults = VehicleLinkConfig()  # what the flags default to (unless a configuration says)
    link.add_argument("--mode", choices=get_args(FlightMode),
                      help="with --mavlink: ArduSub flight mode (default vehicle_link.mode, "
                      f"{defaults.mode})")
    link.add_argument("--arm", action="store_true",
                      help="with --mavlink: arm at start, disarm before exiting")
    link.add_argument("--output", choices=get_args(PilotOutput),
                      help="with --mavlink: pilot input message (default vehicle_link.output, "
                      f"{defaults.output})")
    link.add_argument("--rate", type=float, default=None,
                      help="with --mavlink: pilot input rate [Hz], at least 10 (default "
                      f"vehicle_link.rate_hz, {defaults.rate_hz:g})")
    p.add_argument("--print-params", action="store_true",
                   help="print the configuration as a ROS 2 params YAML and exit (no ROS needed)")
    p.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=[],
                   help="ROS arguments, e.g. --ros-args -p use_sim_time:=true")
    p.set_defaults(func=run)


def _backends(config: Any) -> Any:
    from adroc.bridges.ros2.node import Backends
    from adroc.errors import ConfigError
    from adroc.perception.registry import make_detector, make_pose_estimator

    det_cfg, pose_cfg = config.perception.detector, config.perception.pose
    if det_cfg is not None and det_cfg.class_filter != config.drp.diver_label:
        import sys

        print(f"adroc ros2: warning: perception.detector.class_filter "
              f"{det_cfg.class_filter!r} differs from drp.diver_label "
              f"{config.drp.diver_label!r}: the DRP estimator may ignore the detector's boxes "
              "(adroc video aligns them; here set both)", file=sys.stderr)
    if det_cfg is None and pose_cfg is None:
        raise ConfigError("perception.detector and perception.pose are both none: "
                          "nothing to run on the images")
    detector = make_detector(det_cfg) if det_cfg is not None else None
    pose = make_pose_estimator(pose_cfg) if pose_cfg is not None else None
    for backend in (detector, pose):
        if backend is not None:
            backend.setup()
    return Backends(detector, pose, det_cfg.rate_hz if det_cfg else 15.0,
                    pose_cfg.rate_hz if pose_cfg else 10.0)


def _link_changes(args: argparse.Namespace) -> dict[str, Any]:
    """The ``vehicle_link.*`` changes of ``--mavlink`` and its flags ({} without --mavlink)."""
    from adroc.errors import InputError

    flags = {"mode": args.mode, "output": args.output, "rate_hz": args.rate}
    if args.mavlink is None:
        given = [f"--{k.split('_')[0]}" for k, v in flags.items() if v is not None]
        if args.arm or given:
            raise InputError(f"{', '.join(given + (['--arm'] if args.arm else []))} "
                             "needs --mavlink URL")
        return {}
    from adroc.bridges.mavlink_link import open_mavutil, parse_connection

    parse_connection(args.mavlink)  # a bad URL fails here, before any ROS start-up
    open_mavutil()  # pymavlink only with --mavlink: a missing robot extra fails here too
    changes = {f"vehicle_link.{k}": v for k, v in flags.items() if v is not None}
    changes["vehicle_link.connection"] = args.mavlink
    return changes


def run(args: argparse.Namespace) -> int:
    """Spin the node until interrupted (--mavlink: and fly its command, bridges.ros2.vehicle)."""
    from adroc._optional import require
    from adroc.config import resolve_config
    from adroc.core.adroc import Adroc

    config = resolve_config(args.preset, args.config)
    if args.print_params:
        from adroc.bridges.ros2.params import params_yaml

        print(params_yaml(config), end="")
        return 0
    link = _link_changes(args)
    if link:  # the flags must make a valid section before anything starts
        config.replace(**link)
    rclpy = require("rclpy", "ros2", "ROS 2 (rclpy)")
    from adroc.bridges.ros2.node import AdrocNode

    recorder = None
    if args.record:
        from adroc.bridges.ros2.record import NodeRecorder

        recorder = NodeRecorder(args.record, images_hz=args.record_images_hz)
    init: dict[str, Any] = {}
    if link:  # the link loop takes SIGINT and SIGTERM, to send neutral before exit
        from rclpy.signals import SignalHandlerOptions

        init["signal_handler_options"] = SignalHandlerOptions.NO
    rclpy.init(args=["adroc", "--ros-args", *args.ros_args] if args.ros_args else ["adroc"],
               **init)
    node = None
    code = 0
    try:
        node = AdrocNode(config, _backends, compressed=args.compressed,
                         frame_hook=recorder.on_frame if recorder else None,
                         core_factory=recorder.make_core if recorder else Adroc)
        node.get_logger().info("ready: idle until ~/start")
        if link:
            code = _fly(rclpy, node, link, arm=args.arm)
        else:
            rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    except rclpy.executors.ExternalShutdownException:
        pass
    finally:
        if node is not None:
            node.close()
            _shutdown_backends(node)
            node.destroy_node()
        if recorder is not None:
            recorder.close()
        if rclpy.ok():
            rclpy.shutdown()
    return code


def _fly(rclpy: Any, node: Any, link: dict[str, Any], *, arm: bool) -> int:
    """Spin ``node`` on a thread and fly its command over MAVLink; print the link's summary."""
    import json
    import logging
    import signal

    from adroc.bridges.ros2.vehicle import fly

    logging.basicConfig(level=logging.WARNING, format="adroc ros2: %(message)s")
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)

    def spin() -> None:
        try:
            executor.spin()
        except rclpy.executors.ExternalShutdownException:
            pass

    code, summary = fly(node, spin, lambda: executor.shutdown(timeout_sec=2.0), link, arm=arm)
    print(f"vehicle link: {json.dumps(summary)}", flush=True)
    # A signal is how a node is ended: exit 0 after the neutral, as without --mavlink.
    return 0 if code in (128 + signal.SIGINT, 128 + signal.SIGTERM) else code


def _shutdown_backends(node: Any) -> None:
    b = node.backends
    for backend in (b.detector, b.pose):
        if backend is not None:
            backend.shutdown()
