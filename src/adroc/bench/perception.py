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
``pipeline_variants_fps`` repeats it for both detector backends (OpenCV DNN on
the Darknet files; ONNX Runtime on the same network converted by
:mod:`adroc.perception.darknet_onnx`), with a 30- and a 15-fps input (at 15 fps
the detector runs on every frame), one after the other and ``parallel`` (the
detector in a worker thread while the pose estimator runs).  ``every_frame_fps``
has both modules on every frame of the 30-fps input.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from adroc.bench.report import Row, Stages, at_least

if TYPE_CHECKING:
    from adroc.config import AdrocConfig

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
            for k in range(n)]


def _load_average() -> float | None:
    """The 1-minute load average, to show whether other work shared the CPU."""
    import os

    try:
        return round(os.getloadavg()[0], 2)
    except OSError:  # pragma: no cover - not on every platform
        return None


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
    config: AdrocConfig,
    detector: Any,
    pose: Any,
    frames: list[np.ndarray],
    det_hz: float,
    pose_hz: float,
    input_fps: float = INPUT_FPS,
    parallel: bool = False,
    *,
    repeats: int = 1,
) -> tuple[float, int, int]:
    """The fastest of ``repeats`` pipeline runs, with its module run counts.

    The machine may be shared; the fastest run is the least disturbed.
    """
    from adroc.replay.pipeline import Pipeline

    runs = []
    for _ in range(repeats):
        pipe = Pipeline(config, detector, pose, detector_rate_hz=det_hz, pose_rate_hz=pose_hz,
                        parallel=parallel)
        start = time.perf_counter()
        for k, f in enumerate(frames):
            pipe.process(k / input_fps, f)
        wall = time.perf_counter() - start
        pipe.close()
        runs.append((len(frames) / wall, pipe.detector_runs, pipe.pose_runs))
    return max(runs)


VARIANTS = ("input_30fps", "input_15fps", "parallel_input_30fps", "parallel_input_15fps")
"""The pipeline variants timed for each detector backend (JSON keys)."""
STAGES = 4 + 2 * len(VARIANTS) + 2
"""Progress stages: set-up, three latencies, the variants of both backends, two more rates."""


