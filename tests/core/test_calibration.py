from __future__ import annotations

import math

import pytest

from adroc.core import calibration as cal
from adroc.errors import ConfigError


def test_ratio_from_camera_figures_matches_the_worked_example():
    r = cal.target_shoulder_ratio(
        sensor_width_mm=6.17, focal_length_mm=4.0, image_width_px=1920,
        shoulder_width_mm=400, ideal_distance_mm=1500,
    )
    # 4.0 * 400 / (1500 * 6.17) = 1600 / 9255
    assert r == pytest.approx(1600 / 9255)
    assert round(r, 4) == 0.1729


def test_ratio_uses_the_population_default_shoulder_width():
    r = cal.target_shoulder_ratio(sensor_width_mm=6.17, focal_length_mm=4.0,
                                  image_width_px=1920, ideal_distance_mm=1500)
    assert cal.DEFAULT_SHOULDER_WIDTH_MM == 400.0
    assert r == pytest.approx(1600 / 9255)


def test_ratio_from_a_measured_width():
    assert cal.target_shoulder_ratio_from_measurement(128, 640) == pytest.approx(0.2)
    with pytest.raises(ConfigError, match="shoulder_width_px"):
        cal.target_shoulder_ratio_from_measurement(700, 640)
    with pytest.raises(ConfigError, match="image_width_px"):
        cal.target_shoulder_ratio_from_measurement(10, 0)


def test_distance_from_pd_inverts_the_calibration():
    kw = dict(sensor_width_mm=6.17, focal_length_mm=4.0)
    r = cal.target_shoulder_ratio(image_width_px=1920, shoulder_width_mm=400,
                                  ideal_distance_mm=1500, **kw)
    assert cal.distance_from_pd_mm(1.0, r, shoulder_width_mm=400, **kw) == pytest.approx(1500)
    assert cal.distance_from_pd_mm(0.5, r, shoulder_width_mm=400, **kw) == pytest.approx(3000)
    # A narrower diver at the same PD is closer.
    assert cal.distance_from_pd_mm(1.0, r, shoulder_width_mm=330, **kw) == pytest.approx(1237.5)
    assert cal.ideal_distance_mm(r, shoulder_width_mm=400, **kw) == pytest.approx(1500)


def test_focal_length_in_pixels_from_fov():
    assert cal.focal_length_px(math.radians(90), 640) == pytest.approx(320)
    with pytest.raises(ConfigError, match="horizontal_fov_rad"):
        cal.focal_length_px(math.pi, 640)


@pytest.mark.parametrize("name", ["sensor_width_mm", "focal_length_mm", "ideal_distance_mm"])
def test_bad_calibration_inputs_name_the_argument(name):
    kw = dict(sensor_width_mm=6.17, focal_length_mm=4.0, image_width_px=1920,
              ideal_distance_mm=1500.0)
    kw[name] = -1.0
    with pytest.raises(ConfigError, match=name):
        cal.target_shoulder_ratio(**kw)
