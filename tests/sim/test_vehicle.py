"""The Vehicle API, the steady-state helpers, the scripted push and the profile loader."""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adroc.errors import ConfigError, InputError
from adroc.sim.vehicle.dynamics import rotation_body_to_ned
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import (
    VehicleProfile,
    load_vehicle_profile,
    profile_names,
    steady_surge_speed_m_s,
    steady_yaw_rate_rad_s,
    vehicle_profile_from_dict,
)
from adroc.types import Command

LOCO = load_vehicle_profile("loco")
BLUEROV2 = load_vehicle_profile("bluerov2")


def loco_data() -> dict[str, Any]:
    text = resources.files("adroc.sim").joinpath("profiles", "vehicles", "loco.toml").read_text(
        "utf-8")
    return tomllib.loads(text)


def hold(vehicle: Vehicle, cmd: Command, seconds: float) -> None:
    vehicle.set_command(cmd)
    for _ in range(round(seconds / vehicle.dt_s)):
        vehicle.step()


# --- profiles ---------------------------------------------------------------------------


def test_packaged_profiles_load_by_name() -> None:
    assert {"loco", "bluerov2"} <= set(profile_names())
    assert len(LOCO.thrusters) == 3
    assert len(BLUEROV2.thrusters) == 6


def test_loco_profile_carries_the_published_figures() -> None:
    assert LOCO.mass_kg == 13.2
    assert LOCO.inertia_kg_m2 == (0.15, 0.66, 0.53)
    assert LOCO.quadratic_damping == (20.6, 49.8, 96.0, 0.41, 4.4, 8.5)
    assert LOCO.added_mass == (0.0,) * 6
    assert LOCO.weight_n == LOCO.buoyancy_n == pytest.approx(13.2 * 9.81)  # neutral
    assert LOCO.camera_position_m == (0.29, 0.0, 0.0)
    assert LOCO.camera_rpy_deg == (0.0, 0.0, 0.0)
    assert [t.max_forward_n for t in LOCO.thrusters] == [23.15] * 3


def test_bluerov2_profile_carries_wu_2018_figures() -> None:
    assert (BLUEROV2.mass_kg, BLUEROV2.weight_n, BLUEROV2.buoyancy_n) == (11.5, 112.8, 114.8)
    assert BLUEROV2.cg_m == (0.0, 0.0, 0.02)
    assert BLUEROV2.added_mass == (5.5, 12.7, 14.57, 0.12, 0.12, 0.12)
    assert BLUEROV2.linear_damping == (4.03, 6.22, 5.18, 0.07, 0.07, 0.07)


def test_profile_loads_from_a_path(tmp_path: Path) -> None:
    source = resources.files("adroc.sim").joinpath("profiles", "vehicles", "loco.toml").read_text(
        "utf-8")
    path = tmp_path / "mine.toml"
    path.write_text(source.replace('name = "loco"', 'name = "mine"'), encoding="utf-8")
    assert load_vehicle_profile(path).name == "mine"
    assert load_vehicle_profile(str(path)).name == "mine"


def test_unknown_profile_name_lists_the_available_ones() -> None:
    with pytest.raises(ConfigError, match="unknown vehicle profile 'nautilus'.*bluerov2.*loco"):
        load_vehicle_profile("nautilus")


def test_missing_or_unparsable_profile_file_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read vehicle profile.*nope.toml"):
        load_vehicle_profile(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("mass_kg = = 3\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="cannot parse vehicle profile.*bad.toml"):
        load_vehicle_profile(bad)


def test_unknown_profile_key_is_named_with_its_value() -> None:
    data = loco_data()
    data["mass_lb"] = 29
    with pytest.raises(ConfigError, match="unknown profile key 'mass_lb' \\(value 29\\)"):
        vehicle_profile_from_dict(data)


def test_unknown_thruster_key_is_named_with_its_value() -> None:
    data = loco_data()
    data["thrusters"][1]["rpm"] = 3000
    with pytest.raises(ConfigError, match="thrusters\\[1\\].rpm \\(value 3000\\)"):
        vehicle_profile_from_dict(data)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("mass_kg", -1.0, "mass_kg must be > 0, got -1.0"),
        ("mass_kg", "heavy", "mass_kg must be a finite number, got 'heavy'"),
        (
            "inertia_kg_m2",
            [0.1, 0.2],
            "inertia_kg_m2 must be a list of 3 numbers, got \\[0.1, 0.2\\]",
        ),
        ("quadratic_damping", [1, 2, 3, 4, 5, -6], "quadratic_damping must be >= 0, got -6"),
        ("weight_n", 0.0, "weight_n must be > 0, got 0.0"),
        ("mixer_saturation", "soft", "mixer_saturation must be 'scale' or 'clip', got 'soft'"),
        ("camera_rpy_deg", [0, math.nan, 0], "camera_rpy_deg must be a finite number, got nan"),
        ("thrusters", [], "thrusters must be a non-empty list"),
    ],
)
def test_bad_profile_value_is_named_with_its_value(key: str, value: object, message: str) -> None:
    data = loco_data()
    data[key] = value
    with pytest.raises(ConfigError, match=message):
        vehicle_profile_from_dict(data)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("max_forward_n", 0, "thruster 'rear_port'.max_forward_n must be > 0, got 0"),
        ("time_constant_s", -0.1, "time_constant_s must be >= 0, got -0.1"),
        ("mixing", [1, 1], "mixing must be a list of 3 numbers"),
        ("failed", "yes", "failed must be true or false, got 'yes'"),
    ],
)
def test_bad_thruster_value_is_named_with_its_value(key: str, value: object, message: str) -> None:
    data = loco_data()
    data["thrusters"][0][key] = value
    with pytest.raises(ConfigError, match=message):
        vehicle_profile_from_dict(data)


