"""The 'turn' and 'drift' diver motions of a scenario."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adroc.errors import ConfigError
from adroc.sim.env import TURN_RAD, DiverApproachEnv
from adroc.sim.scenario import Scenario


def _track(scenario: Scenario, times_s):
    env = DiverApproachEnv(scenario)
    env.reset(seed=1)
    out = []
    for t in times_s:
        env.diver.update(t)
        out.append((env.diver.position_ned.copy(), env.diver.heading_rad))
    return out


def test_the_turning_diver_turns_60_degrees_either_way_and_back_in_place():
    s = Scenario(diver_motion="turn", posture_changes=False)
    track = _track(s, np.arange(0.0, 30.0, 0.1))
    offsets = [math.remainder(psi - math.pi, 2 * math.pi) for _, psi in track]
    assert max(offsets) == pytest.approx(TURN_RAD, abs=math.radians(12))  # drift is +-15 deg
    assert min(offsets) == pytest.approx(-TURN_RAD, abs=math.radians(12))
    assert max(np.hypot(p[0], p[1]) for p, _ in track) < 1.0  # in place, drift aside


def test_the_drifting_diver_crosses_sideways_still_facing_the_vehicle():
    s = Scenario(diver_motion="drift", diver_speed_m_s=0.1)
    track = _track(s, [0.0, 20.0, 40.0, 60.0])
    easts = [p[1] for p, _ in track]
    assert easts[1] == pytest.approx(2.0, abs=0.6) and easts[3] == pytest.approx(4.0, abs=0.6)
    for _, psi in track:
        assert abs(math.remainder(psi - math.pi, 2 * math.pi)) < math.radians(20)


def test_an_unknown_motion_names_the_known_ones():
    with pytest.raises(ConfigError, match="'turn', 'drift'"):
        Scenario(diver_motion="spin")
