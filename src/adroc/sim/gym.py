"""A real :class:`gymnasium.Env` around the simulated world: ``adroc/DiverApproach-v0``.

:class:`DiverApproachGymEnv` wraps :class:`~adroc.sim.env.DiverApproachEnv`
(needs the ``gym`` extra: ``pip install 'adroc[gym]'``).  Importing this
module registers the id with Gymnasium (idempotently, :func:`register_envs`);
``import adroc`` does not.  Either of these then works::

    import gymnasium
    env = gymnasium.make("adroc.sim.gym:adroc/DiverApproach-v0")   # imports this module
    env = DiverApproachGymEnv(Scenario(distance_m=6, angle_deg=45))

**Step.** One step holds the action for ``control_period_s`` of simulated time
(default 0.1 s: the paper's 10 Hz controller, five physics steps of 0.02 s).
The k-th step ends at the first physics step at or after ``k * control_period_s``
from the start, so a period that is not a multiple of the physics step does
not drift.

**Action** ``Box(-1, 1, (3,), float32)``: surge, yaw, pitch as fractions of the
speed cap (``config.controller.speed_cap``, 60 % in the paper): the vehicle
gets ``Command(speed_cap * action)``, so every command stays within the cap.
Positive surge is forward, positive yaw to starboard, positive pitch nose up.

**Observation** ``Box(float32, (5,))``, from the perception frames that arrived,
through the paper's DRP estimator (:class:`adroc.core.drp.DRPEstimator`):

====  ==========================================================  ============
 i    meaning                                                     range
====  ==========================================================  ============
 0    yaw error, eq. 3: (target x - image centre) / width          [-1, 1]
 1    pitch error, eq. 4: (target y - image centre) / height       [-1, 1]
 2    forward error, eq. 2: 1 - PD (positive: too far)             [-4, 1]
 3    age of the newest DRP [s] (1: none within the last second)   [0, 1]
 4    1 if PD came from the shoulders (pose), 0 if from the box    {0, 1}
====  ==========================================================  ============

Errors are 0 when there is no DRP.  ``info`` holds the ground truth
(``distance_m``: camera to the midpoint of the shoulders, ``bearing_deg``,
``ideal_distance_m``), the world's ``time_s`` (the clock the frames are stamped
with) and ``elapsed_s`` since the episode's start (after the warm-up), the raw
``frames`` that arrived in the step (:class:`~adroc.types.PerceptionFrame`, for a
policy that wants them, such as ADROC itself: ``examples/adroc_policy.py``), the
``drp`` and the ``outcome`` (``"parked"``, ``"collision"`` or None).

**Termination** (Gymnasium's contract: ``terminated`` is the task's end,
``truncated`` the time limit).  ``terminated`` when the vehicle is *parked*:
the true distance within ``tolerance_m`` (0.5 m, the trial rule's) of the
ideal distance, the diver within ``facing_deg`` (10°) of the optical axis, and
the surge speed under ``parked_speed_m_s`` (0.1 m/s); or when it *collides*:
nearer than ``collision_m`` (0.5 m).  ``truncated`` at the scenario's time limit.

**Reward**, chosen with ``reward=`` (one of :data:`REWARDS`):

* ``"progress"`` (default): the decrease of |distance - ideal| in the step [m],
  +10 on parking, -10 on a collision (dense, potential-based);
* ``"sparse"``: +1 on parking, -1 on a collision, 0 otherwise;
* ``"distance"``: -|distance - ideal| x ``control_period_s`` each step, -10 on
  a collision (a cost of time spent away from the ideal distance).

**Seeding.** ``reset(seed=s)`` runs the world with seed ``s`` (the same world
as ``run_adroc(..., seed=s)``); ``reset()`` without a seed draws the next
world seed from the environment's ``np_random``.  One seed and one action
sequence give identical observations, rewards and infos.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from adroc._optional import require
from adroc.config import AdrocConfig, load_preset
from adroc.core.drp import DRPEstimator
from adroc.errors import ConfigError
from adroc.sim.crowd_env import make_env
from adroc.sim.env import ideal_distance_m
from adroc.sim.scenario import Scenario
from adroc.types import DRP, Command, DRPSource

gymnasium = require("gymnasium", "gym", "Gymnasium")
spaces = gymnasium.spaces

ENV_ID = "adroc/DiverApproach-v0"
REWARDS = ("progress", "sparse", "distance")
OBS_LOW = np.array([-1.0, -1.0, -4.0, 0.0, 0.0], dtype=np.float32)
OBS_HIGH = np.array([1.0, 1.0, 1.0, 1.0, 1.0], dtype=np.float32)
GOAL_REWARD = 10.0
"""Reward on parking (``progress``) and penalty on a collision (``progress``, ``distance``)."""

Obs = NDArray[np.float32]


class DiverApproachGymEnv(gymnasium.Env):  # type: ignore[misc,name-defined]
    """The diver approach as a Gymnasium environment (see the module docstring)."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: Scenario | None = None,
        *,
        config: AdrocConfig | None = None,
        reward: str = "progress",
        control_period_s: float = 0.1,
        tolerance_m: float = 0.5,
        facing_deg: float = 10.0,
        parked_speed_m_s: float = 0.1,
        collision_m: float = 0.5,
    ) -> None:
        if reward not in REWARDS:
            raise ConfigError(f"reward must be one of {REWARDS}, got {reward!r}")
        if not (control_period_s > 0.0 and math.isfinite(control_period_s)):
            raise ConfigError(f"control_period_s must be > 0, got {control_period_s!r}")
        self.scenario = scenario if scenario is not None else Scenario()
        self.config = config if config is not None else load_preset("paper")
        self.reward_name = reward
        self.control_period_s = float(control_period_s)
        self.tolerance_m, self.facing_deg = tolerance_m, facing_deg
        self.parked_speed_m_s, self.collision_m = parked_speed_m_s, collision_m
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(OBS_LOW, OBS_HIGH, dtype=np.float32)
        self.world = make_env(self.scenario, truth_in_info=False)  # others too, if any
        self.ideal_distance_m = ideal_distance_m(self.world.camera, self.scenario.shoulder_width_m,
                                                 self.config.drp.pose_target_ratio)
        self._estimator = DRPEstimator(self.config.drp)
        self._t = self._t0 = 0.0
        self._k = 0
        self._error_m = math.inf

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Start an episode: the world at its start, perception warmed up for ``warmup_s``."""
        super().reset(seed=seed)
        world_seed = seed if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        obs, _ = self.world.reset(seed=world_seed)
        self._estimator = DRPEstimator(self.config.drp)
        frames = list(obs.frames)
        t = obs.time_s
        while t < self.scenario.warmup_s - 1e-9:
            for f in frames:
                self._estimator.observe(f)
            t, frames = self.world.advance(Command.zero())
        self._t = self._t0 = t
        self._k = 0
        observation, info = self._observe(frames)
        self._error_m = abs(info["distance_m"] - self.ideal_distance_m)
        return observation, info

    def step(self, action: Any) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        """Apply ``action`` for ``control_period_s``; (obs, reward, terminated, truncated, info)."""
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(3), -1.0, 1.0)
        if not np.isfinite(a).all():
            a = np.zeros(3)  # a non-finite action is never obeyed
        cap = self.config.controller.speed_cap
        cmd = Command(cap * float(a[0]), cap * float(a[1]), cap * float(a[2]))
        self._k += 1
        t_stop = min(self._t0 + self._k * self.control_period_s, self.world.end_time_s)
        self._t, frames = self.world.advance_until(cmd, t_stop, stop_on_frames=False)
        observation, info = self._observe(frames)
        error_m = abs(info["distance_m"] - self.ideal_distance_m)
        collided = info["distance_m"] < self.collision_m
        parked = (error_m <= self.tolerance_m and abs(info["bearing_deg"]) <= self.facing_deg
                  and abs(float(self.world.vehicle.nu[0])) <= self.parked_speed_m_s)
        info["outcome"] = "collision" if collided else ("parked" if parked else None)
        reward = self._reward(error_m, parked, collided)
        self._error_m = error_m
        truncated = self._t >= self.world.end_time_s
        return observation, reward, bool(parked or collided), bool(truncated), info

    def _reward(self, error_m: float, parked: bool, collided: bool) -> float:
        if self.reward_name == "sparse":
            return 1.0 if (parked and not collided) else (-1.0 if collided else 0.0)
        penalty = -GOAL_REWARD if collided else 0.0
        if self.reward_name == "distance":
            return -error_m * self.control_period_s + penalty
        bonus = GOAL_REWARD if (parked and not collided) else 0.0
        return (self._error_m - error_m) + bonus + penalty

    def _observe(self, frames: list[Any]) -> tuple[Obs, dict[str, Any]]:
        for f in frames:
            self._estimator.observe(f)
        drp = self._estimator.estimate(self._t)
        distance_m, bearing_deg = self.world.truth()
        info = {"time_s": self._t, "elapsed_s": self._t - self._t0, "distance_m": distance_m,
                "bearing_deg": bearing_deg, "ideal_distance_m": self.ideal_distance_m,
                "frames": tuple(frames), "drp": drp, "outcome": None}
        return self._vector(drp), info

    def _vector(self, drp: DRP | None) -> Obs:
        if drp is None:
            return np.array([0.0, 0.0, 0.0, 1.0, 0.0], dtype=np.float32)
        age_s = min(1.0, max(0.0, self._t - drp.observed_at_s))
        raw = [drp.error_yaw, drp.error_pitch, drp.error_forward, age_s,
               1.0 if drp.pd_source is DRPSource.POSE else 0.0]
        return np.clip(np.array(raw, dtype=np.float32), OBS_LOW, OBS_HIGH)


def register_envs() -> None:
    """Register :data:`ENV_ID` with Gymnasium (once; later calls do nothing)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="adroc.sim.gym:DiverApproachGymEnv",
                           disable_env_checker=False)


register_envs()  # importing this module is the registration (``import adroc`` does not)

__all__ = ["ENV_ID", "REWARDS", "DiverApproachGymEnv", "register_envs"]