def test_missing_keys_are_named() -> None:
    data = loco_data()
    del data["thrusters"][2]["direction"]
    with pytest.raises(ConfigError, match="thrusters\\[2\\] is missing direction"):
        vehicle_profile_from_dict(data)
    data = loco_data()
    del data["mass_kg"]
    with pytest.raises(ConfigError, match="missing mass_kg"):
        vehicle_profile_from_dict(data)


def test_inertia_too_small_for_the_cg_offset_is_rejected() -> None:
    data = loco_data()
    data["cg_m"] = [0.0, 0.0, 0.5]  # m z_g^2 = 3.3 kg m^2 > I_x = 0.15
    with pytest.raises(ConfigError, match="inertia about the centre of gravity must be positive"):
        vehicle_profile_from_dict(data)


_JUNK = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=4),
    st.lists(st.floats(-2, 2), max_size=7),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
)


@settings(max_examples=200, deadline=None)
@given(key=st.sampled_from(sorted(loco_data())), thruster_key=st.sampled_from(
    ["name", "position_m", "direction", "max_forward_n", "max_reverse_n", "time_constant_s",
     "mixing", "failed"]), junk=_JUNK, in_thruster=st.booleans())
def test_any_corrupted_profile_loads_or_raises_config_error(
    key: str, thruster_key: str, junk: object, in_thruster: bool
) -> None:
    data = copy.deepcopy(loco_data())
    if in_thruster:
        data["thrusters"][0][thruster_key] = junk
    else:
        data[key] = junk
    try:
        profile = vehicle_profile_from_dict(data)
    except ConfigError:
        return
    Vehicle(profile).step()  # whatever loads must also run


# --- the vehicle ------------------------------------------------------------------------


def test_step_longer_than_20_ms_is_rejected() -> None:
    with pytest.raises(ConfigError, match="dt_s must be in \\(0.0, 0.02\\], got 0.05"):
        Vehicle(LOCO, 0.05)


