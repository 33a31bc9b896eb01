"""Per-episode memory is bounded, and the settings that would make it unbounded are refused."""

from __future__ import annotations

import numpy as np
import pytest

from adroc.errors import ConfigError
from adroc.sim.diver.model import Diver, DriftParams
from adroc.sim.scenario import Scenario


@pytest.mark.parametrize(("field", "value"), [
    ("time_limit_s", 1e8),
    ("warmup_s", 1e6),
    ("physics_dt_s", 5e-324),
    ("distance_m", 1e300),
    ("push_delay_s", 1e12),
])
def test_settings_that_would_hang_or_exhaust_memory_are_refused(field, value):
    with pytest.raises(ConfigError, match=f"scenario.{field} must be in"):
        Scenario(**{field: value})


def test_the_papers_settings_are_within_the_ranges():
    Scenario(distance_m=15.0, time_limit_s=120.0, warmup_s=1.0, physics_dt_s=0.02)


def test_a_long_drifting_episode_keeps_a_bounded_buffer_of_random_normals():
    diver = Diver(drift=DriftParams())
    diver.reset(np.random.default_rng(1))
    rows = []
    for t in np.arange(0.0, 3600.0, 5.0):
        diver.update(float(t))
        assert np.isfinite(diver.position_ned).all()  # evaluates the drift up to t
        rows.append(len(diver.normals))
    assert max(rows) <= 8, f"the normals buffer grew to {max(rows)} rows"


def test_dropping_spent_normals_does_not_change_the_motion():
    def path(step_s: float) -> list[float]:
        diver = Diver(drift=DriftParams())
        diver.reset(np.random.default_rng(7))
        out = []
        for t in np.arange(0.0, 900.0, step_s):
            diver.update(float(t))
            out.extend(diver.position_ned.tolist())
        return out[:: int(round(30.0 / step_s)) * 3]  # positions at the common times

    assert path(0.5) == path(30.0)


def test_a_long_episode_keeps_bounded_perception_random_buffers():
    from adroc.sim.env import DiverApproachEnv
    from adroc.types import Command

    env = DiverApproachEnv(Scenario(distance_m=6.0, time_limit_s=3600.0,
                                    max_search_entries=None), truth_in_info=False)
    env.reset(seed=1)
    assert env.perception is not None and env.diver is not None
    sizes = {}
    t = 0.0
    for mark in (300.0, 1500.0):
        while t < mark:
            t, _ = env.advance_until(Command.zero(), t + 10.0, stop_on_frames=False)
        streams = (*env.perception.streams, env.diver.normals)
        sizes[mark] = sum(a.nbytes for a in streams)
    assert sizes[1500.0] <= sizes[300.0] + 64 * 1024, sizes


def test_the_hovering_divers_legs_are_planned_as_time_goes_on_not_for_the_whole_limit():
    from adroc.sim.env import DiverApproachEnv
    from adroc.types import Command

    env = DiverApproachEnv(Scenario(distance_m=6.0, time_limit_s=3600.0,
                                    max_search_entries=None), truth_in_info=False)
    env.reset(seed=3)
    assert env.diver is not None
    at_start = len(env.diver.legs_array)
    env.advance_until(Command.zero(), 100.0, stop_on_frames=False)
    assert at_start <= 70 and len(env.diver.legs_array) <= 70  # of ~570 for the hour


def test_a_script_given_lazily_plans_the_same_legs_as_the_whole_script():
    from adroc.sim.diver.model import Hover, TurnTo

    script = [Hover(1.5 + 0.25 * (i % 7), "arms_open" if i % 3 else "finning")
              for i in range(200)] + [TurnTo(1.0), Hover(posture="arms_side")]
    whole = Diver(drift=None, script=tuple(script))
    lazy = Diver(drift=None, script=iter(script))
    assert len(lazy.legs_array) < len(whole.legs_array)
    for t in (0.0, 3.0, 77.7, 250.0, 1e4):
        whole.update(t)
        lazy.update(t)
        assert np.array_equal(whole.keypoints_ned(), lazy.keypoints_ned()), t
        assert whole.posture == lazy.posture
    assert lazy.script_duration_s == whole.script_duration_s
    assert np.array_equal(whole.legs_array, lazy.legs_array)
