"""Thrusters, mixer, lag, saturation, failures and the sign conventions of every command axis."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adroc.errors import ConfigError, InputError
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import VehicleProfile, load_vehicle_profile
from adroc.sim.vehicle.thrusters import Mixer, ThrusterSpec, allocation_matrix, lag_coefficients
from adroc.types import Command

LOCO = load_vehicle_profile("loco")
BLUEROV2 = load_vehicle_profile("bluerov2")


def spec(**changes: object) -> ThrusterSpec:
    base: dict[str, object] = {
        "name": "t",
        "position_m": (0.0, 0.0, 0.0),
        "direction": (1.0, 0.0, 0.0),
        "max_forward_n": 10.0,
        "max_reverse_n": 8.0,
        "time_constant_s": 0.1,
        "mixing": (1.0, 0.0, 0.0),
    }
    base.update(changes)
    return ThrusterSpec(**base)  # type: ignore[arg-type]


def driven(profile: VehicleProfile, cmd: Command, seconds: float) -> Vehicle:
    vehicle = Vehicle(profile)
    vehicle.set_command(cmd)
    for _ in range(round(seconds / vehicle.dt_s)):
        vehicle.step()
    return vehicle


def test_lag_step_response_reaches_63_percent_at_the_time_constant() -> None:
    vehicle = Vehicle(LOCO)  # tau = 0.1 s = 5 steps of 0.02 s
    vehicle.set_command(Command(surge=1.0))
    for _ in range(5):
        vehicle.step()
    assert vehicle.time_s == pytest.approx(0.1)
    expected = 23.15 * (1 - math.exp(-1))  # 63.2 %
    assert vehicle.thrust_n[:2] == pytest.approx([expected, expected], rel=1e-12)
    for _ in range(45):
        vehicle.step()
    assert vehicle.thrust_n[:2] == pytest.approx([23.15, 23.15], rel=1e-4)  # e^-10 left


def test_lag_coefficients_are_the_exact_exponentials_and_zero_for_no_lag() -> None:
    assert lag_coefficients(0.15, 0.02) == pytest.approx(
        (math.exp(-0.01 / 0.15), math.exp(-0.02 / 0.15))
    )
    assert lag_coefficients(0.0, 0.02) == (0.0, 0.0)


def test_thruster_without_lag_reaches_its_setpoint_in_one_step() -> None:
    profile = VehicleProfile(
        name="one",
        mass_kg=10.0,
        inertia_kg_m2=(1.0, 1.0, 1.0),
        weight_n=98.1,
        buoyancy_n=98.1,
        thrusters=(spec(time_constant_s=0.0),),
    )
    vehicle = Vehicle(profile)
    vehicle.set_command(Command(surge=0.5))
    vehicle.step()
    assert vehicle.thrust_n == pytest.approx([5.0])


def test_setpoints_map_to_the_forward_and_reverse_maxima() -> None:
    t = spec()
    assert t.force_n(1.0) == 10.0
    assert t.force_n(-1.0) == -8.0
    assert t.force_n(-0.5) == -4.0
    assert t.force_n(3.0) == 10.0  # saturated
    vehicle = driven(BLUEROV2, Command(surge=-1.0), 3.0)
    assert vehicle.thrust_n[:4] == pytest.approx([-40.0] * 4, rel=1e-6)


def test_scale_saturation_keeps_the_ratio_between_axes() -> None:
    mixer = Mixer([(1.0, 1.0, 0.0), (1.0, -1.0, 0.0)], "scale")
    assert mixer.setpoints(Command(surge=1.0, yaw=0.5)) == pytest.approx([1.0, 1 / 3])
    assert mixer.setpoints(Command(surge=0.4, yaw=0.2)) == pytest.approx([0.6, 0.2])


def test_clip_saturation_clips_each_setpoint_on_its_own() -> None:
    mixer = Mixer([(1.0, 1.0, 0.0), (1.0, -1.0, 0.0)], "clip")
    assert mixer.setpoints(Command(surge=1.0, yaw=0.5)) == pytest.approx([1.0, 0.5])
    with pytest.raises(ConfigError, match="mixer_saturation.*'soft'"):
        Mixer([(1.0, 0.0, 0.0)], "soft")  # type: ignore[arg-type]


def test_setpoints_never_leave_the_unit_interval() -> None:
    mixer = Mixer(BLUEROV2.mixing_matrix.tolist(), "scale")
    for s in np.linspace(-1, 1, 5):
        for y in np.linspace(-1, 1, 5):
            for p in np.linspace(-1, 1, 5):
                assert max(abs(v) for v in mixer.setpoints(Command(s, y, p))) <= 1.0 + 1e-12


def test_failed_thruster_gives_no_thrust_and_the_vehicle_turns_away_from_it() -> None:
    vehicle = Vehicle(LOCO)
    vehicle.set_command(Command(surge=1.0))
    for _ in range(50):
        vehicle.step()
    vehicle.fail_thruster(1)  # rear starboard
    assert vehicle.thrust_n[1] == 0.0
    assert vehicle.failed == (False, True, False)
    for _ in range(250):
        vehicle.step()
    assert vehicle.thrust_n[1] == 0.0
    assert vehicle.thrust_n[0] == pytest.approx(23.15)
    assert vehicle.nu[5] > 0.1  # only the port thruster pushes: the nose swings to starboard
    with pytest.raises(InputError, match="thruster index.*7"):
        vehicle.fail_thruster(7)


def test_a_failed_flag_in_the_profile_holds_from_reset() -> None:
    vehicle = Vehicle(LOCO)
    vehicle.fail_thruster(0)
    vehicle.reset((0.0,) * 6)
    assert vehicle.failed == (False, False, False)
    broken = VehicleProfile(
        name="broken",
        mass_kg=10.0,
        inertia_kg_m2=(1.0, 1.0, 1.0),
        weight_n=98.1,
        buoyancy_n=98.1,
        thrusters=(spec(failed=True),),
    )
    assert driven(broken, Command(surge=1.0), 1.0).thrust_n == pytest.approx([0.0])


def test_allocation_column_is_direction_and_moment_arm_cross_direction() -> None:
    t = spec(position_m=(0.2, -0.1, 0.05), direction=(0.0, 3.0, 4.0))
    assert t.direction == pytest.approx((0.0, 0.6, 0.8))  # normalised
    column = allocation_matrix([t])[:, 0]
    assert column[:3] == pytest.approx([0.0, 0.6, 0.8])
    assert column[3:] == pytest.approx(np.cross([0.2, -0.1, 0.05], [0.0, 0.6, 0.8]))
    with pytest.raises(ConfigError, match="direction.*non-zero"):
        spec(direction=(0.0, 0.0, 0.0))


@pytest.mark.parametrize("profile", [LOCO, BLUEROV2], ids=["loco", "bluerov2"])
def test_positive_surge_command_pushes_the_vehicle_forward(profile: VehicleProfile) -> None:
    vehicle = driven(profile, Command(surge=0.5), 2.0)
    assert vehicle.wrench_n[0] > 0
    assert vehicle.nu[0] > 0.3
    assert abs(vehicle.nu[5]) < 1e-9  # and does not turn it


@pytest.mark.parametrize("profile", [LOCO, BLUEROV2], ids=["loco", "bluerov2"])
def test_positive_yaw_command_turns_the_nose_to_starboard(profile: VehicleProfile) -> None:
    vehicle = driven(profile, Command(yaw=0.3), 1.0)
    assert vehicle.wrench_n[5] > 0
    assert vehicle.nu[5] > 0  # r > 0
    assert vehicle.eta[5] > 0  # heading increases: north -> east


def test_positive_pitch_command_raises_the_bow_of_loco() -> None:
    vehicle = driven(LOCO, Command(pitch=0.3), 1.0)
    assert vehicle.wrench_n[4] > 0
    assert vehicle.nu[4] > 0
    assert vehicle.eta[4] > 0  # theta > 0: bow up
    assert vehicle.eta[2] < 0  # the front thruster also lifts it (NED z up is negative)


def test_positive_pitch_command_lifts_bluerov2_which_cannot_pitch() -> None:
    # BlueROV2's vertical thrusters sit at x = 0: its pitch command is mapped to heave (up).
    vehicle = driven(BLUEROV2, Command(pitch=0.5), 3.0)
    assert vehicle.wrench_n[2] < 0
    assert vehicle.nu[2] < -0.2
    assert abs(vehicle.wrench_n[4]) < 1e-12
    assert abs(vehicle.eta[4]) < 1e-9
