"""Recording a run as ROS 2 messages in MCAP: what the core saw, did and commanded.

A :class:`RecordingAdroc` is an :class:`~adroc.core.adroc.Adroc` that writes
every call it gets to a :class:`McapLog`: each perception frame it observes
(exact float64 copies), each ``step(t)`` with the command it returned, and,
derived from those, the DRPs, states, transitions and commands as standard
messages for Foxglove and ``ros2 bag``.  The messages carry a running
sequence number, so :mod:`adroc.replay.rerun` can replay the calls in the
order they were made.  ``adroc ros2 --record`` and ``adroc simulate --mcap``
both record through it.

========================  ===========================  =====================================
topic                     type                         what
========================  ===========================  =====================================
/adroc/config             std_msgs/String              the configuration (JSON), at each new run
/adroc/perception         adroc_msgs/PerceptionFrame   every frame handed to the core
/adroc/core_step          adroc_msgs/CoreStep          every step: time, command, state
/adroc/drp                geometry_msgs/PointStamped   each new DRP (x, y px; z = PD)
/adroc/state              std_msgs/String              the state, when it changes
/adroc/transition         adroc_msgs/Transition        each state-machine transition
/adroc/cmd_vel            geometry_msgs/TwistStamped   the command (REP 103 FLU) when it changes
/adroc/image              sensor_msgs/CompressedImage  camera images at a reduced rate (optional)
========================  ===========================  =====================================
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from adroc._optional import require
from adroc.config import AdrocConfig, config_to_dict
from adroc.core.adroc import Adroc
from adroc.replay import schemas
from adroc.types import DRP, BoundingBox, Command, PerceptionFrame, Shoulders

CONFIG, PERCEPTION, STEP = "/adroc/config", "/adroc/perception", "/adroc/core_step"
DRP_TOPIC, STATE, TRANSITION = "/adroc/drp", "/adroc/state", "/adroc/transition"
CMD_VEL, IMAGE = "/adroc/cmd_vel", "/adroc/image"


def header(t_s: float, frame_id: str = "") -> dict[str, Any]:
    """A ``std_msgs/Header`` as a dict (nanoseconds rounded; negative times clamp to 0)."""
    ns = max(0, round(t_s * 1e9))
    return {"stamp": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000},
            "frame_id": frame_id}


class McapLog:
    """An MCAP file of ROS 2 (CDR) messages, schemas from :mod:`adroc.replay.schemas`."""

    def __init__(self, path: str | Path) -> None:
        writer_mod = require("mcap_ros2.writer", "replay", "MCAP recording (mcap-ros2-support)")
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = self.path.open("wb")
        self._writer = writer_mod.Writer(self._fh)
        self._schemas: dict[str, Any] = {}
        self._sequence = 0
        self.counts: dict[str, int] = {}

    def write(self, topic: str, type_name: str, message: dict[str, Any], time_s: float) -> None:
        """Write ``message`` (a dict of the type's fields) on ``topic`` at log time ``time_s``."""
        schema = self._schemas.get(type_name)
        if schema is None:
            package, name = type_name.split("/")
            # Schema names as rosbag2 writes them ("std_msgs/msg/String").
            schema = self._writer.register_msgdef(f"{package}/msg/{name}",
                                                  schemas.msgdef(type_name))
            self._schemas[type_name] = schema
        ns = max(0, round(time_s * 1e9))
        self._sequence += 1
        self._writer.write_message(topic, schema, message, log_time=ns, publish_time=ns,
                                   sequence=self._sequence)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        """Finish the file (summary and index), idempotent."""
        if self._fh is not None:
            self._writer.finish()
            self._fh.close()
            self._fh = None  # type: ignore[assignment]


def _box(b: BoundingBox) -> dict[str, Any]:
    return {"x_min": b.x_min, "y_min": b.y_min, "x_max": b.x_max, "y_max": b.y_max,
            "confidence": b.confidence, "label": str(b.label),
            "has_track_id": b.track_id is not None, "track_id": b.track_id or 0}


def _shoulders(s: Shoulders) -> dict[str, Any]:
    kp = [{"x": k.x_px, "y": k.y_px, "confidence": k.confidence} for k in (s.left, s.right)]
    return {"left": kp[0], "right": kp[1], "has_track_id": s.track_id is not None,
            "track_id": s.track_id or 0}


def frame_message(frame: PerceptionFrame, received_s: float | None = None) -> dict[str, Any]:
    """An ``adroc_msgs/PerceptionFrame`` for ``frame`` (exact float64 copies)."""
    return {
        "has_received_s": received_s is not None,
        "received_s": 0.0 if received_s is None else float(received_s),
        "header": header(frame.timestamp_s, "camera"),
        "timestamp_s": float(frame.timestamp_s),
        "image_width": int(frame.image_width_px),
        "image_height": int(frame.image_height_px),
        "detector_ran": frame.boxes is not None,
        "boxes": [_box(b) for b in frame.boxes or ()],
        "pose_ran": frame.shoulders is not None,
        "shoulders": [_shoulders(s) for s in frame.shoulders or ()],
    }


def flu_twist(command: Command) -> dict[str, Any]:
    """A ``geometry_msgs/Twist`` dict in REP 103 FLU (the one conversion: bridges.ros2.convert)."""
    from adroc.replay.flu import command_to_flu

    flu = command_to_flu(command)
    return {"linear": {"x": flu.linear_x, "y": 0.0, "z": 0.0},
            "angular": {"x": 0.0, "y": flu.angular_y, "z": flu.angular_z}}


class CoreRecorder:
    """Writes the core's calls and their consequences to a :class:`McapLog`."""

    def __init__(self, log: McapLog, *, camera_frame: str = "camera") -> None:
        self.log = log
        self.camera_frame = camera_frame
        self._last_drp: DRP | None = None
        self._last_state = ""
        self._last_cmd: Command | None = None
        self._transitions = 0
        self.first_step_s: float | None = None
        """Time of the first step recorded [s] (the simulator's start of the run)."""

    def new_core(self, config: AdrocConfig, time_s: float) -> RecordingAdroc:
        """A recording core for ``config``, announced by a ``/adroc/config`` message."""
        self.log.write(CONFIG, "std_msgs/String", {"data": json.dumps(config_to_dict(config))},
                       time_s)
        self._last_drp, self._last_state, self._last_cmd = None, "", None
        self._transitions = 0
        return RecordingAdroc(config, self)

    def frame(self, frame: PerceptionFrame, received_s: float | None = None) -> None:
        """One observed frame, with the arrival time handed in with it (if any)."""
        self.log.write(PERCEPTION, "adroc_msgs/PerceptionFrame",
                       frame_message(frame, received_s), frame.timestamp_s)

    def step(self, t: float, command: Command, core: Adroc) -> None:
        """One step and what followed from it."""
        log, state = self.log, core.state.value
        if self.first_step_s is None:
            self.first_step_s = t
        log.write(STEP, "adroc_msgs/CoreStep", {
            "header": header(t), "time_s": float(t), "surge": command.surge, "yaw": command.yaw,
            "pitch": command.pitch, "state": state}, t)
        drp = core.last_drp
        if drp is not None and drp is not self._last_drp:
            self._last_drp = drp
            log.write(DRP_TOPIC, "geometry_msgs/PointStamped", {
                "header": header(drp.timestamp_s, self.camera_frame),
                "point": {"x": drp.target_x_px, "y": drp.target_y_px,
                          "z": drp.pseudo_distance}}, drp.timestamp_s)
        transitions = core.state_machine.transitions
        for tr in transitions[self._transitions:]:
            log.write(TRANSITION, "adroc_msgs/Transition", {
                "header": header(tr.time_s), "time_s": tr.time_s,
                "from_state": tr.from_state.value, "to_state": tr.to_state.value,
                "reason": tr.reason}, tr.time_s)
        self._transitions = len(transitions)
        if state != self._last_state:
            self._last_state = state
            log.write(STATE, "std_msgs/String", {"data": state}, t)
        if command != self._last_cmd:
            self._last_cmd = command
            log.write(CMD_VEL, "geometry_msgs/TwistStamped",
                      {"header": header(t, "base_link"), "twist": flu_twist(command)}, t)

    def image(self, t_s: float, image_bgr: Any, quality: int = 80, topic: str = IMAGE) -> None:
        """One camera image (BGR array), JPEG-compressed."""
        from adroc.perception._deps import import_cv2

        cv2 = import_cv2()
        ok, data = cv2.imencode(".jpg", image_bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
        if ok:
            self.log.write(topic, "sensor_msgs/CompressedImage", {
                "header": header(t_s, self.camera_frame), "format": "jpeg",
                "data": data.tobytes()}, t_s)


class RecordingAdroc(Adroc):
    """:class:`~adroc.core.adroc.Adroc`, recording each ``observe`` and ``step`` call."""

    def __init__(self, config: AdrocConfig, recorder: CoreRecorder) -> None:
        super().__init__(config)
        self._recorder = recorder

    def observe(self, frame: PerceptionFrame, received_s: float | None = None) -> bool:
        """Record the frame (with its arrival time), then observe it."""
        self._recorder.frame(frame, received_s)
        return super().observe(frame, received_s)

    def step(self, t: float) -> Command:
        """Step, then record the call and its result."""
        command = super().step(t)
        self._recorder.step(t, command, self)
        return command
