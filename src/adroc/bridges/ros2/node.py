"""The ``adroc`` ROS 2 node: images in, ``cmd_vel`` out, ADROC in between.

Threads: the executor runs the image callback (convert, queue), the control
timer, the diagnostics timer, the services and the parameter callback; the
perception worker (:mod:`adroc.bridges.ros2.worker`) runs the detector and
pose estimator.  The core sits behind :class:`~adroc.bridges.ros2.driver.CoreDriver`'s
lock and runs on the node's clock (``use_sim_time`` honoured), gated by the
stamps of the frames it has seen.  Topics, services and parameters are listed
in README.md, section "ROS 2".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from adroc._optional import require
from adroc.bridges.ros2 import convert
from adroc.bridges.ros2.driver import CoreDriver, Mode, Tick
from adroc.bridges.ros2.params import ParamSpec, config_from_values, parameter_specs, with_values
from adroc.bridges.ros2.vehicle import CommandFeed
from adroc.bridges.ros2.worker import PerceptionWorker
from adroc.config import AdrocConfig
from adroc.core.adroc import Adroc
from adroc.errors import AdrocError, ConfigError
from adroc.perception.base import Image
from adroc.replay.pipeline import FrameResult, Pipeline
from adroc.types import DRP, Command, PerceptionFrame

require("rclpy", "ros2", "ROS 2 (rclpy)")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from geometry_msgs.msg import PointStamped, Twist  # noqa: E402
from rcl_interfaces.msg import (  # noqa: E402
    FloatingPointRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import ParameterException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import (  # noqa: E402
    DurabilityPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import CompressedImage  # noqa: E402
from sensor_msgs.msg import Image as ImageMsg  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

_TYPES = {
    "double": ParameterType.PARAMETER_DOUBLE,
    "integer": ParameterType.PARAMETER_INTEGER,
    "bool": ParameterType.PARAMETER_BOOL,
    "string": ParameterType.PARAMETER_STRING,
}


@dataclass(frozen=True)
class Backends:
    """The perception backends after ``setup()``, and their rates (as ``adroc video`` has them)."""

    detector: Any
    pose: Any
    detector_rate_hz: float
    pose_rate_hz: float


FrameHook = Callable[[float, Image, FrameResult, PerceptionFrame, list[Tick], str], None]
"""Called on the perception thread after each image (the recorder): stamp, image, result,
the frame handed to the core, the controller ticks that ran, the node's state string."""


def descriptor(spec: ParamSpec) -> Any:
    """The ``ParameterDescriptor`` of a configuration parameter."""
    d = ParameterDescriptor(name=spec.name, type=_TYPES[spec.kind], description=spec.description,
                            read_only=spec.read_only)
    if spec.choices:
        d.additional_constraints = f"one of: {', '.join(spec.choices)}"
    if spec.range is not None:
        d.floating_point_range = [FloatingPointRange(from_value=spec.range[0],
                                                     to_value=spec.range[1], step=0.0)]
    return d


