"""The 6-DOF dynamics against closed forms, conservation laws and itself."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from adroc.sim.vehicle import dynamics
from adroc.sim.vehicle import kernel as VK
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import VehicleProfile, load_vehicle_profile
from adroc.types import Command

LOCO = load_vehicle_profile("loco")
# LoCO's thrust and drag with the centre of gravity on the centre of buoyancy: the pure
# quadratic-drag vehicle the closed forms describe (the bundled profile adds a 2 cm righting
# offset, which only changes transients and attitude).
LOCO_QD = dataclasses.replace(LOCO, cg_m=(0.0, 0.0, 0.0))
BLUEROV2 = load_vehicle_profile("bluerov2")
LOCO_MAX_N = 23.15
LOCO_ARM_M = 0.109
TILTED = (0.0, 0.0, 0.0, 0.1, 0.05, 0.3)
CURRENT = (0.2, -0.1, 0.05)


def run(
    profile: VehicleProfile,
    seconds: float,
    cmd: Command | None = None,
    *,
    dt_s: float = 0.02,
    eta: tuple[float, ...] = (0.0,) * 6,
    nu: tuple[float, ...] | None = None,
    current: tuple[float, float, float] = (0.0, 0.0, 0.0),
    plain: bool = False,
) -> Vehicle:
    """``plain``: step with the plain-Python kernel (what NUMBA_DISABLE_JIT=1 runs)."""
    vehicle = Vehicle(profile, dt_s)
    vehicle.reset(eta, nu)
    vehicle.set_command(cmd or Command.zero())
    a = vehicle.kernel_arrays
    for _ in range(round(seconds / dt_s)):
        if plain:
            VK.vehicle_step(a, *current, dt_s)
        else:
            vehicle.step(current)
    return vehicle


def state(vehicle: Vehicle) -> np.ndarray:
    return np.concatenate([vehicle.eta, vehicle.nu])


@pytest.mark.parametrize("command", [1.0, 0.6])
def test_terminal_surge_speed_is_sqrt_of_thrust_over_quadratic_drag(command: float) -> None:
    # LoCO: two rear thrusters, quadratic surge drag only: u = sqrt(T / X_u|u|).
    expected = math.sqrt(2 * LOCO_MAX_N * command / 20.6)  # 1.4992 m/s at 1.0, 1.1613 at 0.6
    vehicle = run(LOCO_QD, 30.0, Command(surge=command))
    assert vehicle.nu[0] == pytest.approx(expected, rel=1e-9)
    assert np.abs(vehicle.nu[1:]).max() < 1e-12
    assert np.abs(vehicle.eta[1:]).max() < 1e-12


def test_neutrally_buoyant_vehicle_at_rest_stays_put_for_ten_seconds() -> None:
    # Tolerance 1e-12 m and rad: with W = B and r_g = r_b every derivative is exactly zero.
    vehicle = run(LOCO_QD, 10.0, eta=(1.0, -2.0, 3.0, 0.1, -0.2, 0.5))
    assert vehicle.eta == pytest.approx([1.0, -2.0, 3.0, 0.1, -0.2, 0.5], abs=1e-12)
    assert np.abs(vehicle.nu).max() < 1e-12


@pytest.mark.parametrize("command", [1.0, 0.5])
def test_turn_in_place_rate_matches_the_torque_over_drag_balance(command: float) -> None:
    # N = 2 * 0.109 m * 23.15 N * c = 8.5 r^2  ->  r = 0.7705 rad/s (44 deg/s) at c = 1.
    expected = math.sqrt(2 * LOCO_ARM_M * LOCO_MAX_N * command / 8.5)
    vehicle = run(LOCO, 10.0, Command(yaw=command))
    assert vehicle.nu[5] == pytest.approx(expected, rel=1e-9)
    assert np.abs(vehicle.eta[:3]).max() < 1e-12  # a pure couple: no translation


def test_surge_decays_as_the_quadratic_drag_closed_form_without_thrust_or_current() -> None:
    # m u' = -d u|u|  ->  u(t) = u0 / (1 + d u0 t / m).
    u0 = 1.2
    vehicle = run(LOCO_QD, 10.0, nu=(u0, 0, 0, 0, 0, 0))
    expected = u0 / (1 + 20.6 * u0 * 10.0 / 13.2)
    assert vehicle.nu[0] == pytest.approx(expected, rel=1e-8)


def test_every_velocity_decays_without_thrust_or_current() -> None:
    nu0 = np.array([0.5, -0.3, 0.2, 0.4, -0.3, 0.6])
    for profile in (LOCO, BLUEROV2):
        vehicle = Vehicle(profile)
        vehicle.reset((0.0,) * 6, nu0)
        previous = np.abs(nu0).sum()
        for _ in range(5):
            for _ in range(100):
                vehicle.step()
            now = np.abs(vehicle.nu).sum()
            assert now < previous
            previous = now
        # Linear damping (BlueROV2) decays faster than quadratic alone (LoCO) at low speed.
        assert previous < (0.15 if profile is BLUEROV2 else 0.4) * np.abs(nu0).sum()


def test_rk4_converges_when_the_step_is_halved() -> None:
    # A 10 s manoeuvre with all three command axes, lagged thrust and a current, from a
    # tilted start.  Measured: halving dt from 0.02 s to 0.01 s changes the final state by
    # 6.7e-7 (LoCO, with its 2 cm CG offset) and 6.0e-6 (BlueROV2), and the change shrinks by
    # ~11x and ~20x again from 0.01 s to 0.005 s (fourth order, less where quadratic drag
    # crosses zero).
    cmd = Command(0.6, 0.3, 0.2)
    for profile, bound in ((LOCO, 1e-6), (BLUEROV2, 1e-5)):
        coarse, fine, finer = (
            state(run(profile, 10.0, cmd, dt_s=dt, eta=TILTED, current=CURRENT))
            for dt in (0.02, 0.01, 0.005)
        )
        change = np.abs(coarse - fine).max()
        assert change < bound
        assert np.abs(fine - finer).max() < change / 8


def test_vehicle_without_thrust_drifts_to_the_current_velocity() -> None:
    # Relative velocity decays by quadratic drag: u_r(t) = c / (1 + d c t / m).
    c = 0.3
    vehicle = run(LOCO_QD, 60.0, current=(c, 0.0, 0.0))
    expected_u = c - c / (1 + 20.6 * c * 60.0 / 13.2)  # 0.2897 m/s
    assert vehicle.nu[0] == pytest.approx(expected_u, rel=1e-6)
    # BlueROV2 (linear damping too): its NED velocity over ground matches the current while
    # the Munk moment turns it and its 2 N of buoyancy lift it.
    vehicle = run(BLUEROV2, 60.0, current=(0.2, -0.1, 0.0))
    r = dynamics.rotation_body_to_ned(*vehicle.eta[3:])
    assert (r @ vehicle.nu[:3])[:2] == pytest.approx([0.2, -0.1], abs=2e-3)


def test_vehicle_moving_with_the_current_while_turning_keeps_drifting_with_it() -> None:
    # Zero velocity through the water and a yaw rate: over ground it moves at v_c in NED
    # however much it turns (the current is fixed in NED, not in the body).
    current = (0.25, -0.15, 0.0)
    yaw0 = 0.4
    nu_c = dynamics.rotation_body_to_ned(0.0, 0.0, yaw0).T @ np.array(current)
    vehicle = run(LOCO, 10.0, eta=(0, 0, 0, 0, 0, yaw0), nu=(*nu_c, 0, 0, 2.0), current=current)
    assert vehicle.eta[5] > yaw0 + 0.3  # it has turned
    # Measured: 3.6e-5 m off after 10 s at dt 0.02 s (RK4 error of the fast initial turn,
    # shrinking 20x per halving of dt).
    assert vehicle.eta[:2] == pytest.approx([2.5, -1.5], abs=1e-4)


def test_kinetic_energy_is_conserved_without_damping_or_restoring_forces() -> None:
    # nu^T C(nu) nu = 0 for the skew-symmetric C_RB and C_A: T = nu^T M nu / 2 is constant.
    # With added mass and a CG offset (so M is not diagonal).  Measured drift: 8e-9 in 10 s.
    rg = (0.03, -0.02, 0.05)
    free = dataclasses.replace(
        BLUEROV2,
        linear_damping=(0.0,) * 6,
        quadratic_damping=(0.0,) * 6,
        buoyancy_n=BLUEROV2.weight_n,
        cg_m=rg,
        cb_m=rg,
    )
    nu0 = np.array([0.3, -0.2, 0.1, 0.5, -0.4, 0.8])
    vehicle = run(free, 10.0, eta=(0, 0, 0, 0.2, -0.1, 0.5), nu=tuple(nu0))
    m = free.mass_matrix
    assert 0.5 * vehicle.nu @ m @ vehicle.nu == pytest.approx(0.5 * nu0 @ m @ nu0, rel=1e-7)
    assert not vehicle.pitch_limited


def test_energy_with_restoring_forces_is_conserved_without_damping() -> None:
    # W = B, r_g below r_b: potential V = W * R[2, :] . (r_b - r_g), T + V constant.
    free = dataclasses.replace(
        BLUEROV2,
        linear_damping=(0.0,) * 6,
        quadratic_damping=(0.0,) * 6,
        buoyancy_n=BLUEROV2.weight_n,
    )
    m = free.mass_matrix
    offset = np.array(free.cb_m) - np.array(free.cg_m)

    def energy(v: Vehicle) -> float:
        r = dynamics.rotation_body_to_ned(*v.eta[3:])
        return float(0.5 * v.nu @ m @ v.nu + free.weight_n * r[2] @ offset)

    vehicle = Vehicle(free)
    vehicle.reset((0, 0, 0, 0.6, -0.3, 0), (0.1, 0, 0, 0.2, 0.1, 0.3))
    e0 = energy(vehicle)
    for _ in range(500):
        vehicle.step()
    assert energy(vehicle) == pytest.approx(e0, abs=1e-6 * abs(e0) + 1e-9)


def test_bluerov2_restoring_moment_rights_a_rolled_and_pitched_vehicle() -> None:
    vehicle = run(BLUEROV2, 20.0, eta=(0, 0, 0, math.radians(30), math.radians(-20), 0))
    assert abs(vehicle.eta[3]) < math.radians(1.0)
    assert abs(vehicle.eta[4]) < math.radians(1.0)
    # The first step accelerates roll back towards level.
    vehicle = run(BLUEROV2, 0.02, eta=(0, 0, 0, math.radians(30), 0, 0))
    assert vehicle.nu[3] < 0


def test_positively_buoyant_bluerov2_rises_at_its_heave_terminal_speed() -> None:
    # B - W = 2 N = 5.18 w + 36.99 w^2 (heave terminal speed, upward).
    vehicle = run(BLUEROV2, 30.0)
    expected = (-5.18 + math.sqrt(5.18**2 + 4 * 36.99 * 2.0)) / (2 * 36.99)  # 0.170 m/s
    assert -vehicle.nu[2] == pytest.approx(expected, rel=1e-6)


def test_pitch_guard_holds_pitch_inside_89_degrees_and_reports_it() -> None:
    vehicle = run(LOCO, 10.0, Command(pitch=1.0))
    assert vehicle.pitch_limited
    assert vehicle.eta[4] == pytest.approx(dynamics.PITCH_LIMIT_RAD)
    assert np.isfinite(state(vehicle)).all()
    assert not run(LOCO, 1.0, Command(pitch=0.1)).pitch_limited


@pytest.mark.skipif(not dynamics.NUMBA_AVAILABLE, reason="numba is not installed")
def test_numba_and_python_kernels_give_the_same_trajectory() -> None:
    for profile in (LOCO, BLUEROV2):
        a, b = (
            state(run(profile, 5.0, Command(0.6, 0.3, 0.2), eta=TILTED, current=CURRENT,
                      plain=plain))
            for plain in (False, True)
        )
        assert np.abs(a - b).max() < 1e-12


def test_two_runs_with_the_same_inputs_are_identical() -> None:
    def trajectory() -> np.ndarray:
        vehicle = Vehicle(BLUEROV2)
        vehicle.reset((0, 0, 0, 0.1, 0, 0))
        rows = []
        for k in range(300):
            vehicle.set_command(Command(math.sin(0.05 * k), math.cos(0.03 * k), 0.3))
            vehicle.step((0.1, 0.05, 0.0))
            rows.append(state(vehicle))
        return np.array(rows)

    assert np.array_equal(trajectory(), trajectory())


def test_derivative_matches_the_matrix_form_of_the_model() -> None:
    # Recompute M^-1 (tau - C nu - D nu - g) with explicit matrices at a generic state.
    p = BLUEROV2
    eta = np.array([1.0, 2.0, 3.0, 0.3, -0.2, 0.7])
    nu = np.array([0.4, -0.3, 0.2, 0.5, -0.6, 0.7])
    tau = np.array([3.0, -2.0, 1.0, 0.2, -0.1, 0.3])
    out = [0.0] * 12
    dynamics.derivative([*eta, *nu], list(tau), 0.0, 0.0, 0.0, list(p.parameters()), out)

    def skew(a: np.ndarray) -> np.ndarray:
        return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])

    v, w = nu[:3], nu[3:]
    rg, rb = np.array(p.cg_m), np.array(p.cb_m)
    inertia, added = np.diag(p.inertia_kg_m2), np.diag(p.added_mass)
    c_rb = np.block(
        [
            [p.mass_kg * skew(w), -p.mass_kg * skew(w) @ skew(rg)],
            [p.mass_kg * skew(rg) @ skew(w), -skew(inertia @ w)],
        ]
    )
    a1, a2 = added[:3, :3] @ v, added[3:, 3:] @ w
    c_a = np.block([[np.zeros((3, 3)), -skew(a1)], [-skew(a1), -skew(a2)]])
    d = np.diag(p.linear_damping) + np.diag(p.quadratic_damping) * np.abs(nu)
    r = dynamics.rotation_body_to_ned(*eta[3:])
    f_g = r.T @ np.array([0, 0, p.weight_n])
    f_b = -r.T @ np.array([0, 0, p.buoyancy_n])
    g = -np.concatenate([f_g + f_b, np.cross(rg, f_g) + np.cross(rb, f_b)])
    expected = np.linalg.solve(p.mass_matrix, tau - (c_rb + c_a) @ nu - d @ nu - g)
    assert out[6:] == pytest.approx(expected, abs=1e-12)
    assert out[:3] == pytest.approx(r @ v, abs=1e-12)


def test_loco_rights_itself_from_a_roll_with_its_centre_of_gravity_below_buoyancy() -> None:
    vehicle = run(LOCO, 30.0, eta=(0.0, 0.0, 2.0, 0.5, 0.0, 0.0))
    assert abs(vehicle.eta[3]) < math.radians(10.0)


def test_loco_at_rest_and_level_stays_put() -> None:
    vehicle = run(LOCO, 10.0, eta=(1.0, -2.0, 3.0, 0.0, 0.0, 0.5))
    assert vehicle.eta == pytest.approx([1.0, -2.0, 3.0, 0.0, 0.0, 0.5], abs=1e-12)
