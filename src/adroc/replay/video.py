"""Run the pipeline over a whole source: annotated video, per-frame CSV and a summary."""

from __future__ import annotations

import csv
import math
import time
from collections import Counter
from pathlib import Path
from typing import Any

from adroc.perception.images import FrameError, rgb_to_bgr, to_rgb
from adroc.perception.sources import FrameSource
from adroc.record import RECORD_COLUMNS, TickRecord
from adroc.replay.pipeline import FrameResult, Pipeline
from adroc.replay.plus import PLUS_COLUMNS, PlusTally, plus_cells, plus_enabled
from adroc.types import State

CSV_COLUMNS = (
    "frame", "status", *RECORD_COLUMNS, "detector_ran", "pose_ran", "boxes",
    "left_shoulder_confidence", "right_shoulder_confidence", "detector_ms", "pose_ms",
)
"""Columns of ``drp.csv``: the frame, its status, the frame's :class:`~adroc.record.TickRecord`
(the column names of the simulator's ``log.csv``: the diver box and shoulders in use, the
DRP, state and command), then what ran and how long it took.  ``drp_pd_source`` is where PD
came from ('box' or 'pose'; empty with no DRP); ``status`` is 'ok' or 'skipped:<reason>'
for a frame that could not be used.  With an ADROC+ filter or calibration the columns of
:data:`~adroc.replay.plus.PLUS_COLUMNS` follow (see :mod:`adroc.replay.plus`)."""

_PLACES = {"time_s": 4, "drp_pseudo_distance": 4}
"""Decimals of a record column in ``drp.csv`` (3 for the others)."""


def _fmt(value: float | None, places: int = 3) -> str:
    return "" if value is None or not math.isfinite(value) else f"{value:.{places}f}"


def _row(index: int, result: FrameResult) -> dict[str, Any]:
    s = result.last_shoulders
    record = TickRecord(result.timestamp_s, result.last_box, s, result.drp, result.state,
                        result.command)
    row: dict[str, Any] = {"frame": index, "status": "ok"}
    for name, cell in zip(RECORD_COLUMNS, record.cells(), strict=True):
        row[name] = cell if isinstance(cell, str) else _fmt(cell, _PLACES.get(name, 3))
    row.update({
        "detector_ran": int(result.boxes is not None),
        "pose_ran": int(result.shoulders is not None),
        "boxes": "" if result.boxes is None else len(result.boxes),
        "left_shoulder_confidence": _fmt(s.left.confidence if s else None),
        "right_shoulder_confidence": _fmt(s.right.confidence if s else None),
        "detector_ms": f"{result.detector_ms:.2f}",
        "pose_ms": f"{result.pose_ms:.2f}",
    })
    return row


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
    adroc = pipeline.adroc
    plus = PlusTally(adroc) if plus_enabled(adroc) else None
    columns = CSV_COLUMNS if plus is None else (*CSV_COLUMNS, *PLUS_COLUMNS)
    with (out / "drp.csv").open("w", newline="", encoding="utf-8") as fh:
        table = csv.DictWriter(fh, fieldnames=columns)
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
                                    "status": f"skipped:{exc.reason}"})
                    continue
                result = pipeline.process(raw.timestamp_s, image)
                processed += 1
                table.writerow(_frame_row(raw.index, result, pipeline, plus))
                if result.drp is not None:
                    drps += 1
                    pd = result.drp.pseudo_distance
                    pd_min = pd if pd_min is None else min(pd_min, pd)
                    pd_max = pd if pd_max is None else max(pd_max, pd)
                if write_video:
                    if writer is None:
                        writer = VideoWriter(out / "annotated.mp4", source.fps,
                                             image.shape[1], image.shape[0])
                    writer.write(draw_overlay(
                        rgb_to_bgr(image), drp=result.drp, box=result.last_box,
                        shoulders=result.last_shoulders, state=result.state,
                        command=result.command, timestamp_s=result.timestamp_s,
                        tracks=result.tracks, **_plus_overlay(pipeline, result, plus),
                    ))
        finally:
            if writer is not None:
                writer.close()
            source.close()
    wall_s = time.perf_counter() - start
    video_s = last_t + 1.0 / source.fps if read else 0.0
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
    summary.update(_summary_extras(pipeline, plus))
    return summary


def _frame_row(index: int, result: FrameResult, pipeline: Pipeline, plus: PlusTally | None
               ) -> dict[str, Any]:
    """One used frame's row: the shared columns, then the ADROC+ ones when they are on."""
    row = _row(index, result)
    if plus is not None:
        row.update(plus_cells(result.drp, pipeline.estimator.calibration))
        plus.add(result.drp)
    return row


def _summary_extras(pipeline: Pipeline, plus: PlusTally | None) -> dict[str, Any]:
    """The summary's keys of the features that are on: targeting, ADROC+ filter, calibration."""
    extras: dict[str, Any] = {}
    targeting = pipeline.estimator.targeting
    if targeting is not None:  # a targeting policy: who was approached, and every change
        extras["target_changes"] = [
            {"time_s": round(c.time_s, 4), "from_id": c.from_id, "to_id": c.to_id,
             "reason": c.reason}
            for c in targeting.changes
        ]
        extras["target_switches"] = targeting.switches
    if plus is not None:  # ADROC+: the filter's gated measurements, the calibration's ratio
        extras.update(plus.summary())
    return extras


def _plus_overlay(pipeline: Pipeline, result: FrameResult, plus: PlusTally | None
                  ) -> dict[str, Any]:
    """The overlay's ADROC+ arguments: the calibration's state, what stability waits for."""
    from adroc.viz.plus import CalibrationView, stability_text, stability_waits

    if plus is None:
        return {}
    cal = pipeline.estimator.calibration
    note = None
    if result.state is State.APPROACH and result.drp is not None:
        note = stability_text(stability_waits(result.drp,
                                              pipeline.config.state_machine.stability))
    return {"calibration": None if cal is None else CalibrationView.of(cal),
            "stability_note": note}


def _mean_ms(total_s: float, runs: int) -> float | None:
    return round(1e3 * total_s / runs, 2) if runs else None
