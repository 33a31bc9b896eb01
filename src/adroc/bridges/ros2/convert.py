"""Conversions between adroc's value objects and ROS 2 messages, in one place.

The one place where the core's command convention meets REP 103
(https://www.ros.org/reps/rep-0103.html, body frame FLU: x forward, y left,
z up; rotations right-handed about those axes).  See docs/sources.md#ros-2.

================  =============================  ==========================================
core (Command)    meaning                        geometry_msgs/Twist (FLU)
================  =============================  ==========================================
``surge``         + forward                      ``linear.x = +surge``
``yaw``           + turns to starboard (right)   ``angular.z = -yaw``  (+z is yaw to the left)
``pitch``         + raises the bow (nose up)     ``angular.y = -pitch`` (+y rotation dips the
                                                 bow: x turns towards -z)
================  =============================  ==========================================

The other Twist fields are always zero (the vehicle is not commanded in sway,
heave or roll).  Values stay normalised in [-1, 1] (a fraction of the
vehicle's maximum, as the core's), not m/s or rad/s.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from adroc.errors import InputError
from adroc.perception.base import Image
from adroc.replay.flu import FluTwist as FluTwist
from adroc.replay.flu import command_to_flu as command_to_flu
from adroc.replay.flu import flu_to_command as flu_to_command
from adroc.types import DRP, Command


def twist_msg(command: Command) -> Any:
    """A ``geometry_msgs/Twist`` for ``command`` (FLU, see the module docstring)."""
    from geometry_msgs.msg import Twist

    flu = command_to_flu(command)
    msg = Twist()
    msg.linear.x = flu.linear_x
    msg.angular.y = flu.angular_y
    msg.angular.z = flu.angular_z
    return msg


def stamp_to_s(sec: int, nanosec: int) -> float:
    """A ``builtin_interfaces/Time`` as seconds: the nearest float to ``sec + nanosec / 1e9``.

    Computed from the exact integer nanoseconds, so a stamp made from ``i / fps``
    seconds by :func:`s_to_stamp` gives back exactly ``i / fps`` whenever that time
    is a whole number of nanoseconds (and differs by under 1 ns otherwise).
    """
    return (int(sec) * 1_000_000_000 + int(nanosec)) / 1e9


def s_to_stamp(t_s: float) -> tuple[int, int]:
    """Seconds as (sec, nanosec), nanoseconds rounded to the nearest."""
    ns = round(t_s * 1e9)
    return ns // 1_000_000_000, ns % 1_000_000_000


DRP_MAPPING = (
    "geometry_msgs/PointStamped: header.stamp = the DRP's time; header.frame_id = the camera "
    "frame; point.x = target_x [px], point.y = target_y [px] (image, origin top-left, y down); "
    "point.z = pseudo distance (1 = at the ideal distance, > 1 closer)"
)
"""The documented field mapping of ``~/drp``."""


def drp_fields(drp: DRP) -> tuple[float, float, float]:
    """The (x, y, z) of ``~/drp``'s point: target x [px], target y [px], pseudo distance."""
    return (float(drp.target_x_px), float(drp.target_y_px), float(drp.pseudo_distance))


_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "mono16": 1,
             "16UC1": 1, "8UC1": 1, "8UC3": 3}


def image_to_rgb(encoding: str, height: int, width: int, step: int, data: bytes,
                 is_bigendian: int = 0) -> Image:
    """A ``sensor_msgs/Image`` payload as a contiguous RGB uint8 array.

    Raises InputError for an unknown encoding or a payload that does not match
    its stated size.
    """
    from adroc.perception.images import to_rgb

    channels = _CHANNELS.get(encoding)
    if channels is None:
        raise InputError(f"image encoding {encoding!r} is not supported "
                         f"(use one of {', '.join(sorted(_CHANNELS))})")
    wide = encoding in ("mono16", "16UC1")
    itemsize = 2 if wide else 1
    row = width * channels * itemsize
    if height < 1 or width < 1 or step < row or len(data) < step * height:
        raise InputError(f"image {width}x{height} {encoding}: step {step} and {len(data)} bytes "
                         f"do not hold {row} bytes a row")
    dtype = np.dtype(">u2" if is_bigendian else "<u2") if wide else np.dtype(np.uint8)
    buf = np.frombuffer(data, dtype=np.uint8, count=step * height).reshape(height, step)
    pixels = np.ascontiguousarray(buf[:, :row]).view(dtype).reshape(height, width, channels)
    order = "bgr" if encoding.startswith("bgr") else "rgb"
    return to_rgb(pixels.astype(np.uint16) if wide else pixels, order=order)


def compressed_to_rgb(data: bytes) -> Image:
    """A ``sensor_msgs/CompressedImage`` payload (JPEG, PNG) decoded to RGB uint8."""
    from adroc.perception._deps import import_cv2
    from adroc.perception.images import to_rgb

    cv2 = import_cv2()
    image = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR) if data else None
    if image is None:
        raise InputError(f"compressed image of {len(data)} bytes cannot be decoded")
    return to_rgb(image, order="bgr")
