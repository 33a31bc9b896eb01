"""Perception profiles (detector, pose, lag): bundled values, the strict loader, response curves.

Also the one resolver all three profile kinds share (:mod:`adroc.sim.profile_files`).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adroc.errors import ConfigError
from adroc.sim import profile_files
from adroc.sim.perception.profile import load_perception_profile
from adroc.sim.vehicle.profile import load_vehicle_profile
from adroc.sim.water import load_water_profile

PROFILE_DIR = resources.files("adroc") / "sim" / "profiles"


def write(tmp_path: Path, text: str, name: str = "p.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_the_bundled_rates_are_the_papers() -> None:
    for name in ("clear", "cloudy"):
        p = load_perception_profile(name)
        assert p.detector.rate_hz == 15.0 and p.pose.rate_hz == 10.0  # paper §V


def test_the_pose_calibration_puts_the_half_way_point_at_5_m_for_040_m_shoulders() -> None:
    pose = load_perception_profile("clear").pose
    f = 320.0 / math.tan(math.radians(40.0)) * 1.333  # default camera: 80 deg behind a flat port
    assert pose.shoulder_width_50_px == pytest.approx(f * 0.40 / 5.0, abs=0.1)


def test_detection_quality_rises_with_size_and_contrast() -> None:
    det = load_perception_profile("clear").detector
    sizes = [det.quality(s, 0.3) for s in (5.0, 10.0, 20.0, 40.0, 80.0)]
    contrasts = [det.quality(40.0, c) for c in (0.005, 0.01, 0.03, 0.1, 0.5)]
    assert sizes == sorted(sizes) and contrasts == sorted(contrasts)
    assert det.quality(20.0, 1.0) == pytest.approx(0.5, abs=0.01)
    assert det.quality(80.0, det.contrast_50) == pytest.approx(0.5, abs=0.01)
    assert det.quality(80.0, 0.0) == 0.0


def test_a_user_profile_on_a_base_overrides_only_what_it_names(tmp_path: Path) -> None:
    path = write(tmp_path, 'base = "clear"\nname = "slow"\n[pose]\nrate_hz = 5.0\n')
    slow, clear = load_perception_profile(path), load_perception_profile("clear")
    assert slow.pose.rate_hz == 5.0 and slow.pose.latency_s == clear.pose.latency_s
    assert slow.detector == clear.detector and slow.lag == clear.lag


def test_a_full_profile_loads_without_a_base(tmp_path: Path) -> None:
    text = (PROFILE_DIR / "perception" / "cloudy.toml").read_text(encoding="utf-8")
    assert load_perception_profile(write(tmp_path, text)) == load_perception_profile("cloudy")


def test_an_unknown_key_is_named_with_its_value(tmp_path: Path) -> None:
    path = write(tmp_path, 'base = "clear"\n[detector]\nrate_hz = 15.0\nframerate = 12\n')
    with pytest.raises(ConfigError, match=r"unknown key detector\.framerate \(value 12\)"):
        load_perception_profile(path)


def test_a_bad_value_is_named_with_its_value(tmp_path: Path) -> None:
    path = write(tmp_path, 'base = "cloudy"\n[pose]\nrate_hz = -10.0\n')
    with pytest.raises(ConfigError, match=r"pose\.rate_hz must be > 0, got -10\.0"):
        load_perception_profile(path)
    path = write(tmp_path, 'base = "cloudy"\n[lag]\nspike_min_s = 0.5\nspike_max_s = 0.1\n',
                 "c.toml")
    with pytest.raises(ConfigError, match=r"lag\.spike_min_s \(0\.5\) must not exceed"):
        load_perception_profile(path)


def test_a_water_file_naming_a_bad_perception_profile_fails_in_the_env() -> None:
    from adroc.sim.env import DiverApproachEnv
    from adroc.sim.scenario import Scenario

    with pytest.raises(ConfigError, match="unknown perception profile 'murk'"):
        load_perception_profile("murk")
    assert DiverApproachEnv(Scenario(pool="cloudy")).perception_profile == (
        load_perception_profile("cloudy"))


def test_one_resolver_serves_all_three_kinds(tmp_path: Path) -> None:
    assert profile_files.bundled_names("vehicle") == ("bluerov2", "loco")
    assert profile_files.bundled_names("water") == ("clear", "cloudy")
    assert profile_files.bundled_names("perception") == ("clear", "cloudy")
    for kind, load in (("vehicle", load_vehicle_profile), ("water", load_water_profile),
                       ("perception", load_perception_profile)):
        with pytest.raises(ConfigError, match=f"unknown {kind} profile 'nope'; available"):
            load("nope")
        with pytest.raises(ConfigError, match=f"cannot read {kind} profile"):
            load(tmp_path / "absent.toml")
    # a vehicle file may start from a bundled vehicle too, as the other kinds do
    path = write(tmp_path, 'base = "loco"\nname = "heavy loco"\nmass_kg = 12.0\n', "v.toml")
    heavy = load_vehicle_profile(path)
    assert heavy.name == "heavy loco" and heavy.mass_kg == 12.0
    assert heavy.thrusters == load_vehicle_profile("loco").thrusters


@settings(max_examples=40, deadline=None)
@given(
    key=st.sampled_from(
        ["drop_probability", "max_probability", "confidence_low", "outlier_probability"]
    ),
    value=st.one_of(
        st.floats(max_value=-1e-9, allow_nan=False, allow_infinity=False),
        st.floats(min_value=1.0 + 1e-9, allow_nan=False, allow_infinity=False),
    ),
)
def test_any_probability_outside_0_1_is_rejected_naming_the_key(key: str, value: float) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.toml"
        path.write_text(f'base = "clear"\n[pose]\n{key} = {value!r}\n', encoding="utf-8")
        with pytest.raises(ConfigError, match=rf"pose\.{key}"):
            load_perception_profile(path)
