"""``adroc.sim.gym``: a real gymnasium.Env, registered on request, reproducible, per contract."""

from __future__ import annotations

import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from adroc.errors import ConfigError  # noqa: E402
from adroc.sim.gym import ENV_ID, DiverApproachGymEnv  # noqa: E402
from adroc.sim.scenario import Scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def test_the_environment_passes_gymnasiums_own_checker():
    check_env(DiverApproachGymEnv(Scenario(distance_m=6, angle_deg=45)), skip_render_check=True)
    env = gymnasium.make(ENV_ID)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.shape == (3,) and env.observation_space.shape == (5,)
    assert float(env.action_space.low.min()) == -1.0 and float(env.action_space.high.max()) == 1.0


def test_import_adroc_registers_nothing_and_importing_adroc_sim_gym_registers_the_id():
    code = ("import gymnasium, adroc, adroc.sim.env; "
            f"assert {ENV_ID!r} not in gymnasium.registry; "
            "import adroc.sim.gym; "
            f"assert {ENV_ID!r} in gymnasium.registry; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    assert out.strip() == "ok"


def _episode(seed: int, n: int = 60) -> list[tuple[list[float], float, float]]:
    env = DiverApproachGymEnv(Scenario(distance_m=6, angle_deg=20))
    obs, info = env.reset(seed=seed)
    out = [(obs.tolist(), 0.0, info["distance_m"])]
    action_rng = np.random.default_rng(99)  # the same actions for both seeds
    for _ in range(n):
        action = action_rng.uniform(-1, 1, 3).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs.tolist(), reward, info["distance_m"]))
        if terminated or truncated:
            break
    return out


def test_one_seed_and_one_action_sequence_give_one_episode():
    assert _episode(4) == _episode(4)
    assert _episode(4) != _episode(5)


def test_reset_without_a_seed_continues_the_seeded_sequence_reproducibly():
    a, b = DiverApproachGymEnv(), DiverApproachGymEnv()
    a.reset(seed=7)
    b.reset(seed=7)
    assert [a.reset()[1]["distance_m"] for _ in range(3)] == \
        [b.reset()[1]["distance_m"] for _ in range(3)]


def test_the_time_limit_truncates_and_does_not_terminate():
    env = DiverApproachGymEnv(Scenario(distance_m=6, angle_deg=90, time_limit_s=1.0))
    env.reset(seed=0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        steps += 1
    assert truncated and not terminated and steps == 10  # 1 s at 10 Hz
    assert info["elapsed_s"] == pytest.approx(1.0, abs=0.021)


def test_driving_into_the_diver_terminates_with_the_collision_penalty():
    for reward, penalty in (("progress", -10.0), ("sparse", -1.0)):
        env = DiverApproachGymEnv(Scenario(distance_m=3, angle_deg=0, diver_motion="static"),
                                  reward=reward)
        env.reset(seed=0)
        terminated = truncated = False
        while not (terminated or truncated):
            _, r, terminated, truncated, info = env.step(np.array([1.0, 0.0, 0.0], np.float32))
        assert terminated and not truncated and info["outcome"] == "collision"
        assert info["distance_m"] < 0.5 and r <= penalty + 1.0


def test_actions_are_fractions_of_the_speed_cap_and_bad_options_are_refused():
    env = DiverApproachGymEnv()
    env.reset(seed=0)
    env.step(np.array([5.0, np.nan, -1.0], dtype=np.float32))  # clipped / never obeyed
    cmd = env.world.vehicle.command
    assert (cmd.surge, cmd.yaw, cmd.pitch) == (0.0, 0.0, 0.0)
    env.step(np.array([5.0, 0.0, -1.0], dtype=np.float32))
    cmd = env.world.vehicle.command
    assert (cmd.surge, cmd.pitch) == pytest.approx((0.6, -0.6))
    with pytest.raises(ConfigError, match="reward must be one of"):
        DiverApproachGymEnv(reward="shaped")


def test_the_example_runs_adroc_as_a_policy_to_conclude_near_the_ideal_distance():
    example = runpy.run_path(str(ROOT / "examples" / "adroc_policy.py"))
    r = example["run_episode"](seed=1)
    assert r["adroc_state"] == "CONCLUDE"
    assert abs(r["distance_m"] - r["ideal_distance_m"]) < 0.5
