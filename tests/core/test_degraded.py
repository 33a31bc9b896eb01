"""controller.degraded: a failed rear thruster found from commands and bearing; a zig-zag."""

from __future__ import annotations

import math

import pytest
from conftest import drp_at

from adroc.config import ControllerConfig, DegradedConfig, PIDConfig, load_preset
from adroc.core.controller import ApproachController
from adroc.core.degraded import PORT_FAILED, STARBOARD_FAILED, ThrusterFaultDetector, ZigZag
from adroc.errors import ConfigError
from adroc.types import Command

ON = DegradedConfig(enabled=True)


def feed(detector: ThrusterFaultDetector, command: Command, rate: float, e0: float = 0.0,
         seconds: float = 3.0) -> int:
    """Bearing moving at ``rate`` [image widths/s] under a constant command, at 10 Hz."""
    side = 0
    for k in range(int(seconds * 10) + 1):
        t = 0.1 * k
        side = detector.update(e0 + rate * t, t, command, t)
    return side


def test_forward_thrust_that_turns_the_diver_right_means_the_port_thruster_failed():
    # surge 0.5, yaw +0.1: healthy, the diver moves left; port failed, right (0.4 forward)
    assert feed(ThrusterFaultDetector(ON), Command(0.5, 0.1, 0.0), +0.2) == PORT_FAILED


def test_forward_thrust_that_turns_the_diver_left_means_the_starboard_thruster_failed():
    assert feed(ThrusterFaultDetector(ON), Command(0.5, -0.1, 0.0), -0.2) == STARBOARD_FAILED


def test_a_healthy_vehicle_turning_as_commanded_is_not_taken_as_failed():
    detector = ThrusterFaultDetector(ON)
    assert feed(detector, Command(0.5, 0.1, 0.0), -0.2) == 0  # yaw +: the diver moves left
    assert feed(ThrusterFaultDetector(ON), Command(0.5, 0.0, 0.0), 0.0) == 0  # straight
    assert detector.evidence_s == {PORT_FAILED: 0.0, STARBOARD_FAILED: 0.0}


def test_a_turn_the_healthy_vehicle_would_make_as_well_is_no_evidence():
    # yaw -0.3 with surge 0.1: both healthy and port-failed (0.4 forward, nose to port)
    # move the diver right, so the bearing tells nothing
    assert feed(ThrusterFaultDetector(ON), Command(0.1, -0.3, 0.0), +0.3) == 0


def test_a_bearing_rate_faster_than_one_thruster_can_turn_is_a_push_not_evidence():
    # 0.9 widths/s at a 0.4 setpoint: over 0.9 sqrt(0.4) = 0.57, the one-thruster ceiling
    assert feed(ThrusterFaultDetector(ON), Command(0.5, 0.1, 0.0), +0.9) == 0


def test_the_latch_survives_a_reset_and_is_withdrawn_only_explicitly():
    detector = ThrusterFaultDetector(ON)
    feed(detector, Command(0.5, 0.1, 0.0), +0.2)
    detector.reset()
    assert detector.failed_side == PORT_FAILED
    detector.withdraw(9.0)
    assert detector.failed_side == 0
    assert [what for _, what in detector.events] == ["port failed", "withdrawn"]
    assert detector.events[1][0] == 9.0
    detector.withdraw(10.0)  # nothing latched: nothing to withdraw, nothing logged
    assert len(detector.events) == 2


