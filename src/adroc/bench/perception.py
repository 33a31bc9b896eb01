"""Benchmark the perception backends and the whole video pipeline at 640x480.

No diver weights exist, so the detector is a network with YOLOv4-tiny's real
layer layout (1 class, 320 px) and random weights of the right size, written
to a temporary folder: the arithmetic, hence the timing, is real; its boxes are
not.  Pose is BlazePose (MediaPipe, tracking mode).  Frames are a real
photograph (``skimage.data.astronaut``) zoomed progressively into a 640x480
frame, as if the camera approached the person.

``pipeline_fps`` is the number of 30-fps input frames the pipeline (detector at
15 Hz and pose at 10 Hz of video time, as the paper's modules, plus DRP)
processes per second of wall time, without drawing or encoding the video.  The
pipeline keeps up with a live camera only if it is at least the camera's rate;
``pipeline_fps_at_15fps_input`` is the same with a 15-fps input (so the detector
runs on every frame); ``every_frame_fps`` is the rate with both modules on every
frame of the 30-fps input.  The ``parallel_`` figures run the detector in a worker
thread while the pose estimator runs, when both are due on one frame
(``Pipeline(parallel=True)``, ``adroc video --parallel``).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from typing import Any

import numpy as np

INPUT_FPS = 30.0
WIDTH_PX, HEIGHT_PX = 640, 480


def _frames(n: int) -> list[np.ndarray]:
    from adroc.perception.synthetic import zoom_frame

    try:
        from skimage.data import astronaut

        photo = np.asarray(astronaut())  # type: ignore[no-untyped-call]
        centre = (210.0, 300.0)
    except ImportError:  # pragma: no cover - scikit-image is in the perception extra
        photo = np.random.default_rng(0).integers(0, 255, (512, 512, 3), dtype=np.uint8)
        centre = (256.0, 256.0)
    return [zoom_frame(photo, 0.5 + 0.8 * k / max(1, n - 1), centre, WIDTH_PX, HEIGHT_PX)
            for k in range(n)]  # fmt: skip


def _latency(fn: Any, frames: list[np.ndarray], warmup: int = 3) -> dict[str, float]:
    for f in frames[:warmup]:
        fn(f)
    times = []
    for f in frames:
        start = time.perf_counter()
        fn(f)
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    return {
        "median_ms": round(1e3 * median, 2),
        "mean_ms": round(1e3 * statistics.fmean(times), 2),
        "fps": round(1.0 / median, 2),
        "runs": len(times),
    }


def _pipeline_fps(
    detector: Any,
    pose: Any,
    frames: list[np.ndarray],
    det_hz: float,
    pose_hz: float,
    input_fps: float = INPUT_FPS,
    parallel: bool = False,
) -> tuple[float, int, int]:
    from adroc.config import load_preset
    from adroc.perception.pipeline import Pipeline

    pipe = Pipeline(load_preset("paper"), detector, pose, detector_rate_hz=det_hz,
                    pose_rate_hz=pose_hz, parallel=parallel)  # fmt: skip
    start = time.perf_counter()
    for k, f in enumerate(frames):
        pipe.process(k / input_fps, f)
    wall = time.perf_counter() - start
    pipe.close()
    return len(frames) / wall, pipe.detector_runs, pipe.pose_runs


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Measure each backend and the pipeline; return one flat-ish dict."""
    from adroc.perception.config import DetectorConfig, PoseConfig
    from adroc.perception.darknet import DarknetDetector
    from adroc.perception.mediapipe_pose import MediaPipePose
    from adroc.perception.synthetic import write_random_network

    quick = bool(getattr(args, "quick", False))
    n = 45 if quick else 150
    frames = _frames(n)
    with tempfile.TemporaryDirectory(prefix="adroc-bench-") as tmp:
        cfg, weights = write_random_network(tmp, classes=1, size_px=320)
        detector = DarknetDetector(
            DetectorConfig(cfg_path=str(cfg), weights_path=str(weights), class_filter="")
        )
        start = time.perf_counter()
        detector.setup()
        load_ms = 1e3 * (time.perf_counter() - start)
        pose = MediaPipePose(PoseConfig(tracking=True))
        pose.setup()
        try:
            det = _latency(detector.detect, frames[: n // 3 if quick else 40])
            det["load_ms"] = round(load_ms, 1)
            pose_lat = _latency(pose.estimate, frames)
            fps, det_runs, pose_runs = _pipeline_fps(detector, pose, frames, 15.0, 10.0)
            every_fps, _, _ = _pipeline_fps(detector, pose, frames, INPUT_FPS, INPUT_FPS)
            fps_15, _, _ = _pipeline_fps(detector, pose, frames[: n // 2], 15.0, 10.0, 15.0)
            par_fps, _, _ = _pipeline_fps(detector, pose, frames, 15.0, 10.0, parallel=True)
            par_15, _, _ = _pipeline_fps(detector, pose, frames[: n // 2], 15.0, 10.0, 15.0,
                                         parallel=True)  # fmt: skip
            pose_only_fps, _, _ = _pipeline_fps(None, pose, frames, 15.0, 10.0)
        finally:
            detector.shutdown()
            pose.shutdown()
    return {
        "benchmark": "perception",
        "image_px": [WIDTH_PX, HEIGHT_PX],
        "backends": {
            "darknet_yolov4_tiny_320_1class_random_weights": det,
            "mediapipe_blazepose_full_tracking": pose_lat,
        },
        "not_measured": {
            "onnx": "no realistic ONNX model ships with any package; only tiny test graphs exist",
        },
        "pipeline_fps": round(fps, 2),
        "pipeline": {
            "input_fps": INPUT_FPS,
            "frames": n,
            "detector_rate_hz_video_time": 15.0,
            "pose_rate_hz_video_time": 10.0,
            "detector_runs": det_runs,
            "pose_runs": pose_runs,
            "keeps_up_with_input": fps >= INPUT_FPS,
            "includes": "frame -> detector (at its rate) -> pose (at its rate) -> DRP; "
            "no drawing or video encoding",
        },
        "pipeline_fps_at_15fps_input": round(fps_15, 2),
        "parallel_pipeline_fps": round(par_fps, 2),
        "parallel_pipeline_fps_at_15fps_input": round(par_15, 2),
        "every_frame_fps": round(every_fps, 2),
        "pose_only_fps": round(pose_only_fps, 2),
        "target_pipeline_fps": 15.0,
    }
