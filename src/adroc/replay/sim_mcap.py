"""``adroc simulate --mcap``: a simulated run as the same MCAP field log a robot writes.

Besides the core's calls and their consequences (:mod:`adroc.replay.mcap_log`),
the file holds the simulator's ground truth and the camera view:

=======================  ===========================  ====================================
topic                    type                         what
=======================  ===========================  ====================================
/sim/truth               adroc_msgs/GroundTruth       distance, bearing, both poses (10 Hz)
/sim/vehicle_pose        geometry_msgs/PoseStamped    the vehicle in ``world`` (ENU) (10 Hz)
/sim/diver_pose          geometry_msgs/PoseStamped    the diver in ``world`` (ENU) (10 Hz)
/sim/camera_view         sensor_msgs/CompressedImage  projected diver and overlay (5 Hz)
=======================  ===========================  ====================================

``docs/foxglove/adroc_mcap.json`` is a Foxglove layout for these files.  The simulator
works in NED; ROS in ENU (REP 103, docs/sources.md#ros-2): x = east, y = north,
z = up, and a NED heading psi is the ENU yaw pi/2 - psi.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from adroc.config import AdrocConfig
from adroc.core.adroc import Adroc
from adroc.replay.mcap_log import CoreRecorder, McapLog, header
from adroc.sim.log import LOG_COLUMNS, RunLog, ViewFrame
from adroc.types import DRP, BoundingBox, Command, DRPSource, Keypoint, Shoulders, State

TRUTH, VEHICLE, DIVER = "/sim/truth", "/sim/vehicle_pose", "/sim/diver_pose"
VIEW = "/sim/camera_view"
TRUTH_PERIOD_S = 0.1


def _quaternion(roll: float, pitch: float, yaw: float) -> dict[str, float]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return {"x": sr * cp * cy - cr * sp * sy, "y": cr * sp * cy + sr * cp * sy,
            "z": cr * cp * sy - sr * sp * cy, "w": cr * cp * cy + sr * sp * sy}


def ned_pose(n: float, e: float, d: float, roll: float, pitch: float, heading: float
             ) -> dict[str, Any]:
    """A ``geometry_msgs/Pose`` in ENU for a NED position and ZYX Euler angles (FRD body)."""
    return {"position": {"x": e, "y": n, "z": -d},
            "orientation": _quaternion(roll, -pitch, math.pi / 2 - heading)}


class SimRecording:
    """Records one simulated run: pass :attr:`core` to ``run_adroc``, then :meth:`finish`."""

    def __init__(self, path: str | Path, config: AdrocConfig) -> None:
        from adroc.perception._deps import import_cv2

        import_cv2()  # the camera view is drawn with OpenCV: say so before the run, not after
        self.log = McapLog(path)
        self.recorder = CoreRecorder(self.log)
        self.core: Adroc = self.recorder.new_core(config, 0.0)

    def finish(self, log: RunLog | None, image_size_px: tuple[int, int]) -> dict[str, int]:
        """Add the truth and the camera view from the run's log; close; the message counts."""
        t0 = self.recorder.first_step_s or 0.0
        if log is not None:
            self._truth(log, t0)
            self._views(log.view, t0, image_size_px)
        self.log.close()
        return dict(self.log.counts)

    def _truth(self, log: RunLog, t0: float) -> None:
        col = {name: i for i, name in enumerate(LOG_COLUMNS)}
        next_s = -math.inf
        for row in log.rows:
            t = float(row[col["time_s"]])
            if t + 1e-9 < next_s:
                continue
            next_s = t + TRUTH_PERIOD_S
            v = [float(row[col[k]]) for k in ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad",
                                               "yaw_rad")]
            d = [float(row[col[k]]) for k in ("diver_x_m", "diver_y_m", "diver_z_m",
                                               "diver_heading_rad")]
            vehicle = ned_pose(*v)
            diver = ned_pose(d[0], d[1], d[2], 0.0, 0.0, d[3])
            stamp = header(t0 + t, "world")
            self.log.write(TRUTH, "adroc_msgs/GroundTruth", {
                "header": stamp, "distance_m": float(row[col["distance_m"]]),
                "bearing_deg": float(row[col["bearing_deg"]]), "vehicle": vehicle,
                "diver": diver}, t0 + t)
            self.log.write(VEHICLE, "geometry_msgs/PoseStamped",
                           {"header": stamp, "pose": vehicle}, t0 + t)
            self.log.write(DIVER, "geometry_msgs/PoseStamped", {"header": stamp, "pose": diver},
                           t0 + t)

    def _views(self, views: list[ViewFrame], t0: float, size: tuple[int, int]) -> None:
        for view in views:
            self.recorder.image(t0 + view.time_s, render_view(view, *size), topic=VIEW)


def render_view(view: ViewFrame, width_px: int, height_px: int) -> np.ndarray:
    """The camera view of a simulated instant: the diver's keypoints and the DRP overlay (BGR)."""
    from adroc.perception._deps import import_cv2
    from adroc.viz.video import draw_overlay

    cv2 = import_cv2()
    image = np.full((height_px, width_px, 3), (90, 70, 20), np.uint8)  # dark blue water, BGR
    for u, v in view.keypoints_uv:
        if math.isfinite(u) and math.isfinite(v) and 0 <= u < width_px and 0 <= v < height_px:
            cv2.circle(image, (round(u), round(v)), 3, (200, 230, 255), -1, cv2.LINE_AA)
    box = None if view.box is None else BoundingBox(*view.box, 1.0)
    sh = None if view.shoulders is None else Shoulders(Keypoint(*view.shoulders[:2]),
                                                       Keypoint(*view.shoulders[2:]))
    drp = None if view.drp is None else DRP(view.time_s, view.time_s, *view.drp, DRPSource.POSE,
                                            DRPSource.POSE, width_px, height_px)
    return draw_overlay(image, drp=drp, box=box, shoulders=sh, state=State(view.state),
                        command=Command(*view.command), timestamp_s=view.time_s)
