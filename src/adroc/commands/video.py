"""``adroc video``: run the perception modules and ADROC on recorded footage.

Writes ``DIR/annotated.mp4`` (the paper's DRP visualisation on every frame) and
``DIR/drp.csv`` (one row per frame), and prints a summary of rates and skipped
frames.  ``--model`` names the ONNX file of whichever one backend is 'onnx';
when both are, use ``--detector-model`` and ``--pose-model``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from adroc._cliargs import backend_name, finite_float, int_in_range, out_path
from adroc._paths import prepare_out_dir
from adroc.config.perception import DetectorConfig, PoseConfig

MAX_FPS = 1000.0
"""Largest --fps accepted: :data:`adroc.perception.sources.MAX_FPS` (not imported here, to keep
``adroc --help`` free of numpy; a test checks that the two agree)."""

def register(sub: Any) -> None:
    """Add the ``video`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "video",
        help="replay ADROC's perception (and with --replay, its decisions) on a video",
        description=(
            "Run a diver detector and a pose estimator on a video file, an image folder or a "
            "camera index, estimate the DRP (paper §IV-B), and write DIR/annotated.mp4 and "
            "DIR/drp.csv.  With no --detector, pose alone is used."
        ),
    )
    p.add_argument("input", help="video file, folder of images, or camera index (e.g. 0)")
    p.add_argument("--out", required=True, type=out_path, help="output directory")
    p.add_argument("--detector", type=backend_name("detector"), default=None, metavar="NAME",
                   help="a registered detector backend, or none (default: the configuration's "
                   "perception.detector, "
                   "none in the presets)")
    p.add_argument("--cfg", help="Darknet .cfg (with --detector darknet)")
    p.add_argument("--weights", help="Darknet .weights (with --detector darknet)")
    p.add_argument("--names", help="class names file, one per line (Darknet .names)")
    p.add_argument("--model", help="ONNX model of the one backend that is 'onnx'")
    p.add_argument("--detector-model", help="ONNX detector model (unambiguous form)")
    p.add_argument("--pose", type=backend_name("pose"), default=None, metavar="NAME",
                   help="a registered pose backend, or none (default: the configuration's "
                   f"perception.pose, {PoseConfig().backend} in the presets)")
    p.add_argument("--pose-model", help="ONNX pose model (unambiguous form)")
    p.add_argument("--class-filter", default=None,
                   help="keep detector classes whose name contains this (default "
                   f"perception.detector.class_filter, {DetectorConfig().class_filter!r}; "
                   "'' keeps all)")
    p.add_argument("--confidence", type=float, default=None, help="detector score threshold")
    p.add_argument("--detector-rate-hz", type=float, default=None,
                   help="default perception.detector.rate_hz "
                   f"({DetectorConfig().rate_hz:g}, paper)")
    p.add_argument("--pose-rate-hz", type=float, default=None,
                   help=f"default perception.pose.rate_hz ({PoseConfig().rate_hz:g}, paper)")
    p.add_argument("--crop-to-box", action="store_true", help="run pose on the detector's box")
    p.add_argument("--threads", type=int, default=None, help="CPU threads per backend")
    p.add_argument("--parallel", action="store_true",
                   help="run detector and pose concurrently when both are due (two cores)")
    p.add_argument("--replay", action="store_true",
                   help="also run the state machine and controller; show their commands")
    p.add_argument("--preset", default=None,
                   help="ADROC preset (paper, released-code, adroc-plus, ...)")
    p.add_argument("--config", default=None,
                   help="configuration file (TOML/YAML); its [perception.detector] and "
                   "[perception.pose] tables choose the backends, flags override single keys")
    p.add_argument("--fps", type=finite_float(0.0, MAX_FPS, low_open=True), default=None,
                   help="frame rate of an image folder (default 30) or override a video's")
    p.add_argument("--max-frames", type=int_in_range(1, 10**9), default=None,
                   help="stop after this many frames")
    p.add_argument("--no-video", action="store_true", help="write drp.csv only")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def _choose(args: argparse.Namespace, base: Any) -> tuple[Any, Any]:
    """The detector and pose configs the flags ask for, over the configuration's ``perception``."""
    from adroc.errors import ConfigError
    from adroc.perception.config import DetectorConfig, PoseConfig

    det = base.detector
    pose = base.pose
    if args.detector == "none":
        det = None
    elif args.detector is not None:
        det = dataclasses.replace(det, backend=args.detector) if det else DetectorConfig(
            backend=args.detector)
    if args.pose == "none":
        pose = None
    elif args.pose is not None:
        pose = dataclasses.replace(pose, backend=args.pose) if pose else PoseConfig(
            backend=args.pose)
    det_onnx = det is not None and det.backend == "onnx"
    pose_onnx = pose is not None and pose.backend == "onnx"
    det_model, pose_model = args.detector_model, args.pose_model
    if args.model:
        if det_onnx and pose_onnx:
            raise ConfigError("--model is ambiguous when both backends are onnx: use "
                              "--detector-model and --pose-model")
        if not (det_onnx or pose_onnx):
            raise ConfigError(f"--model {args.model!r} needs --detector onnx or --pose onnx")
        if det_onnx:
            det_model = det_model or args.model
        else:
            pose_model = pose_model or args.model
    if det is not None:
        changes: dict[str, Any] = {}
        for key, value in (("cfg_path", args.cfg), ("weights_path", args.weights),
                           ("names_path", args.names), ("model_path", det_model),
                           ("class_filter", args.class_filter),
                           ("confidence_threshold", args.confidence),
                           ("rate_hz", args.detector_rate_hz), ("threads", args.threads)):
            if value is not None:
                changes[key] = value
        det = dataclasses.replace(det, **changes)
    elif any(v is not None for v in (args.cfg, args.weights, args.detector_model)):
        raise ConfigError("--cfg/--weights/--detector-model given without --detector")
    if pose is not None:
        changes = {}
        for key, value in (("model_path", pose_model), ("rate_hz", args.pose_rate_hz),
                           ("threads", args.threads)):
            if value is not None:
                changes[key] = value
        if args.crop_to_box:
            changes["crop_to_box"] = True
        pose = dataclasses.replace(pose, **changes)
    elif args.pose_model:
        raise ConfigError("--pose-model given with --pose none")
    if det is None and pose is None:
        raise ConfigError("nothing to run: give a --detector, or leave --pose at mediapipe")
    return det, pose


def run(args: argparse.Namespace) -> int:
    """Build the backends, run the pipeline over the input, print the summary."""
    from adroc.config import resolve_config
    from adroc.perception.registry import make_detector, make_pose_estimator
    from adroc.perception.sources import open_source
    from adroc.replay.pipeline import Pipeline
    from adroc.replay.video import run_video

    config = resolve_config(args.preset, args.config)
    det_cfg, pose_cfg = _choose(args, config.perception)
    if det_cfg is not None and det_cfg.class_filter != config.drp.diver_label:
        # The estimator must accept the boxes the detector was told to keep.
        if det_cfg.class_filter:
            config = config.replace(**{"drp.diver_label": det_cfg.class_filter})
        else:
            config = config.replace(**{"drp.label_match": "any"})
    source = open_source(args.input, fps=args.fps, max_frames=args.max_frames)
    try:
        prepare_out_dir(args.out)
    except BaseException:
        source.close()
        raise
    backends: list[Any] = []
    try:
        detector = make_detector(det_cfg) if det_cfg is not None else None
        pose = make_pose_estimator(pose_cfg) if pose_cfg is not None else None
        for backend in (detector, pose):
            if backend is not None:
                backend.setup()
                backends.append(backend)
        pipeline = Pipeline(
            config, detector, pose,
            detector_rate_hz=det_cfg.rate_hz if det_cfg else 15.0,
            pose_rate_hz=pose_cfg.rate_hz if pose_cfg else 10.0,
            replay=args.replay, parallel=args.parallel,
        )
        try:
            summary = run_video(source, pipeline, args.out, write_video=not args.no_video)
        finally:
            pipeline.close()
    finally:
        source.close()
        for backend in backends:
            backend.shutdown()
    summary["detector"] = det_cfg.backend if det_cfg else None
    summary["pose"] = pose_cfg.backend if pose_cfg else None
    summary["config"] = config.name
    if args.json:
        print(json.dumps(summary))
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return 0
