"""The pinhole camera: projection by hand, field-of-view edges, behind-camera points, mounts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adroc.errors import ConfigError, InputError
from adroc.sim.camera import CAMERA_TO_BODY, Camera, camera_to_ned

LOOK_NORTH = camera_to_ned(np.eye(3))  # body FRD aligned with NED: camera looks north


def yaw(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def pitch(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_default_camera_is_80_degrees_across_640_by_480() -> None:
    cam = Camera.from_hfov()
    assert (cam.width_px, cam.height_px) == (640, 480)
    assert cam.focal_length_px == pytest.approx(320.0 / math.tan(math.radians(40.0)))
    assert math.degrees(cam.hfov_rad) == pytest.approx(80.0)
    assert Camera() == cam


def test_sensor_and_focal_length_give_the_focal_length_in_pixels() -> None:
    cam = Camera.from_sensor(
        sensor_width_mm=6.17, focal_length_mm=4.0, width_px=1920, height_px=1080
    )
    assert cam.focal_length_px == pytest.approx(4.0 / 6.17 * 1920)
    assert cam.hfov_rad == pytest.approx(2.0 * math.atan(6.17 / 2.0 / 4.0))


def test_camera_axes_map_onto_the_body_axes() -> None:
    # Camera z (optical axis) is body x (forward), camera x (right) body y, camera y (down) body z.
    assert CAMERA_TO_BODY @ np.array([0.0, 0.0, 1.0]) == pytest.approx([1.0, 0.0, 0.0])
    assert CAMERA_TO_BODY @ np.array([1.0, 0.0, 0.0]) == pytest.approx([0.0, 1.0, 0.0])
    assert CAMERA_TO_BODY @ np.array([0.0, 1.0, 0.0]) == pytest.approx([0.0, 0.0, 1.0])
    assert np.linalg.det(CAMERA_TO_BODY) == pytest.approx(1.0)


def test_a_known_point_projects_where_the_hand_calculation_says() -> None:
    cam = Camera.from_hfov()
    f = cam.focal_length_px
    origin = np.array([1.0, 2.0, 3.0])
    # 4 m north (ahead), 1 m east (right), 0.5 m up (negative down).
    point = origin + np.array([[4.0, 1.0, -0.5]])
    uv, depth = cam.project(point, origin, LOOK_NORTH)
    assert depth[0] == pytest.approx(4.0)
    assert uv[0, 0] == pytest.approx(320.0 + f * 1.0 / 4.0)
    assert uv[0, 1] == pytest.approx(240.0 + f * -0.5 / 4.0)


def test_a_vehicle_turned_east_sees_an_eastern_point_at_the_image_centre() -> None:
    cam = Camera.from_hfov()
    uv, depth = cam.project(
        np.array([[0.0, 7.0, 0.0]]), np.zeros(3), camera_to_ned(yaw(math.pi / 2))
    )
    assert uv[0] == pytest.approx([320.0, 240.0])
    assert depth[0] == pytest.approx(7.0)


def test_a_camera_mounted_30_degrees_down_centres_a_point_30_degrees_below() -> None:
    cam = Camera.from_hfov()
    r = camera_to_ned(np.eye(3), r_mount=pitch(math.radians(-30.0)))
    point = 5.0 * np.array([[math.cos(math.radians(30.0)), 0.0, math.sin(math.radians(30.0))]])
    uv, _ = cam.project(point, np.zeros(3), r)
    assert uv[0] == pytest.approx([320.0, 240.0])


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_a_point_at_half_the_horizontal_fov_projects_onto_the_image_edge(side: float) -> None:
    cam = Camera.from_hfov(80.0, 640, 480)
    a = side * math.radians(40.0)
    uv, depth = cam.project(
        np.array([[3.0 * math.cos(a), 3.0 * math.sin(a), 0.0]]), np.zeros(3), LOOK_NORTH
    )
    assert uv[0, 0] == pytest.approx(640.0 if side > 0 else 0.0, abs=1e-9)
    assert cam.in_view(uv, depth)[0]


def test_a_point_at_half_the_vertical_fov_projects_onto_the_bottom_edge() -> None:
    cam = Camera.from_hfov()
    a = 0.5 * cam.vfov_rad
    uv, depth = cam.project(np.array([[math.cos(a), 0.0, math.sin(a)]]), np.zeros(3), LOOK_NORTH)
    assert uv[0, 1] == pytest.approx(480.0)
    assert cam.in_view(uv, depth)[0]


def test_points_just_outside_the_fov_are_not_in_view() -> None:
    cam = Camera.from_hfov()
    a = math.radians(40.01)
    pts = np.array([[math.cos(a), math.sin(a), 0.0], [math.cos(a), -math.sin(a), 0.0]])
    uv, depth = cam.project(pts, np.zeros(3), LOOK_NORTH)
    assert not cam.in_view(uv, depth).any()


def test_points_behind_the_camera_are_flagged_and_have_no_pixel() -> None:
    cam = Camera.from_hfov()
    pts = np.array([[-2.0, 0.0, 0.0], [0.01, 0.0, 0.0], [2.0, 0.0, 0.0]])
    uv, depth = cam.project(pts, np.zeros(3), LOOK_NORTH)
    assert depth == pytest.approx([-2.0, 0.01, 2.0])
    assert cam.is_behind(depth).tolist() == [True, True, False]
    assert np.isnan(uv[:2]).all()
    assert cam.in_view(uv, depth).tolist() == [False, False, True]


def test_bad_camera_figures_raise_config_errors_naming_them() -> None:
    with pytest.raises(ConfigError, match="width_px"):
        Camera(width_px=0)
    with pytest.raises(ConfigError, match="hfov_deg"):
        Camera.from_hfov(180.0)
    with pytest.raises(ConfigError, match="focal_length_mm"):
        Camera.from_sensor(6.0, -1.0)


def test_points_of_the_wrong_shape_raise_an_input_error() -> None:
    with pytest.raises(InputError, match="shape"):
        Camera().project(np.zeros(3), np.zeros(3), LOOK_NORTH)
