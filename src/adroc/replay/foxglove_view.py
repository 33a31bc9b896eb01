"""``adroc simulate --foxglove``: a simulated run served to Foxglove over its WebSocket.

The run is simulated first (much faster than real time), then streamed in
simulated time, paced at ``speed`` x real time, once a client has subscribed
(or after ``wait_s``).  Channels, in Foxglove's own schemas or JSON:

======================  ============================  ====================================
topic                   schema                        what
======================  ============================  ====================================
/camera/image           foxglove.CompressedImage      the camera view with the DRP overlay
/adroc/drp              JSON                          target x, y [px], pseudo distance
/adroc/state            JSON                          the state machine's state
/adroc/command          JSON                          surge, yaw, pitch (core convention)
/scene                  foxglove.SceneUpdate          vehicle (box) and diver (figure) in 3D
/tf                     foxglove.FrameTransforms      world -> vehicle, world -> diver
======================  ============================  ====================================

The 3D frame ``world`` is ENU (x east, y north, z up); see
:mod:`adroc.replay.sim_mcap` for the conversion from the simulator's NED.
``docs/foxglove/adroc_sim.json`` is a layout with these panels.  The server
listens on 127.0.0.1 only.
"""

from __future__ import annotations

import functools
import math
import threading
import time
from collections.abc import Callable
from typing import Any

from adroc._optional import require
from adroc.replay.sim_mcap import ned_pose, render_view
from adroc.sim.log import LOG_COLUMNS, RunLog, ViewFrame

TOPICS = ("/camera/image", "/adroc/drp", "/adroc/state", "/adroc/command", "/scene", "/tf")
STREAM_PERIOD_S = 0.05
"""Poses, commands, states and DRPs are streamed at 20 Hz of simulated time."""
VEHICLE_SIZE_M = (0.73, 0.35, 0.14)
"""LoCO's envelope, for drawing the 3D box only (docs/sources.md#ros-2)."""

_NUMBER = {"type": "number"}
_SCHEMAS: dict[str, dict[str, Any]] = {
    "/adroc/drp": {"type": "object", "properties": {
        "target_x_px": _NUMBER, "target_y_px": _NUMBER, "pseudo_distance": _NUMBER}},
    "/adroc/state": {"type": "object", "properties": {"state": {"type": "string"}}},
    "/adroc/command": {"type": "object", "properties": {
        "surge": _NUMBER, "yaw": _NUMBER, "pitch": _NUMBER}},
}


def require_sdk() -> Any:
    """The Foxglove SDK, or DependencyNotInstalled naming the extra."""
    return require("foxglove", "foxglove", "the Foxglove SDK (foxglove-sdk)")


def _ns(t_s: float) -> int:
    return max(0, round(t_s * 1e9))


def _scene(stamp: Any) -> Any:
    """The vehicle (LoCO's box) and the diver (four spheres, head to fins) in their frames."""
    from foxglove.messages import (
        Color,
        CubePrimitive,
        Pose,
        Quaternion,
        SceneEntity,
        SceneUpdate,
        SpherePrimitive,
        Vector3,
    )

    still = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)

    def at(z: float) -> Any:
        return Pose(position=Vector3(x=0.0, y=0.0, z=z), orientation=still)

    lx, ly, lz = VEHICLE_SIZE_M
    vehicle = SceneEntity(timestamp=stamp, frame_id="vehicle", id="vehicle", cubes=[
        CubePrimitive(pose=at(0.0), size=Vector3(x=lx, y=ly, z=lz),
                      color=Color(r=1.0, g=0.8, b=0.1, a=1.0))])
    blue = Color(r=0.2, g=0.6, b=1.0, a=1.0)
    diver = SceneEntity(timestamp=stamp, frame_id="diver", id="diver", spheres=[
        SpherePrimitive(pose=at(z), size=Vector3(x=d, y=d, z=d), color=blue)
        for z, d in ((0.75, 0.25), (0.3, 0.45), (-0.3, 0.4), (-0.8, 0.3))])
    return SceneUpdate(entities=[vehicle, diver])


class _Subscriptions:
    """Which channel ids some client subscribes to (the server's listener)."""

    def __init__(self) -> None:
        self.ids: set[int] = set()
        self.lock = threading.Lock()

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self.lock:
            self.ids.add(channel.id)