class AdrocNode(Node):
    """ADROC as the ROS 2 node ``adroc``; see the module docstring.

    Parameters
    ----------
    config
        The starting configuration (``--preset``/``--config``); parameter overrides
        (a params YAML) are laid over it.
    make_backends
        Builds and sets up the perception backends from the final configuration
        (after the parameter overrides); called once.
    compressed
        Subscribe to ``image`` as sensor_msgs/CompressedImage instead of Image.
    frame_hook
        Optional per-image callback (the MCAP recorder's images).
    core_factory
        Builds each core (the recorder's recording core with ``--record``).
    """

    def __init__(
        self,
        config: AdrocConfig,
        make_backends: Callable[[AdrocConfig], Backends],
        *,
        compressed: bool = False,
        frame_hook: FrameHook | None = None,
        core_factory: Callable[[AdrocConfig], Adroc] = Adroc,
    ) -> None:
        super().__init__("adroc")
        self._specs = {s.name: s for s in parameter_specs(config)}
        for spec in self._specs.values():
            try:
                self.declare_parameter(spec.name, spec.value, descriptor(spec))
            except ParameterException as exc:  # an override of the wrong type or out of range
                raise ConfigError(f"parameter {spec.name}: {exc}") from exc
        config = config_from_values({n: self.get_parameter(n).value for n in self._specs})
        ro = ParameterDescriptor(read_only=True)
        watchdog = ParameterDescriptor(read_only=True, description=(
            "no image through perception into the core for longer than this [s, node clock]: "
            "zero command, state STALE, diagnostics ERROR"))
        self.watchdog_timeout_s = float(
            self.declare_parameter("watchdog_timeout_s", 0.5, watchdog).value)
        queue_size = int(self.declare_parameter("queue_size", 30, ro).value)
        reliable = bool(self.declare_parameter("image_reliable", False, ro).value)
        self.camera_frame = str(self.declare_parameter("camera_frame", "camera").value)
        if not (math.isfinite(self.watchdog_timeout_s) and self.watchdog_timeout_s > 0):
            raise ConfigError(f"watchdog_timeout_s must be > 0, got {self.watchdog_timeout_s!r}")
        if queue_size < 1:
            raise ConfigError(f"queue_size must be >= 1, got {queue_size!r}")
        self.driver = CoreDriver(config, self.watchdog_timeout_s, core_factory)
        self._backends = make_backends(config)
        self._frame_hook = frame_hook
        self._last_state = ""
        self._last_drp: Any = None
        self.conversion_errors = 0
        self.feed = CommandFeed()
        """Every command published on cmd_vel, and the frames the core took (``--mavlink``)."""
        self.add_on_set_parameters_callback(self._on_set_parameters)

        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.cmd_pub = self.create_publisher(Twist, "cmd_vel", 10)
        self.state_pub = self.create_publisher(String, "~/state", latched)
        self.drp_pub = self.create_publisher(PointStamped, "~/drp", 10)
        self.debug_pub = self.create_publisher(ImageMsg, "~/debug_image", 1)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        image_qos = QoSProfile(depth=queue_size, reliability=ReliabilityPolicy.RELIABLE) \
            if reliable else qos_profile_sensor_data
        if compressed:
            self.create_subscription(CompressedImage, "image", self._on_compressed, image_qos)
        else:
            self.create_subscription(ImageMsg, "image", self._on_image, image_qos)
        self.create_service(Trigger, "~/start", self._srv(lambda: self.driver.start(self._now())))
        self.create_service(Trigger, "~/stop", self._srv(self.driver.stop))
        self.create_service(Trigger, "~/reset", self._srv(lambda: self.driver.reset(self._now())))
        self.worker = PerceptionWorker(self._make_pipeline, self._on_result, queue_size)
        self.create_timer(1.0 / config.controller.rate_hz, self._on_control_timer)
        self.create_timer(1.0, self._publish_diagnostics)
        self._publish_state(self._now())

    # -- helpers --------------------------------------------------------------------------
    def _now(self) -> float:
        sec, nanosec = self.get_clock().now().seconds_nanoseconds()
        return convert.stamp_to_s(sec, nanosec)

    def _make_pipeline(self) -> Pipeline:
        b = self._backends
        return Pipeline(self.driver.config, b.detector, b.pose, detector_rate_hz=b.detector_rate_hz,
                        pose_rate_hz=b.pose_rate_hz)

    def _srv(self, action: Callable[[], tuple[bool, str]]) -> Callable[[Any, Any], Any]:
        def handle(request: Any, response: Any) -> Any:
            with self.driver.lock:
                response.success, response.message = action()
                self.worker.renew()
                self._publish_state(self._now())
                if not self.driver.running:
                    self._publish_command(Command.zero())
            self.get_logger().info(f"{response.message}")
            return response

        return handle

    @property
    def backends(self) -> Backends:
        """The perception backends (the caller shuts them down)."""
        return self._backends

    def close(self) -> None:
        """Stop the perception thread (call before ``destroy_node``)."""
        self.worker.close()

    # -- input ----------------------------------------------------------------------------
    def _on_image(self, msg: Any) -> None:
        try:
            rgb = convert.image_to_rgb(msg.encoding, msg.height, msg.width, msg.step,
                                       bytes(msg.data), msg.is_bigendian)
        except AdrocError as exc:
            self._conversion_failed(exc)
            return
        self._submit(msg.header.stamp, rgb)

    def _on_compressed(self, msg: Any) -> None:
        try:
            rgb = convert.compressed_to_rgb(bytes(msg.data))
        except AdrocError as exc:
            self._conversion_failed(exc)
            return
        self._submit(msg.header.stamp, rgb)

    def _submit(self, stamp: Any, rgb: Image) -> None:
        self.worker.submit(convert.stamp_to_s(stamp.sec, stamp.nanosec), rgb, self._now())

    def _conversion_failed(self, exc: Exception) -> None:
        self.conversion_errors += 1
        self.worker.count_error("image_conversion")
        self.get_logger().warning(f"image dropped: {exc}", throttle_duration_sec=5.0)

    # -- perception thread ----------------------------------------------------------------
    def _on_result(self, stamp_s: float, image: Image, result: FrameResult,
                   arrived_s: float) -> None:
        h, w = image.shape[:2]
        frame = PerceptionFrame(stamp_s, w, h, result.boxes, result.shoulders)
        now = self._now()
        with self.driver.lock:
            if self.driver.observe(frame, arrived_s):
                self.feed.frame()
            ticks = self.driver.advance(now)
            self._publish_ticks(ticks)
            state = self._publish_state(now)
            self._publish_drp()
            if self._frame_hook is not None:
                self._frame_hook(stamp_s, image, result, frame, ticks, state)
            command = self.driver.adroc.command if self.driver.running else Command.zero()
            drp = self.driver.adroc.last_drp  # the DRP the node's core uses, as published
        if self.debug_pub.get_subscription_count() > 0:
            self._publish_debug(stamp_s, image, result, command, drp)

    def _publish_debug(self, stamp_s: float, image: Image, result: FrameResult,
                       command: Command, drp: DRP | None) -> None:
        from adroc.perception.images import rgb_to_bgr
        from adroc.viz.video import draw_overlay

        core = self.driver.adroc
        out = draw_overlay(rgb_to_bgr(image), drp=drp, box=result.last_box,
                           shoulders=result.last_shoulders, state=core.state, command=command,
                           timestamp_s=stamp_s)
        msg = ImageMsg()
        msg.header.stamp.sec, msg.header.stamp.nanosec = convert.s_to_stamp(stamp_s)
        msg.header.frame_id = self.camera_frame
        msg.height, msg.width = out.shape[:2]
        msg.encoding, msg.step = "bgr8", 3 * out.shape[1]
        msg.data = out.tobytes()
        self.debug_pub.publish(msg)

    # -- executor thread: control timer ---------------------------------------------------
    def _on_control_timer(self) -> None:
        now = self._now()
        with self.driver.lock:
            if self.driver.mode(now) in (Mode.IDLE, Mode.STALE):
                self._publish_command(Command.zero())
            else:
                self._publish_ticks(self.driver.advance(now))
                self._publish_drp()
            self._publish_state(now)

    def _publish_ticks(self, ticks: list[Tick]) -> None:
        newest = self.driver.newest_frame_s
        for tick in ticks:
            # Ticks that ran in a gap of the images (the watchdog's business) are not sent when
            # the images return: they are older than the watchdog timeout, counted in the
            # images' own time (whatever their time base).
            if newest - tick.time_s <= self.watchdog_timeout_s:
                self._publish_command(tick.command)

    def _publish_command(self, command: Command) -> None:
        """The one place cmd_vel is published: the Twist, and the feed the vehicle link reads."""
        self.cmd_pub.publish(convert.twist_msg(command))
        self.feed.published(command)

    def _publish_state(self, now: float) -> str:
        state = self.driver.mode(now)
        if state != self._last_state:
            self._last_state = state
            self.state_pub.publish(String(data=state))
            if state == Mode.STALE:
                self.get_logger().error(f"no image for over {self.watchdog_timeout_s:g} s: "
                                        "commanding zero")
        return state

    def _publish_drp(self) -> None:
        drp = self.driver.last_drp
        if drp is None or drp is self._last_drp:
            return
        self._last_drp = drp
        msg = PointStamped()
        msg.header.stamp.sec, msg.header.stamp.nanosec = convert.s_to_stamp(drp.timestamp_s)
        msg.header.frame_id = self.camera_frame
        msg.point.x, msg.point.y, msg.point.z = convert.drp_fields(drp)
        self.drp_pub.publish(msg)

    # -- diagnostics ----------------------------------------------------------------------
    def _publish_diagnostics(self) -> None:
        from adroc.bridges.ros2.diagnostics import diagnostic_statuses

        now = self._now()
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        for level, name, message, values in diagnostic_statuses(self.driver, self.worker, now):
            status = DiagnosticStatus(level=bytes([level]), name=name, message=message,
                                      hardware_id="adroc")
            status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
            array.status.append(status)
        self.diag_pub.publish(array)

    # -- parameters -----------------------------------------------------------------------
    def _on_set_parameters(self, params: list[Parameter[Any]]) -> Any:
        changes = {p.name: p.value for p in params if p.name in self._specs}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            config = with_values(self.driver.config, changes)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        when = self.driver.set_config(config)
        self.get_logger().info(f"parameters {', '.join(sorted(changes))} set; {when}")
        return SetParametersResult(successful=True, reason=when)