def zigzag_run(command_of, seconds: float = 45.0) -> tuple[float, float]:
    """The simulated LoCO with its rear-port thruster dead, 9 m from a point; true bearing.

    ``command_of(error_yaw, t)`` gives the command.  Returns the closest distance [m] and
    the largest |error_yaw| seen (image widths; the camera's half view is 0.5).
    """
    from adroc.sim.vehicle.model import Vehicle
    from adroc.sim.vehicle.profile import load_vehicle_profile

    vehicle = Vehicle(load_vehicle_profile("loco"))
    vehicle.reset([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    vehicle.fail_thruster(0)
    target, hfov = (9.0, 2.0), math.radians(64.0)
    closest, widest, t = math.inf, 0.0, 0.0
    while t < seconds:
        x, y, psi = vehicle.eta[0], vehicle.eta[1], vehicle.eta[5]
        bearing = (math.atan2(target[1] - y, target[0] - x) - psi + math.pi) % (2 * math.pi)
        error = (bearing - math.pi) / hfov
        closest = min(closest, math.hypot(target[0] - x, target[1] - y))
        widest = max(widest, abs(error))
        if closest < 1.5:
            break
        vehicle.set_command(command_of(error, t))
        vehicle.step()
        t += 0.02
    return closest, widest


def test_the_zigzag_closes_on_the_diver_with_one_rear_thruster():
    zigzag = ZigZag(ON, speed_cap=0.6)
    closest, widest = zigzag_run(
        lambda e, t: zigzag.command(PORT_FAILED, e, surge=0.6, pitch=0.0, t=t))
    assert closest < 1.5  # 9.2 m closed within 45 s
    assert widest < 0.45  # the diver never left the view


def test_without_the_zigzag_the_one_thruster_vehicle_circles():
    # what the healthy controller's surge alone does: a 1.8 m circle, never nearer than ~5 m
    closest, widest = zigzag_run(lambda e, t: Command(0.6, 0.0, 0.0))
    assert closest > 4.0
    assert widest > 0.5


def test_every_zigzag_pulse_is_finite_and_within_the_speed_cap():
    zigzag = ZigZag(ON, speed_cap=0.3)
    for k in range(200):
        e = 0.4 * math.sin(0.3 * k)
        for surge in (-1.0, -0.2, 0.0, 0.05, 0.3, 1.0):
            cmd = zigzag.command(PORT_FAILED, e, surge, 0.1, 0.1 * k)
            assert math.isfinite(cmd.surge) and abs(cmd.surge) <= 0.3
            assert cmd.yaw == 0.0 and cmd.pitch == 0.1


def test_the_controller_switches_to_the_zigzag_once_detected():
    config = ControllerConfig(min_samples=1, degraded=ON, yaw=PIDConfig(kp=0.3))
    controller = ApproachController(config)
    controller.enable(True)
    e = 0.0
    for k in range(40):  # port failed: the bearing moves at 0.5 widths/s per unit of surge - yaw
        t = 0.1 * k
        cmd = controller.update(drp_at(t, ex=e, pd=0.01), t)
        e = min(e + 0.5 * (cmd.surge - cmd.yaw) * 0.1, 0.45)
    assert controller.fault_detector is not None
    assert controller.fault_detector.failed_side == PORT_FAILED
    assert cmd.yaw == 0.0 and 0.0 < abs(cmd.surge) <= config.speed_cap


def test_the_zigzag_is_withdrawn_when_the_bearing_does_not_turn():
    controller = ApproachController(ControllerConfig(min_samples=1, degraded=ON))
    controller.enable(True)
    detector = controller.fault_detector
    assert detector is not None
    feed(detector, Command(0.5, 0.1, 0.0), +0.2)
    assert detector.failed_side == PORT_FAILED
    for k in range(60):  # a healthy vehicle: pure surge does not move the bearing
        t = 10.0 + 0.1 * k
        controller.update(drp_at(t, ex=0.1, pd=0.5), t)
    assert detector.failed_side == 0


def test_degraded_is_off_by_default_and_in_the_papers_presets():
    for name in ("paper", "released-code"):
        assert not load_preset(name).controller.degraded.enabled
    assert load_preset("adroc-plus").controller.degraded.enabled
    assert ApproachController(ControllerConfig()).fault_detector is None


@pytest.mark.parametrize(("key", "value", "match"), [
    ("enabled", 1, "controller.degraded.enabled"),
    ("tau_s", 0.0, "controller.degraded.tau_s"),
    ("min_bearing_rate", float("nan"), "controller.degraded.min_bearing_rate"),
    ("switch_error", 0.5, "controller.degraded.switch_error"),
    ("recover_error", 0.04, "recover_error must be > switch_error"),
    ("weak_ratio", 1.5, "controller.degraded.weak_ratio"),
    ("detect_s", -1.0, "controller.degraded.detect_s"),
])
def test_bad_degraded_values_are_config_errors(key, value, match):
    with pytest.raises(ConfigError, match=match):
        DegradedConfig(**{key: value})