class FoxgloveView:
    """The server and its channels; :meth:`stream` sends one run."""

    def __init__(self, *, port: int = 8765, name: str = "adroc simulate") -> None:
        fg = require_sdk()
        import foxglove.channels as ch
        from foxglove.websocket import ServerListener

        subs = _Subscriptions()

        class Listener(ServerListener):
            def on_subscribe(self, client: Any, channel: Any) -> None:
                subs.on_subscribe(client, channel)

        self._subs = subs
        self.context = fg.Context()
        self.image = ch.CompressedImageChannel("/camera/image", context=self.context)
        self.scene = ch.SceneUpdateChannel("/scene", context=self.context)
        self.tf = ch.FrameTransformsChannel("/tf", context=self.context)
        self.json = {topic: fg.Channel(topic, schema=schema, context=self.context)
                     for topic, schema in _SCHEMAS.items()}
        self._channel_ids = {self.image.id(), self.scene.id(), self.tf.id(),
                             *(c.id() for c in self.json.values())}
        self.server = fg.start_server(name=name, host="127.0.0.1", port=port,
                                      server_listener=Listener(), context=self.context)

    @property
    def port(self) -> int:
        """The port the server listens on (useful with ``port=0``)."""
        return int(self.server.port)

    def wait_for_subscribers(self, timeout_s: float) -> bool:
        """Wait (wall clock) until every channel has a subscriber; False on timeout."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self._subs.lock:
                if self._channel_ids <= self._subs.ids:
                    return True
            time.sleep(0.05)
        return False

    def stream(self, log: RunLog, image_size_px: tuple[int, int], *, speed: float = 1.0,
               sleep: Callable[[float], None] = time.sleep) -> int:
        """Send the run in ``log`` at ``speed`` x real time; the number of messages sent."""
        events = self._events(log, image_size_px)
        start = time.monotonic()
        t_first = events[0][0] if events else 0.0
        sent = 0
        for t, send in events:
            delay = (t - t_first) / speed - (time.monotonic() - start)
            if delay > 0:
                sleep(delay)
            send()
            sent += 1
        return sent

    def _events(self, log: RunLog, size: tuple[int, int]) -> list[tuple[float, Callable[[], None]]]:
        col = {name: i for i, name in enumerate(LOG_COLUMNS)}
        out: list[tuple[float, Callable[[], None]]] = []
        next_s = -math.inf
        drp: tuple[float, float, float] | None = None
        i_x, i_y, i_pd = col["drp_target_x"], col["drp_target_y"], col["drp_pseudo_distance"]
        for row in log.rows:
            t = float(row[col["time_s"]])
            pd = float(row[i_pd])
            if math.isfinite(pd):  # a DRP made in this tick; it stands until the next
                drp = (float(row[i_x]), float(row[i_y]), pd)
            if t + 1e-9 >= next_s:
                next_s = t + STREAM_PERIOD_S
                out.append((t, functools.partial(self._send_tick, row, col, t, drp)))
        out += [(v.time_s, functools.partial(self._send_view, v, size)) for v in log.view]
        out.sort(key=lambda e: e[0])
        return out

    def _send_tick(self, row: tuple[Any, ...], col: dict[str, int], t: float,
                   drp: tuple[float, float, float] | None) -> None:
        from foxglove.messages import (
            FrameTransform,
            FrameTransforms,
            Quaternion,
            Timestamp,
            Vector3,
        )

        ns = _ns(t)
        stamp = Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

        def num(name: str) -> float:
            return float(row[col[name]])

        poses = {
            "vehicle": ned_pose(num("x_m"), num("y_m"), num("z_m"), num("roll_rad"),
                                num("pitch_rad"), num("yaw_rad")),
            "diver": ned_pose(num("diver_x_m"), num("diver_y_m"), num("diver_z_m"), 0.0, 0.0,
                              num("diver_heading_rad")),
        }
        transforms = [FrameTransform(timestamp=stamp, parent_frame_id="world", child_frame_id=k,
                                     translation=Vector3(**p["position"]),
                                     rotation=Quaternion(**p["orientation"]))
                      for k, p in poses.items()]
        self.tf.log(FrameTransforms(transforms=transforms), log_time=ns)
        self.scene.log(_scene(stamp), log_time=ns)
        state = str(row[col["state"]])
        self.json["/adroc/state"].log({"state": state}, log_time=ns)
        self.json["/adroc/command"].log({"surge": num("cmd_surge"), "yaw": num("cmd_yaw"),
                                         "pitch": num("cmd_pitch")}, log_time=ns)
        if drp is not None:
            self.json["/adroc/drp"].log({"target_x_px": drp[0], "target_y_px": drp[1],
                                         "pseudo_distance": drp[2]}, log_time=ns)

    def _send_view(self, view: ViewFrame, size: tuple[int, int]) -> None:
        from foxglove.messages import CompressedImage, Timestamp

        from adroc.perception._deps import import_cv2

        cv2 = import_cv2()
        ok, data = cv2.imencode(".jpg", render_view(view, *size), [cv2.IMWRITE_JPEG_QUALITY, 80])
        if not ok:  # pragma: no cover - encoding an ordinary image does not fail
            return
        ns = _ns(view.time_s)
        self.image.log(CompressedImage(timestamp=Timestamp(sec=ns // 1_000_000_000,
                                                           nsec=ns % 1_000_000_000),
                                       frame_id="camera", data=data.tobytes(), format="jpeg"),
                       log_time=ns)

    def close(self) -> None:
        """Stop the server."""
        self.server.stop()


def serve_run(log: RunLog | None, image_size_px: tuple[int, int], *, port: int, speed: float,
              wait_s: float) -> int:
    """Serve one run: print the URL, wait for subscribers, stream, stop; messages sent."""
    from adroc.errors import ConfigError

    if not (math.isfinite(speed) and speed > 0):
        raise ConfigError(f"--foxglove-speed must be > 0, got {speed!r}")
    if not 0 <= port <= 65535:
        raise ConfigError(f"--foxglove-port must be in [0, 65535], got {port!r}")
    if log is None:
        return 0
    view = FoxgloveView(port=port)
    try:
        print(f"foxglove: ws://127.0.0.1:{view.port} (Foxglove: Open connection, Foxglove "
              "WebSocket; layout docs/foxglove/adroc_sim.json)", flush=True)
        if not view.wait_for_subscribers(wait_s):
            print(f"foxglove: not every channel was subscribed within {wait_s:g} s; "
                  "streaming anyway", flush=True)
        sent = view.stream(log, image_size_px, speed=speed)
        print(f"foxglove: streamed {sent} ticks and views", flush=True)
        return sent
    finally:
        view.close()
