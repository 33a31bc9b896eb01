"""A pinhole camera for the simulator, and the fixed camera-to-body rotation.

Frames
------
* World: NED (x north, y east, z down) [m].
* Body: FRD (x forward, y right, z down), as in ``adroc.sim.vehicle.model``.
* Camera: x right, y down, z forward along the optical axis [m].
* Image: pixels, origin at the top-left corner of the image, u to the right,
  v down.  The image spans ``[0, width_px] x [0, height_px]`` in continuous
  coordinates, and the principal point is its centre, so a point at exactly
  half the horizontal field of view projects onto the left or right edge.

The optical axis is the vehicle's body x axis: :data:`CAMERA_TO_BODY` maps
camera axes onto body axes, and ``R_cam_to_ned = R_body_to_ned @ R_mount @
CAMERA_TO_BODY`` (:func:`camera_to_ned`), with ``R_mount`` a small fixed mount
rotation (identity for a camera looking straight ahead).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from adroc._validate import check_positive
from adroc.core.calibration import focal_length_px
from adroc.errors import ConfigError, InputError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

CAMERA_TO_BODY: FloatArray = np.array(
    [
        [0.0, 0.0, 1.0],  # body x (forward) = camera z (optical axis)
        [1.0, 0.0, 0.0],  # body y (right)   = camera x (right)
        [0.0, 1.0, 0.0],  # body z (down)    = camera y (down)
    ]
)
"""Rotation taking camera-frame vectors (x right, y down, z forward) to body FRD."""
CAMERA_TO_BODY.setflags(write=False)

DEFAULT_HFOV_DEG = 80.0
"""Horizontal field of view of LoCO's cameras as simulated by its authors (docs/sources.md#loco)."""
WATER_REFRACTIVE_INDEX = 1.333
"""Refractive index of fresh water (pool) relative to air, visible light."""
DEFAULT_WIDTH_PX = 640
"""Image width [px].  Assumption: LoCO's image size is not public; 640x480 is a common
VGA stream and the size the perception figures were measured at (docs/sources.md#camera)."""
DEFAULT_HEIGHT_PX = 480
"""Image height [px] (assumption, see :data:`DEFAULT_WIDTH_PX`)."""


def camera_to_ned(r_body_to_ned: FloatArray, r_mount: FloatArray | None = None) -> FloatArray:
    """Camera-to-NED rotation: ``R_body_to_ned @ R_mount @ CAMERA_TO_BODY``.

    Parameters
    ----------
    r_body_to_ned
        (3, 3) rotation of the vehicle body (FRD) into NED.
    r_mount
        (3, 3) fixed rotation of the camera mount in the body frame; None for a
        camera looking along the body x axis.
    """
    r = np.asarray(r_body_to_ned, dtype=np.float64)
    if r_mount is not None:
        r = r @ np.asarray(r_mount, dtype=np.float64)
    return r @ CAMERA_TO_BODY