def test_reset_rejects_a_pose_of_the_wrong_length() -> None:
    with pytest.raises(InputError, match="eta must be 6 finite numbers"):
        Vehicle(LOCO).reset([0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="nu must be 6 finite numbers"):
        Vehicle(LOCO).reset([0.0] * 6, [0.0] * 5 + [math.inf])


def test_reset_places_the_vehicle_and_zeroes_clock_thrust_and_command() -> None:
    vehicle = Vehicle(LOCO)
    hold(vehicle, Command(0.5, 0.2, 0.1), 1.0)
    assert vehicle.time_s == pytest.approx(1.0)
    vehicle.reset([1, 2, 3, 0, 0, 1.5], [0.1, 0, 0, 0, 0, 0])
    assert vehicle.time_s == 0.0
    assert vehicle.command == Command.zero()
    assert np.all(vehicle.thrust_n == 0.0)
    assert vehicle.eta == pytest.approx([1, 2, 3, 0, 0, 1.5])
    assert vehicle.nu == pytest.approx([0.1, 0, 0, 0, 0, 0])
    vehicle.eta[0] = 99.0  # a copy: the vehicle is unchanged
    assert vehicle.eta[0] == 1.0


def test_clock_advances_in_whole_steps() -> None:
    vehicle = Vehicle(LOCO, 0.01)
    for _ in range(3000):
        vehicle.step()
    assert vehicle.time_s == 30.0


def test_camera_pose_follows_the_body_and_its_mount() -> None:
    vehicle = Vehicle(LOCO)
    vehicle.reset([1.0, 2.0, 3.0, 0.0, 0.0, math.pi / 2])  # facing east
    position, rotation = vehicle.camera_pose()
    assert position == pytest.approx([1.0, 2.29, 3.0])
    assert rotation == pytest.approx(rotation_body_to_ned(0.0, 0.0, math.pi / 2))
    data = loco_data()
    data["camera_rpy_deg"] = [0.0, -10.0, 0.0]  # tilted 10 deg down
    tilted = Vehicle(vehicle_profile_from_dict(data))
    _, rotation = tilted.camera_pose()
    forward = rotation @ np.array([1.0, 0.0, 0.0])
    assert forward == pytest.approx([math.cos(math.radians(10)), 0.0, math.sin(math.radians(10))])


def test_steady_surge_speed_matches_the_closed_form_and_the_simulation() -> None:
    assert steady_surge_speed_m_s(LOCO, 1.0) == pytest.approx(math.sqrt(46.3 / 20.6))  # 1.499
    assert steady_surge_speed_m_s(LOCO, 0.6) == pytest.approx(math.sqrt(0.6 * 46.3 / 20.6))
    assert steady_surge_speed_m_s(LOCO, -0.6) == pytest.approx(-steady_surge_speed_m_s(LOCO, 0.6))
    assert steady_surge_speed_m_s(LOCO, 0.0) == 0.0
    # BlueROV2: linear + quadratic, 4 x 50 N x cos 45 deg = 141.4 N at full command.
    thrust = 0.6 * 4 * 50 * math.cos(math.pi / 4)
    expected = (-4.03 + math.sqrt(4.03**2 + 4 * 18.18 * thrust)) / (2 * 18.18)
    assert steady_surge_speed_m_s(BLUEROV2, 0.6) == pytest.approx(expected)
    vehicle = Vehicle(dataclasses.replace(LOCO, cg_m=(0.0, 0.0, 0.0)))  # closed form: CG on CB
    hold(vehicle, Command(surge=0.6), 30.0)
    assert vehicle.nu[0] == pytest.approx(steady_surge_speed_m_s(LOCO, 0.6), rel=1e-9)


def test_steady_yaw_rate_matches_the_simulation() -> None:
    # Exact for LoCO; BlueROV2's asymmetric T200s (+50/-40 N) also make it creep forward
    # while it turns, and the coupling moves the rate by 0.11 % (measured).
    for profile, rel in ((LOCO, 1e-9), (BLUEROV2, 5e-3)):
        vehicle = Vehicle(profile)
        hold(vehicle, Command(yaw=0.5), 20.0)
        assert vehicle.nu[5] == pytest.approx(steady_yaw_rate_rad_s(profile, 0.5), rel=rel)
    assert steady_yaw_rate_rad_s(LOCO, -1.0) == pytest.approx(-0.77054, rel=1e-4)


@pytest.mark.parametrize("profile", [LOCO, BLUEROV2], ids=["loco", "bluerov2"])
@pytest.mark.parametrize("angle_deg", [20.0, -40.0])
def test_push_turns_a_vehicle_at_rest_by_the_angle_and_leaves_it_at_rest(
    profile: VehicleProfile, angle_deg: float
) -> None:
    # Measured: within 0.004 deg of the angle at the end of a 1 s push, |r| < 1e-3 rad/s
    # (LoCO then coasts on by < 0.4 deg in 10 s: quadratic drag stops it slowly).
    vehicle = Vehicle(profile)
    vehicle.push_yaw(math.radians(angle_deg), duration_s=1.0)
    for _ in range(50):
        vehicle.step()
    assert math.degrees(vehicle.eta[5]) == pytest.approx(angle_deg, abs=0.01)
    assert abs(vehicle.nu[5]) < 2e-3
    vehicle.step()
    assert vehicle.wrench_n[5] == 0.0  # the push is over


def test_push_is_resisted_by_a_vehicle_that_holds_its_heading() -> None:
    vehicle = Vehicle(LOCO)
    vehicle.push_yaw(math.radians(30.0))
    vehicle.set_command(Command(yaw=-1.0))  # thrusters fight the push
    for _ in range(50):
        vehicle.step()
    assert vehicle.eta[5] < math.radians(30.0) - 0.1





def test_bundled_vehicle_profiles_are_listed_without_the_water_profiles() -> None:
    from adroc.sim.vehicle.profile import profile_names

    assert profile_names() == ["bluerov2", "loco"]
    with pytest.raises(ConfigError, match="available: bluerov2, loco$"):
        load_vehicle_profile("water_clear")


def test_the_float_camera_position_equals_the_camera_pose() -> None:
    vehicle = Vehicle(LOCO)
    vehicle.reset([1.0, 2.0, 3.0, 0.2, -0.3, 1.1])
    pos, _ = vehicle.camera_pose()
    assert vehicle.camera_position_ned() == pytest.approx(tuple(pos), abs=1e-12)