def _variants(config: AdrocConfig, detector: Any, pose: Any, frames: list[np.ndarray],
              repeats: int, stages: Stages) -> dict[str, tuple[float, int, int]]:
    """Each variant's fastest run (rate, detector runs, pose runs), by its JSON key."""
    half = frames[: len(frames) // 2]
    out = {}
    for parallel in (False, True):
        prefix = "parallel_" if parallel else ""
        stages.start(f"{detector.name}, {prefix}30-fps input")
        out[f"{prefix}input_30fps"] = _pipeline_fps(config, detector, pose, frames, 15.0, 10.0,
                                                    30.0, parallel, repeats=repeats)
        stages.advance()
        stages.start(f"{detector.name}, {prefix}15-fps input")
        out[f"{prefix}input_15fps"] = _pipeline_fps(config, detector, pose, half, 15.0, 10.0,
                                                    15.0, parallel, repeats=repeats)
        stages.advance()
    return out


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Measure each backend and the pipeline; return one JSON-able dict."""
    from adroc.config import load_preset
    from adroc.perception.config import DetectorConfig, PoseConfig
    from adroc.perception.darknet import DarknetDetector
    from adroc.perception.darknet_onnx import convert
    from adroc.perception.mediapipe_pose import MediaPipePose
    from adroc.perception.synthetic import write_random_network
    from adroc.perception.yolo_onnx import OnnxDetector

    quick = bool(getattr(args, "quick", False))
    load = _load_average()
    n = 30 if quick else 90
    repeats = 1 if quick else 3
    frames = _frames(n)
    config = load_preset("paper")
    stages = Stages(STAGES, "bench perception", enabled=bool(getattr(args, "progress", True)))
    stages.start("set-up: networks, BlazePose")
    with tempfile.TemporaryDirectory(prefix="adroc-bench-") as tmp:
        cfg, weights = write_random_network(tmp, classes=1, size_px=320)
        onnx_path = convert(cfg, weights, f"{tmp}/yolov4-tiny-1c-320.onnx")
        darknet = DarknetDetector(
            DetectorConfig(cfg_path=str(cfg), weights_path=str(weights), class_filter="")
        )
        onnx = OnnxDetector(DetectorConfig(backend="onnx", model_path=str(onnx_path),
                                           class_filter=""))
        loads = {}
        for det in (darknet, onnx):
            start = time.perf_counter()
            det.setup()
            loads[det.name] = round(1e3 * (time.perf_counter() - start), 1)
        pose = MediaPipePose(PoseConfig(tracking=True))
        pose.setup()
        stages.advance()
        try:
            lat_frames = frames[: 10 if quick else 40]
            stages.start("darknet latency")
            det_lat = _latency(darknet.detect, lat_frames) | {"load_ms": loads["darknet"]}
            stages.advance()
            stages.start("onnx latency")
            onnx_lat = _latency(onnx.detect, lat_frames) | {"load_ms": loads["onnx"]}
            stages.advance()
            stages.start("BlazePose latency")
            pose_lat = _latency(pose.estimate, frames)
            stages.advance()
            runs = {
                "darknet_opencv": _variants(config, darknet, pose, frames, repeats, stages),
                "onnx_runtime": _variants(config, onnx, pose, frames, repeats, stages),
            }
            # The headline rate is the Darknet variant at a 30-fps input, modules in turn.
            fps, det_runs, pose_runs = runs["darknet_opencv"]["input_30fps"]
            variants = {backend: {key: round(best[0], 2) for key, best in by_key.items()}
                        for backend, by_key in runs.items()}
            stages.start("both modules on every frame")
            every_fps, _, _ = _pipeline_fps(config, darknet, pose, frames, INPUT_FPS, INPUT_FPS,
                                            repeats=repeats)
            stages.advance()
            stages.start("pose only")
            pose_only_fps, _, _ = _pipeline_fps(config, None, pose, frames, 15.0, 10.0,
                                                repeats=repeats)
            stages.advance()
        finally:
            stages.close()
            for backend in (darknet, onnx, pose):
                backend.shutdown()
    return {
        "benchmark": "perception",
        "image_px": [WIDTH_PX, HEIGHT_PX],
        "backends": {
            "darknet_yolov4_tiny_320_1class_random_weights": det_lat,
            "onnx_yolov4_tiny_320_1class_converted": onnx_lat,
            "mediapipe_blazepose_full_tracking": pose_lat,
        },
        "not_measured": {
            "onnx_pose": "no realistic YOLO-pose ONNX model ships with any package",
        },
        "pipeline_fps": round(fps, 2),
        "pipeline": {
            "detector": "darknet (OpenCV DNN), sequential",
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
        "pipeline_variants_fps": variants,
        "every_frame_fps": round(every_fps, 2),
        "pose_only_fps": round(pose_only_fps, 2),
        "statistic": f"latency: median of runs; rates: best of {repeats} runs",
        "load_average_1min_at_start": load,
        "load_average_1min_at_end": _load_average(),
        "target_pipeline_fps": 15.0,
    }


_VARIANT_LABELS = {
    "input_30fps": "30-fps input", "input_15fps": "15-fps input (detector on every frame)",
    "parallel_input_30fps": "30-fps input, detector in a thread",
    "parallel_input_15fps": "15-fps input, detector in a thread",
}


def rows(result: dict[str, Any]) -> list[Row]:
    """The human view of :func:`run`'s result."""
    p = result["pipeline"]
    b = result["backends"]
    out = [
        at_least("pipeline at the paper's rates (darknet, 30-fps input)", result["pipeline_fps"],
                 result["target_pipeline_fps"], "fps"),
        Row(f"  fast enough for a live {p['input_fps']:g}-fps camera (no target)",
            p["keeps_up_with_input"]),
        Row("darknet YOLOv4-tiny 320 px, median latency",
            b["darknet_yolov4_tiny_320_1class_random_weights"]["median_ms"], "ms"),
        Row("same network in ONNX Runtime, median latency",
            b["onnx_yolov4_tiny_320_1class_converted"]["median_ms"], "ms"),
        Row("BlazePose (MediaPipe, tracking), median latency",
            b["mediapipe_blazepose_full_tracking"]["median_ms"], "ms"),
    ]
    for backend, label in (("darknet_opencv", "OpenCV"), ("onnx_runtime", "ONNX Runtime")):
        for key, rate in result["pipeline_variants_fps"][backend].items():
            out.append(Row(f"pipeline, {label}, {_VARIANT_LABELS.get(key, key)}", rate, "fps"))
    out += [
        Row("both modules on every frame (30-fps input)", result["every_frame_fps"], "fps"),
        Row("pose only", result["pose_only_fps"], "fps"),
        Row("load average at start / end",
            f"{result['load_average_1min_at_start']} / {result['load_average_1min_at_end']}"),
    ]
    return out