@dataclass(frozen=True, slots=True)
class Camera:
    """A distortion-free pinhole camera with square pixels and a centred principal point.

    Build it with :meth:`from_hfov` or :meth:`from_sensor`.
    """

    width_px: int = DEFAULT_WIDTH_PX
    height_px: int = DEFAULT_HEIGHT_PX
    focal_length_px: float = 0.5 * DEFAULT_WIDTH_PX / math.tan(math.radians(0.5 * DEFAULT_HFOV_DEG))
    """Focal length [px]; the default gives 80 degrees across 640 px (381.4 px)."""
    near_m: float = 0.05
    """Points closer than this along the optical axis count as not in front [m]."""

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise ConfigError(f"camera.{name} must be a positive integer, got {value!r}")
        check_positive(self.focal_length_px, "camera.focal_length_px")
        check_positive(self.near_m, "camera.near_m")

    @classmethod
    def from_hfov(
        cls,
        hfov_deg: float = DEFAULT_HFOV_DEG,
        width_px: int = DEFAULT_WIDTH_PX,
        height_px: int = DEFAULT_HEIGHT_PX,
    ) -> Camera:
        """A camera of horizontal field of view ``hfov_deg`` [deg] and the given resolution."""
        check_positive(hfov_deg, "camera.hfov_deg")
        if hfov_deg >= 180.0:
            raise ConfigError(f"camera.hfov_deg must be < 180, got {hfov_deg!r}")
        return cls(width_px, height_px, focal_length_px(math.radians(hfov_deg), width_px))

    @classmethod
    def behind_flat_port(
        cls,
        hfov_in_air_deg: float = DEFAULT_HFOV_DEG,
        width_px: int = DEFAULT_WIDTH_PX,
        height_px: int = DEFAULT_HEIGHT_PX,
        refractive_index: float = WATER_REFRACTIVE_INDEX,
    ) -> Camera:
        """A camera of in-air FOV ``hfov_in_air_deg`` looking into water through a flat port.

        Refraction at a flat port lengthens the paraxial focal length by the
        water's refractive index (Snell's law, small angles), so an 80° lens sees
        about 64° in water and things look 1.33× larger.  Distortion towards the
        edges (sin θ_water = sin θ_air / n) is not modelled.
        """
        check_positive(refractive_index, "camera.refractive_index")
        air = cls.from_hfov(hfov_in_air_deg, width_px, height_px)
        return cls(width_px, height_px, air.focal_length_px * refractive_index, air.near_m)

    @classmethod
    def from_sensor(
        cls,
        sensor_width_mm: float,
        focal_length_mm: float,
        width_px: int = DEFAULT_WIDTH_PX,
        height_px: int = DEFAULT_HEIGHT_PX,
    ) -> Camera:
        """A camera from its sensor width and lens focal length [mm]."""
        check_positive(sensor_width_mm, "camera.sensor_width_mm")
        check_positive(focal_length_mm, "camera.focal_length_mm")
        return cls(width_px, height_px, focal_length_mm / sensor_width_mm * width_px)

    @property
    def cx_px(self) -> float:
        """Principal point, u [px]."""
        return 0.5 * self.width_px

    @property
    def cy_px(self) -> float:
        """Principal point, v [px]."""
        return 0.5 * self.height_px

    @property
    def hfov_rad(self) -> float:
        """Horizontal field of view [rad]."""
        return 2.0 * math.atan(0.5 * self.width_px / self.focal_length_px)

    @property
    def vfov_rad(self) -> float:
        """Vertical field of view [rad]."""
        return 2.0 * math.atan(0.5 * self.height_px / self.focal_length_px)

    def to_camera_frame(
        self, points_ned: FloatArray, cam_pos_ned: FloatArray, r_cam_to_ned: FloatArray
    ) -> FloatArray:
        """Express NED points (N, 3) in the camera frame (x right, y down, z forward) [m]."""
        pts = np.asarray(points_ned, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InputError(f"points_ned must have shape (N, 3), got {pts.shape!r}")
        # p_cam = R^T (p - c), row-wise: (p - c) @ R.
        result: FloatArray = (pts - cam_pos_ned) @ r_cam_to_ned
        return result

    def project_camera(self, points_cam: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Project camera-frame points (N, 3).

        Returns
        -------
        uv
            (N, 2) pixel coordinates; NaN for points not in front of the camera
            (depth below ``near_m``).
        depth_m
            (N,) depth along the optical axis [m]; negative behind the camera.
        """
        depth = points_cam[:, 2]
        safe = np.where(depth >= self.near_m, depth, np.nan)
        uv = points_cam[:, :2] * (self.focal_length_px / safe)[:, None]
        uv[:, 0] += 0.5 * self.width_px
        uv[:, 1] += 0.5 * self.height_px
        return uv, depth.copy()

    def project(
        self, points_ned: FloatArray, cam_pos_ned: FloatArray, r_cam_to_ned: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Project NED points (N, 3) seen from a camera at ``cam_pos_ned`` [m].

        ``r_cam_to_ned`` (3, 3) rotates camera-frame vectors into NED.  Returns
        ``(uv (N, 2) [px], depth_m (N,))`` as :meth:`project_camera`.
        """
        return self.project_camera(self.to_camera_frame(points_ned, cam_pos_ned, r_cam_to_ned))

    def is_behind(self, depth_m: FloatArray) -> BoolArray:
        """True for points not in front of the camera (depth below ``near_m``)."""
        result: BoolArray = ~(np.asarray(depth_m) >= self.near_m)
        return result

    def in_view(self, uv: FloatArray, depth_m: FloatArray) -> BoolArray:
        """True for points in front of the camera whose projection is inside the image.

        The image edges are inclusive: ``0 <= u <= width_px``, ``0 <= v <= height_px``.
        """
        u = uv[:, 0]
        v = uv[:, 1]
        result: BoolArray = (
            (np.asarray(depth_m) >= self.near_m)
            & (u >= 0.0)
            & (u <= self.width_px)
            & (v >= 0.0)
            & (v <= self.height_px)
        )
        return result
