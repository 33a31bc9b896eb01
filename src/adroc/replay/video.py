"""Run the pipeline over a whole source: annotated video, per-frame CSV and a summary."""

from __future__ import annotations

import csv
import time
from collections import Counter
from pathlib import Path
from typing import Any

from adroc.perception.images import FrameError, rgb_to_bgr, to_rgb
from adroc.perception.sources import FrameSource
from adroc.replay.pipeline import FrameResult, Pipeline

CSV_COLUMNS = (
    "frame", "time_s", "status", "target_x", "target_y", "pseudo_distance", "source",
    "target_source", "detector_ran", "pose_ran", "boxes", "box_x_min", "box_y_min", "box_x_max",
    "box_y_max", "box_confidence", "left_x", "left_y", "left_confidence", "right_x", "right_y",
    "right_confidence", "state", "surge", "yaw", "pitch", "detector_ms", "pose_ms",
)  # fmt: skip
"""Columns of ``drp.csv``.  ``source`` is where PD came from ('box' or 'pose'; empty with
no DRP); ``status`` is 'ok' or 'skipped:<reason>' for a frame that could not be used."""


def _fmt(value: float | None) -> str:
    return "" if value is None else f"{value:.3f}"


def _row(index: int, result: FrameResult) -> dict[str, Any]:
    d, b, s, c = result.drp, result.last_box, result.last_shoulders, result.command
    return {
        "frame": index,
        "time_s": f"{result.timestamp_s:.4f}",
        "status": "ok",
        "target_x": _fmt(d.target_x_px if d else None),
        "target_y": _fmt(d.target_y_px if d else None),
        "pseudo_distance": "" if d is None else f"{d.pseudo_distance:.4f}",
        "source": d.pd_source.value if d else "",
        "target_source": d.target_source.value if d else "",
        "detector_ran": int(result.boxes is not None),
        "pose_ran": int(result.shoulders is not None),
        "boxes": "" if result.boxes is None else len(result.boxes),
        "box_x_min": _fmt(b.x_min if b else None),
        "box_y_min": _fmt(b.y_min if b else None),
        "box_x_max": _fmt(b.x_max if b else None),
        "box_y_max": _fmt(b.y_max if b else None),
        "box_confidence": _fmt(b.confidence if b else None),
        "left_x": _fmt(s.left.x_px if s else None),
        "left_y": _fmt(s.left.y_px if s else None),
        "left_confidence": _fmt(s.left.confidence if s else None),
        "right_x": _fmt(s.right.x_px if s else None),
        "right_y": _fmt(s.right.y_px if s else None),
        "right_confidence": _fmt(s.right.confidence if s else None),
        "state": result.state.value if result.state else "",
        "surge": _fmt(c.surge if c else None),
        "yaw": _fmt(c.yaw if c else None),
        "pitch": _fmt(c.pitch if c else None),
        "detector_ms": f"{result.detector_ms:.2f}",
        "pose_ms": f"{result.pose_ms:.2f}",
    }


def run_video(
    source: FrameSource,
    pipeline: Pipeline,
    out_dir: str | Path,
    *,
    write_video: bool = True,
) -> dict[str, Any]:
    """Process every frame of ``source``; write ``annotated.mp4`` and ``drp.csv`` in ``out_dir``.

    Unusable frames (undecodable, empty, wrong shape) are skipped, logged in the
    CSV and counted by reason.  Returns a summary of counts and rates.
    """
    from adroc.viz.video import VideoWriter, draw_overlay

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    skipped: Counter[str] = Counter()
    writer: VideoWriter | None = None
    processed = read = drps = 0
    pd_min = pd_max = None
    last_t = 0.0
    start = time.perf_counter()
    with (out / "drp.csv").open("w", newline="", encoding="utf-8") as fh:
        table = csv.DictWriter(fh, fieldnames=CSV_COLUMNS)
        table.writeheader()
        try:
            for raw in source:
                read += 1
                last_t = raw.timestamp_s
                try:
                    image = to_rgb(raw.image, order="bgr")
                except FrameError as exc:
                    skipped[exc.reason] += 1
                    table.writerow({"frame": raw.index, "time_s": f"{raw.timestamp_s:.4f}",
                                    "status": f"skipped:{exc.reason}"})  # fmt: skip
                    continue
                result = pipeline.process(raw.timestamp_s, image)
                processed += 1
                table.writerow(_row(raw.index, result))
                if result.drp is not None:
                    drps += 1
                    pd = result.drp.pseudo_distance
                    pd_min = pd if pd_min is None else min(pd_min, pd)
                    pd_max = pd if pd_max is None else max(pd_max, pd)
                if write_video:
                    if writer is None:
                        writer = VideoWriter(out / "annotated.mp4", source.fps,
                                             image.shape[1], image.shape[0])  # fmt: skip
                    writer.write(draw_overlay(
                        rgb_to_bgr(image), drp=result.drp, box=result.last_box,
                        shoulders=result.last_shoulders, state=result.state,
                        command=result.command, timestamp_s=result.timestamp_s,
                    ))  # fmt: skip
        finally:
            if writer is not None:
                writer.close()
            source.close()
    wall_s = time.perf_counter() - start
    video_s = last_t + 1.0 / source.fps if read else 0.0
    adroc = pipeline.adroc
    summary: dict[str, Any] = {
        "source": source.description,
        "frames_read": read,
        "frames_processed": processed,
        "frames_skipped": sum(skipped.values()),
        "skipped_by_reason": dict(skipped),
        "video_duration_s": round(video_s, 3),
        "wall_time_s": round(wall_s, 3),
        "frames_per_wall_second": round(processed / wall_s, 2) if wall_s > 0 else None,
        "detector_runs": pipeline.detector_runs,
        "pose_runs": pipeline.pose_runs,
        "detector_rate_hz": round(pipeline.detector_runs / video_s, 2) if video_s else 0.0,
        "pose_rate_hz": round(pipeline.pose_runs / video_s, 2) if video_s else 0.0,
        "detector_mean_ms": _mean_ms(pipeline.detector_s, pipeline.detector_runs),
        "pose_mean_ms": _mean_ms(pipeline.pose_s, pipeline.pose_runs),
        "frames_with_drp": drps,
        "pseudo_distance_range": (
            None if pd_min is None else [round(pd_min, 4), round(pd_max or 0.0, 4)]
        ),
        "estimator_rejections": dict(pipeline.estimator.rejections.counts),
        "final_state": adroc.state.value if pipeline.replay else None,
        "video": str(out / "annotated.mp4") if writer is not None else None,
        "csv": str(out / "drp.csv"),
    }
    return summary


def _mean_ms(total_s: float, runs: int) -> float | None:
    return round(1e3 * total_s / runs, 2) if runs else None
