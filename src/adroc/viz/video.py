"""OpenCV renderer of the paper's DRP visualisation, and an MP4 writer.

Draws on a frame: the reference circle (image centre, radius at PD = 1), the
DRP circle (centre at the target point, radius showing PD, from
:func:`adroc.viz.overlay.drp_circle`), the detector's box, the shoulders, the
other divers' tracks, and a text panel with PD, state and command.  With ADROC+'s filter
the target's standard deviations are drawn as an ellipse round the target point and a
predicted DRP is drawn in another colour; the calibration's state and what the stability
test waits for are extra text lines (:mod:`adroc.viz.plus`).  OpenCV is imported only here.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from adroc._optional import require
from adroc.core.targeting import TrackView
from adroc.errors import InputError
from adroc.types import DRP, BoundingBox, Command, Shoulders, State
from adroc.viz.overlay import drp_circle, ideal_circle
from adroc.viz.plus import CalibrationView, pd_text, plus_lines


def import_cv2() -> Any:
    """OpenCV, or DependencyNotInstalled naming the extra."""
    return require("cv2", "perception", "OpenCV", name_module=True)


# Colours in BGR.
_BOX = (0, 200, 255)
_SHOULDER = (255, 0, 255)
_DRP = (0, 255, 0)
_IDEAL = (200, 200, 200)
_TEXT = (255, 255, 255)
_TRACK = (160, 160, 160)
_PREDICTED = (0, 140, 255)
_STD = (120, 255, 120)


def draw_overlay(
    image_bgr: np.ndarray,
    *,
    drp: DRP | None,
    box: BoundingBox | None = None,
    shoulders: Shoulders | None = None,
    state: State | None = None,
    command: Command | None = None,
    timestamp_s: float | None = None,
    tracks: Sequence[TrackView] = (),
    calibration: CalibrationView | None = None,
    stability_note: str | None = None,
) -> np.ndarray:
    """Return a copy of ``image_bgr`` with the DRP visualisation drawn on it.

    ``tracks`` (with a ``targeting`` policy): every confirmed diver, its predicted box drawn
    thin with its id; the target's id is written on ``box``.  ``calibration`` (online box
    calibration) and ``stability_note`` add a text line each.
    """
    cv2 = import_cv2()
    out = np.ascontiguousarray(image_bgr.copy())
    h, w = out.shape[:2]
    thick = max(1, round(w / 320))
    font = max(0.35, w / 1400)
    ideal = ideal_circle(w, h)
    cv2.circle(out, (round(ideal.x_px), round(ideal.y_px)), max(1, round(ideal.radius_px)),
               _IDEAL, 1, cv2.LINE_AA)
    target_id = None
    for tr in tracks:
        if tr.is_target:
            target_id = tr.track_id
            continue
        b = tr.box
        cv2.rectangle(out, (round(b.x_min), round(b.y_min)), (round(b.x_max), round(b.y_max)),
                      _TRACK, 1)
        cv2.putText(out, f"#{tr.track_id}", (round(b.x_min), max(12, round(b.y_min) - 4)),
                    cv2.FONT_HERSHEY_SIMPLEX, font, _TRACK, 1, cv2.LINE_AA)
    if box is not None:
        tag = "" if target_id is None else f" #{target_id}"
        cv2.rectangle(out, (round(box.x_min), round(box.y_min)), (round(box.x_max),
                      round(box.y_max)), _BOX, thick)
        cv2.putText(out, f"{box.label} {box.confidence:.2f}{tag}", (round(box.x_min),
                    max(12, round(box.y_min) - 4)), cv2.FONT_HERSHEY_SIMPLEX, font, _BOX, 1,
                    cv2.LINE_AA)
    if shoulders is not None:
        pts = [(round(k.x_px), round(k.y_px)) for k in (shoulders.left, shoulders.right)]
        cv2.line(out, pts[0], pts[1], _SHOULDER, thick, cv2.LINE_AA)
        for p in pts:
            cv2.circle(out, p, 2 * thick + 1, _SHOULDER, -1, cv2.LINE_AA)
    lines = []
    if timestamp_s is not None:
        lines.append(f"t {timestamp_s:7.2f} s")
    if drp is not None:
        _draw_drp(cv2, out, drp, thick)
        lines.append(pd_text(drp))
    else:
        lines.append("PD -")
    if state is not None:
        lines.append(f"state {state.value}")
    if command is not None:
        cmd = command
        lines.append(f"surge {cmd.surge:+.2f} yaw {cmd.yaw:+.2f} pitch {cmd.pitch:+.2f}")
    lines.extend(plus_lines(drp, calibration, stability_note))
    step = round(22 * font / 0.5)
    for i, text in enumerate(lines):
        org = (6, 6 + step * (i + 1))
        cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, font, (0, 0, 0), thick + 2,
                    cv2.LINE_AA)
        cv2.putText(out, text, org, cv2.FONT_HERSHEY_SIMPLEX, font, _TEXT, 1, cv2.LINE_AA)
    return out


def _draw_drp(cv2: Any, out: np.ndarray, drp: DRP, thick: int) -> None:
    """The DRP circle and cross; a filter's 1-std ellipse of the target; a prediction in orange."""
    c = drp_circle(drp)
    centre = (round(c.x_px), round(c.y_px))
    colour = _PREDICTED if drp.predicted else _DRP
    cv2.circle(out, centre, max(1, round(c.radius_px)), colour, thick, cv2.LINE_AA)
    cv2.drawMarker(out, centre, colour, cv2.MARKER_CROSS, 4 * thick + 6, thick)
    u = drp.uncertainty
    if u is not None:  # one standard deviation of the target point, on each image axis
        axes = (max(1, round(u.target_x_std_px)), max(1, round(u.target_y_std_px)))
        cv2.ellipse(out, centre, axes, 0.0, 0.0, 360.0, _STD, 1, cv2.LINE_AA)


class VideoWriter:
    """MP4 (``mp4v``) writer with a fixed frame size; frames of other sizes are resized."""

    def __init__(self, path: str | Path, fps: float, width_px: int, height_px: int) -> None:
        cv2 = import_cv2()
        self.path = Path(path)
        self.size = (int(width_px), int(height_px))
        self._writer: Any = cv2.VideoWriter(str(self.path), cv2.VideoWriter_fourcc(*"mp4v"),
                                            float(fps), self.size)
        if not self._writer.isOpened():
            raise InputError(f"cannot write video {str(self.path)!r} ({width_px}x{height_px} at "
                             f"{fps:g} fps)")
        self.frames = 0

    def write(self, image_bgr: np.ndarray) -> None:
        """Append one BGR frame."""
        cv2 = import_cv2()
        if (image_bgr.shape[1], image_bgr.shape[0]) != self.size:
            image_bgr = cv2.resize(image_bgr, self.size, interpolation=cv2.INTER_AREA)
        self._writer.write(np.ascontiguousarray(image_bgr))
        self.frames += 1

    def close(self) -> None:
        """Finish the file."""
        if self._writer is not None:
            self._writer.release()
            self._writer = None
