from __future__ import annotations

import pytest
from conftest import drp_at

from adroc.config import ControllerConfig, PIDConfig
from adroc.core.controller import ApproachController
from adroc.types import Command


def p_only(speed_cap: float = 0.6, gain: float = 1.0, **kw) -> ControllerConfig:
    kw.setdefault("min_samples", 1)  # output from the first DRP (the default, paper's, waits for 3)
    return ControllerConfig(
        speed_cap=speed_cap,
        surge=PIDConfig(kp=0.5 * gain),
        yaw=PIDConfig(kp=0.8 * gain),
        pitch=PIDConfig(kp=0.7 * gain, sign=-1.0),
        **kw,
    )


def test_commands_follow_the_errors_of_eqs_2_to_4():
    c = ApproachController(p_only())
    c.enable(True)
    cmd = c.update(drp_at(0.0, ex=0.1, ey=0.2, pd=0.5), 0.0)
    assert cmd.surge == pytest.approx(0.5 * 0.5)
    assert cmd.yaw == pytest.approx(0.8 * 0.1)
    assert cmd.pitch == pytest.approx(-0.7 * 0.2)


def test_speed_cap_applies_in_both_directions_on_every_axis():
    c = ApproachController(p_only(speed_cap=0.6, gain=10.0))
    c.enable(True)
    far = c.update(drp_at(0.0, ex=0.5, ey=-0.5, pd=0.01), 0.0)
    assert (far.surge, far.yaw, far.pitch) == (0.6, 0.6, 0.6)
    c.reset()
    close = c.update(drp_at(1.0, ex=-0.5, ey=0.5, pd=10.0), 1.0)
    assert (close.surge, close.yaw, close.pitch) == (-0.6, -0.6, -0.6)


@pytest.mark.parametrize("pd", [0.0, -0.17, -10.0, float("nan"), float("-inf")])
def test_a_pd_that_is_no_distance_gives_zero_and_resets_the_pids(pd: float):
    # PD = ideal distance / distance: <= 0 reads as a diver beyond every distance, and the
    # P term on 1 - PD would surge at the cap towards a diver who may be near.
    c = ApproachController(p_only())
    c.enable(True)
    assert c.update(drp_at(0.0, ex=0.1, pd=0.5), 0.0).surge > 0.0
    cmd = c.update(drp_at(0.1, ex=0.1, pd=pd), 0.1)
    assert cmd == Command.zero()
    assert c.surge.samples == 0  # reset: the next DRP starts the PIDs afresh


def test_an_integer_speed_cap_still_gives_float_axes():
    c = ApproachController(p_only(speed_cap=1, gain=10.0))
    c.enable(True)
    cmd = c.update(drp_at(0.0, ex=0.5, ey=-0.5, pd=0.01), 0.0)
    assert repr(cmd) == "Command(surge=1.0, yaw=1.0, pitch=1.0)"


def test_computes_while_disabled_but_emits_only_when_enabled():
    c = ApproachController(p_only())
    cmd = c.update(drp_at(0.0, pd=0.5), 0.0)
    assert cmd == Command.zero()
    assert c.raw_command.surge == pytest.approx(0.25)
    c.enable(True)
    assert c.update(drp_at(0.1, pd=0.5), 0.1).surge == pytest.approx(0.25)
    c.enable(False)
    assert c.command == Command.zero()


def test_a_stale_or_missing_drp_gives_a_zero_command():
    c = ApproachController(p_only(drp_timeout_s=1.0))
    c.enable(True)
    d = drp_at(0.0, pd=0.5)
    assert c.update(d, 0.5).surge > 0
    assert c.update(d, 1.5) == Command.zero()
    assert c.update(None, 2.0) == Command.zero()


def test_no_output_until_min_samples():
    c = ApproachController(p_only(min_samples=3))
    c.enable(True)
    assert c.update(drp_at(0.0, pd=0.5), 0.0) == Command.zero()
    assert c.update(drp_at(0.1, pd=0.5), 0.1) == Command.zero()
    assert c.update(drp_at(0.2, pd=0.5), 0.2).surge == pytest.approx(0.25)


def test_the_same_drp_twice_holds_the_output_without_a_new_pid_sample():
    c = ApproachController(p_only())
    c.enable(True)
    d = drp_at(0.0, pd=0.5)
    c.update(d, 0.0)
    c.update(d, 0.1)
    assert c.surge.samples == 1
