"""``adroc simulate``: one closed-loop run in the simulator, with logs and pictures."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any, get_args

from adroc._cli_help import DefaultsHelpFormatter
from adroc._cliargs import int_in_range, out_path
from adroc._paths import prepare_out_dir
from adroc.config import DEFAULT_PRESET
from adroc.sim.scenario import DIVER_MOTIONS, Scenario
from adroc.sim.vehicle.actuation import ActuationModel

_ONLY_IF_SET = ("others", "after_conclude_s")
"""Scenario fields summary.json names only when set: a run without them reads as before."""


def register(sub: Any) -> None:
    """Add the ``simulate`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "simulate",
        help="run ADROC once in the simulator and write logs, figures and an animation",
        description=(
            "Simulate one approach: the vehicle starts --distance metres from a hovering "
            "diver, turned --angle degrees away from them. Writes summary.json, log.csv, "
            "timeline.png, trajectory.png and camera_view.gif to --out. 'Distance' in the "
            "outputs is the true distance from the camera to the midpoint of the diver's "
            "shoulders; --distance is the start separation of the vehicle's and the diver's "
            "centres, so the camera starts up to 0.29 m (LoCO's camera offset) nearer."
        ),
        formatter_class=DefaultsHelpFormatter,
    )
    s = Scenario()  # the defaults are the scenario's own
    p.add_argument("--distance", type=float, default=s.distance_m,
                   help="start separation [m], vehicle centre to diver centre (the protocol's "
                        "3/6/9 m)")
    p.add_argument("--angle", type=float, default=s.angle_deg,
                   help="initial heading offset [deg]")
    p.add_argument("--pool", default=s.pool, help="water profile (clear, cloudy, or a path)")
    p.add_argument("--shoulder-width", type=float, default=s.shoulder_width_m,
                   help="diver shoulders [m]")
    p.add_argument("--scuba", action="store_true", help="diver in scuba gear")
    p.add_argument("--motion", default=s.diver_motion, choices=DIVER_MOTIONS,
                   help="diver motion")
    p.add_argument("--push", type=float, default=s.push_deg,
                   help="yaw push during APPROACH [deg, positive to port]")
    p.add_argument("--current", type=float, nargs=3, default=s.current_ned_m_s,
                   metavar=("N", "E", "D"), help="ocean current, NED [m/s]")
    p.add_argument("--fail-thruster", type=int, default=None, metavar="INDEX",
                   help="a thruster that fails at --fail-time")
    p.add_argument("--fail-time", type=float, default=s.thruster_failure_time_s,
                   help="failure time [s]")
    p.add_argument("--vehicle", default=s.vehicle, help="vehicle profile (loco, bluerov2, path)")
    p.add_argument("--actuation", choices=get_args(ActuationModel), default=None,
                   help="command to thrust: the linear map, or ArduSub's chain (default: the "
                   "profile's actuation.model, ideal)")
    p.add_argument("--time-limit", type=float, default=s.time_limit_s, help="time limit [s]")
    p.add_argument("--after-conclude", type=float, default=s.after_conclude_s, metavar="S",
                   help="run on this long after CONCLUDE [s] (at most 10), to see where the "
                        "vehicle comes to rest; the trial rule still reads CONCLUDE")
    p.add_argument("--preset", default=DEFAULT_PRESET, help="ADROC preset")
    p.add_argument("--config", type=Path, default=None, help="ADROC configuration file")
    p.add_argument("--seed", type=int_in_range(0, 2**63 - 1), default=0, help="random seed")
    p.add_argument("--out", type=out_path, required=True, help="output folder")
    p.add_argument("--no-animation", action="store_true", help="skip camera_view.gif")
    p.add_argument("--no-figures", action="store_true", help="skip all figures")
    # ROS 2 / MCAP / Foxglove (issue 13)
    p.add_argument("--mcap", type=Path, default=None, metavar="RUN.mcap",
                   help="also write the run as an MCAP log of ROS 2 messages (replay extra)")
    p.add_argument("--foxglove", action="store_true",
                   help="then stream the run to Foxglove over a WebSocket on 127.0.0.1 "
                   "(foxglove extra; layout in docs/foxglove/)")
    p.add_argument("--foxglove-port", type=int, default=8765, help="WebSocket port (0: any free)")
    p.add_argument("--foxglove-speed", type=float, default=1.0,
                   help="stream at this many times real time")
    p.add_argument("--foxglove-wait", type=float, default=60.0,
                   help="wait this long [s] for a client to subscribe before streaming")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run one simulation and write its outputs."""
    from adroc.config import resolve_config
    from adroc.errors import OutputError
    from adroc.experiments.manifest import write_atomic
    from adroc.experiments.rules import DEFAULT_TOLERANCE_M
    from adroc.experiments.summary import rounded_for_json
    from adroc.sim.closed_loop import run_adroc
    from adroc.sim.diver.body import KEYPOINT_NAMES
    from adroc.sim.kernels import prepare_kernels
    from adroc.sim.scenario import Scenario

    config = resolve_config(args.preset, args.config)
    scenario = Scenario(
        distance_m=args.distance, angle_deg=args.angle, pool=args.pool,
        shoulder_width_m=args.shoulder_width, scuba=args.scuba, diver_motion=args.motion,
        push_deg=args.push, current_ned_m_s=tuple(args.current), vehicle=args.vehicle,
        thruster_failure=args.fail_thruster, thruster_failure_time_s=args.fail_time,
        actuation=args.actuation,
        time_limit_s=args.time_limit, after_conclude_s=args.after_conclude,
    )
    out: Path = prepare_out_dir(args.out)  # before the work, so a bad --out costs nothing
    animate = not (args.no_animation or args.no_figures)
    recording = None
    if args.foxglove:  # fail before simulating, not after
        from adroc.replay.foxglove_view import require_sdk

        require_sdk()
    if args.mcap is not None:
        from adroc.replay.sim_mcap import SimRecording

        recording = SimRecording(args.mcap, config)
    prepare_kernels(progress=True)  # announced on a cold cache, so a first run is not silent
    result = run_adroc(scenario, config, seed=args.seed, log=True,
                       view_every_s=0.1 if animate or recording or args.foxglove else None,
                       core=recording.core if recording else None)
    if recording is not None:
        recording.finish(result.log, result.image_size_px)
    outcome = result.outcome  # the trial rule, as the experiments apply it
    summary = {
        "success": outcome.success,
        "failure": outcome.failure,
        "time_s": outcome.time_s,
        "start_distance_m": result.start_distance_m,
        "final_distance_m": result.final_distance_m,
        "distance_at_conclude_m": result.distance_at_conclude_m,
        "ideal_distance_m": result.ideal_distance_m,
        "tolerance_m": DEFAULT_TOLERANCE_M,
        "final_state": result.final_state.value,
        "end_reason": result.end_reason,
        "search_entries": result.search_entries,
        "min_distance_m": result.min_distance_m,
        "transitions": [
            {"time_s": t.time_s, "from": t.from_state.value, "to": t.to_state.value,
             "reason": t.reason} for t in result.transitions
        ],
        "thruster_fault_events": [{"time_s": t, "event": what}
                                  for t, what in result.thruster_fault_events],
        "rejected_inputs": result.rejections,
        "filter_rejections": result.filter_rejections,
        "seed": args.seed,
        "preset": config.name,
        "scenario": {k: getattr(scenario, k) for k in scenario.__dataclass_fields__
                     if k not in _ONLY_IF_SET or getattr(scenario, k)},
    }
    if result.after_conclude is not None:
        summary["after_conclude"] = dataclasses.asdict(result.after_conclude)
    write_atomic(out / "summary.json", json.dumps(rounded_for_json(summary), indent=2) + "\n")
    assert result.log is not None
    try:
        result.log.write_csv(out / "log.csv")
    except OSError as exc:  # a full disk, say: name the file
        raise OutputError(f"cannot write {str(out / 'log.csv')!r}: {exc.strerror or exc}"
                          ) from exc
    if not args.no_figures:
        from adroc.viz.sim_plots import camera_animation, timeline_figure, trajectory_figure

        title = (f"{args.distance:g} m, {args.angle:g}°, {args.pool}, "
                 f"{100 * args.shoulder_width:.0f} cm, preset {config.name}, seed {args.seed}")
        width, height = result.image_size_px
        timeline_figure(result.log, out / "timeline.png", width_px=width, height_px=height,
                        title=title, ideal_distance_m=result.ideal_distance_m)
        trajectory_figure(result.log, out / "trajectory.png",
                          ideal_distance_m=result.ideal_distance_m, title=title)
        if animate:
            camera_animation(result.log.view, out / "camera_view.gif", width_px=width,
                             height_px=height, keypoint_names=KEYPOINT_NAMES, fps=10.0)
    verdict = "success" if outcome.success else f"failure ({outcome.failure})"
    print(f"{verdict}: {result.final_state.value} at {outcome.time_s:.1f} s, "
          f"camera-to-shoulders distance {result.start_distance_m:.2f} m at the start, "
          f"{result.final_distance_m:.2f} m at "
          f"{'CONCLUDE' if result.end_reason == 'concluded' else 'the end'} "
          f"(ideal {result.ideal_distance_m:.2f} m), "
          f"{result.search_entries} SEARCH entries after the first APPROACH")
    after = result.after_conclude
    if after is not None:
        print(f"{after.duration_s:.1f} s after CONCLUDE: {after.final_distance_m:.2f} m from the "
              f"diver at {after.final_speed_m_s:.2f} m/s (closest {after.min_distance_m:.2f} m)")
    print(f"outputs in {out}")
    if args.foxglove:
        from adroc.replay.foxglove_view import serve_run

        serve_run(result.log, result.image_size_px, port=args.foxglove_port,
                  speed=args.foxglove_speed, wait_s=args.foxglove_wait)
    return 0
