"""``adroc experiment multi-diver``: the approach with two or three divers in view (issue 15).

The target is the protocol's diver (3, 6 or 9 m away, the vehicle turned 0, 45 or 90 deg
from it, clear and cloudy pool); the others stand in one of the :data:`LAYOUTS`, all placed
so that the target is both the closest diver and the first one the vehicle's starboard
search turn brings into view (the others are farther, or east of the target's line, or
out of view until they swim in), so the ``closest`` and ``first_seen`` policies both
name the target:

* ``pair``: one more diver hovering 2.5 m behind the target and 15 deg east of its line;
* ``trio``: two more, at 12 deg / 2 m and 25 deg / 4.5 m behind;
* ``cross_behind``: one hovering as in ``pair`` and one swimming east to west 2 m behind
  the target from the start (passing behind it);
* ``cross_front``: one swimming east to west 1 m in front of the target, timed to cross
  the line mid-approach (hiding the target as it passes); it starts 1 m farther from the
  vehicle than the target (:func:`cross_front_east_m`).

A trial succeeds by the pool rule (CONCLUDE within 0.5 m of the target's ideal distance)
and only if the box in use at CONCLUDE is the target's: concluding on another diver (or
a false positive) is the failure ``wrong_target``.  ``right_target`` is the share of the
APPROACH DRP ticks whose box in use is the target's.  Owners come from the simulator's
:class:`~adroc.sim.perception.crowd.OwnerBook`, never from what the core sees.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from adroc.config import AdrocConfig
from adroc.core.adroc import Adroc
from adroc.experiments.rules import DEFAULT_TOLERANCE_M, MAX_SEARCH_ENTRIES, classify_trial
from adroc.experiments.trials import AFTER_CONCLUDE_S
from adroc.sim.closed_loop import run_adroc
from adroc.sim.crowd_env import CrowdEnv
from adroc.sim.scenario import DiverSpec, Scenario
from adroc.sim.trial_rule import TIME_LIMIT_S, on_target
from adroc.types import BoundingBox, Command, State

LAYOUTS = ("pair", "trio", "cross_behind", "cross_front")
DISTANCES_M = (3.0, 6.0, 9.0)
ANGLES_DEG = (0.0, 45.0, 90.0)
POOLS = ("clear", "cloudy")
TARGET_WIDTHS_M = (0.36, 0.40, 0.44)
"""The target's shoulder width by repeat (cycled); the others are 0.38 and 0.46 m wide."""
SWIM_SPEED_M_S = 0.4
"""The crossing divers' speed [m/s] (divers cruise at 0.2-0.5 m/s, see ``SwimTo``)."""

TRIAL_COLUMNS: tuple[str, ...] = (
    "key", "layout", "divers", "pool", "distance_m", "angle_deg", "repeat",
    "shoulder_width_m", "policy", "seed", "success", "failure", "time_s", "search_entries",
    "distance_at_conclude_m", "ideal_distance_m", "conclude_owner", "approach_ticks",
    "right_target", "target_switches", "target_changes", "min_distance_target_m",
    "min_distance_any_m", "target_boxes", "target_boxes_hidden", "target_boxes_clipped",
    "other_boxes", "false_positive_boxes", "end_reason",
    "min_distance_target_after_conclude_m", "min_distance_any_after_conclude_m",
)
NUMERIC_COLUMNS: frozenset[str] = frozenset(TRIAL_COLUMNS) - {
    "key", "layout", "pool", "policy", "failure", "end_reason"}


@dataclass(frozen=True, slots=True)
class MultiDiverSpec:
    """One multi-diver trial."""

    layout: str
    pool: str
    distance_m: float
    angle_deg: float
    repeat: int

    @property
    def key(self) -> str:
        """A stable identity, for seeds and resuming."""
        return (f"multi-diver/{self.layout}/{self.pool}/d{self.distance_m:g}"
                f"/a{self.angle_deg:g}/r{self.repeat}")

    def seed(self, experiment_seed: int) -> int:
        """The trial's seed: from the experiment seed and the trial key only."""
        crc = zlib.crc32(self.key.encode())
        ss = np.random.SeedSequence(entropy=experiment_seed, spawn_key=(crc,))
        return int(ss.generate_state(1, dtype=np.uint32)[0])

    @property
    def shoulder_width_m(self) -> float:
        """The target's shoulder width [m]."""
        return TARGET_WIDTHS_M[self.repeat % len(TARGET_WIDTHS_M)]


def multi_diver_protocol(repeats: int = 2) -> list[MultiDiverSpec]:
    """Every layout, distance, angle and pool, ``repeats`` times (144 trials at 2)."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    return [MultiDiverSpec(lay, pool, d, a, r) for lay in LAYOUTS for pool in POOLS
            for d in DISTANCES_M for a in ANGLES_DEG for r in range(repeats)]


def _at(north_m: float, east_m: float, distance_m: float) -> tuple[float, float]:
    """(bearing [deg], range [m]) from the vehicle's start of a point in the target's frame."""
    dn = north_m + distance_m
    return math.degrees(math.atan2(east_m, dn)), math.hypot(dn, east_m)


CROSS_FRONT_EAST_M = 3.0
"""How far east of the target's line the ``cross_front`` diver starts, at least [m]."""
CROSS_FRONT_MARGIN_M = 1.0
"""How much farther from the vehicle than the target the ``cross_front`` diver starts [m]."""


def cross_front_east_m(distance_m: float) -> float:
    """Where the ``cross_front`` diver starts, east of the target's line [m].

    It swims 1 m in front of the target, so at 3 m east it would start nearer the
    vehicle than the target once sqrt((d - 1)^2 + 9) < d, i.e. beyond 5 m, against the
    protocol's premise that the target is the closest diver.  It starts far enough east
    to be :data:`CROSS_FRONT_MARGIN_M` farther than the target: 3.5, 4.9 and 6.0 m east
    for targets at 3, 6 and 9 m.
    """
    far_m = distance_m + CROSS_FRONT_MARGIN_M
    return max(CROSS_FRONT_EAST_M, math.sqrt(far_m**2 - (distance_m - 1.0) ** 2))


def others_for(layout: str, distance_m: float, angle_deg: float) -> tuple[DiverSpec, ...]:
    """The other divers of ``layout`` for a target ``distance_m`` away."""
    def behind(bearing: float, extra_m: float, width: float) -> DiverSpec:
        return DiverSpec(bearing_deg=bearing, range_m=distance_m + extra_m,
                         shoulder_width_m=width)

    def crosser(north_m: float, east_m: float, delay_s: float) -> DiverSpec:
        b, r = _at(north_m, east_m, distance_m)
        return DiverSpec(bearing_deg=b, range_m=r, shoulder_width_m=0.38, motion="cross",
                         speed_m_s=SWIM_SPEED_M_S, heading_deg=-90.0, delay_s=delay_s,
                         cross_m=2.0 * east_m)

    if layout == "pair":
        return (behind(15.0, 2.5, 0.46),)
    if layout == "trio":
        return (behind(12.0, 2.0, 0.46), behind(25.0, 4.5, 0.38))
    if layout == "cross_behind":
        return (behind(15.0, 2.5, 0.46), crosser(2.0, 4.0, 0.0))
    if layout == "cross_front":
        # Crosses the line ~ halfway through the approach (the turn, ~angle / 30 deg/s,
        # and half the way at ~0.5 m/s), or as soon after as the way it swims allows.
        east_m = cross_front_east_m(distance_m)
        arrive_s = angle_deg / 30.0 + 0.5 * distance_m / 0.5
        return (crosser(-1.0, east_m, max(0.0, arrive_s - east_m / SWIM_SPEED_M_S)),)
    raise ValueError(f"unknown layout {layout!r}; known: {LAYOUTS}")


def scenario_for(spec: MultiDiverSpec, vehicle: str = "loco", actuation: str | None = None
                 ) -> Scenario:
    """The simulated setting of a multi-diver trial."""
    return Scenario(distance_m=spec.distance_m, angle_deg=spec.angle_deg, pool=spec.pool,
                    shoulder_width_m=spec.shoulder_width_m, vehicle=vehicle,
                    actuation=actuation, time_limit_s=TIME_LIMIT_S,
                    max_search_entries=MAX_SEARCH_ENTRIES, after_conclude_s=AFTER_CONCLUDE_S,
                    others=others_for(spec.layout, spec.distance_m, spec.angle_deg))


@dataclass(frozen=True, slots=True)
class _BoxCounts:
    """What the crowd's perception delivered, by owner (the trial's columns of that name)."""

    target: int
    hidden: int
    clipped: int
    other: int
    false_positive: int

    @staticmethod
    def of(env: CrowdEnv) -> _BoxCounts:
        owners = list(env.owners.boxes.values())
        return _BoxCounts(sum(1 for o in owners if o == 0), env.hidden_target_boxes,
                          env.clipped_target_boxes, sum(1 for o in owners if o > 0),
                          sum(1 for o in owners if o < 0))


class _BoxRecorder(Adroc):
    """The core, recording the box in use at every tick in APPROACH and the first CONCLUDE.

    At the first CONCLUDE it also counts the boxes the crowd delivered so far, so that the
    counts stop where the trial does (the run goes on after CONCLUDE).
    """

    def __init__(self, config: AdrocConfig, env: CrowdEnv) -> None:
        super().__init__(config)
        self.approach_boxes: list[BoundingBox | None] = []
        self.conclude_box: BoundingBox | None = None
        self.counts_at_conclude: _BoxCounts | None = None
        self._env = env
        self._concluded = False

    def step(self, t: float) -> Command:
        cmd = super().step(t)
        state = self.state_machine.state
        if state is State.APPROACH:
            self.approach_boxes.append(self.estimator.box_in_use(t))
        elif state is State.CONCLUDE and not self._concluded:
            self._concluded = True
            box = self.estimator.box_in_use(t)
            if box is None:  # concluded on the pose alone: the last box the approach used
                box = next((b for b in reversed(self.approach_boxes) if b is not None), None)
            self.conclude_box = box
            self.counts_at_conclude = _BoxCounts.of(self._env)
        return cmd


def run_multi_diver_trial(spec: MultiDiverSpec, seed: int, *, config: AdrocConfig,
                          vehicle: str = "loco", actuation: str | None = None
                          ) -> dict[str, Any]:
    """Run one trial and return its row (see :data:`TRIAL_COLUMNS`)."""
    scenario = scenario_for(spec, vehicle, actuation)
    env = CrowdEnv(scenario, truth_in_info=False)
    core = _BoxRecorder(config, env)
    result = run_adroc(scenario, config, seed=seed, log=False, core=core, env=env)
    outcome = classify_trial(result.transitions, end_time_s=result.end_time_s,
                             distance_at_conclude_m=result.distance_at_conclude_m,
                             ideal_distance_m=result.ideal_distance_m,
                             tolerance_m=DEFAULT_TOLERANCE_M)
    owners = env.owners
    used = [owners.owner_of(b) for b in core.approach_boxes if b is not None]
    conclude_owner = None if core.conclude_box is None else owners.owner_of(core.conclude_box)
    if result.end_reason == "concluded":
        outcome = on_target(outcome, conclude_owner)
    success, failure = outcome.success, outcome.failure or ""
    counts = core.counts_at_conclude or _BoxCounts.of(env)
    mins = result.min_distance_each_m
    after = () if result.after_conclude is None else result.after_conclude.min_distance_each_m
    return {
        "key": spec.key, "layout": spec.layout, "divers": 1 + len(scenario.others),
        "pool": spec.pool, "distance_m": spec.distance_m, "angle_deg": spec.angle_deg,
        "repeat": spec.repeat, "shoulder_width_m": spec.shoulder_width_m,
        "policy": config.targeting.policy, "seed": seed, "success": int(success),
        "failure": failure, "time_s": outcome.time_s, "search_entries": outcome.search_entries,
        "distance_at_conclude_m": ("" if result.distance_at_conclude_m is None
                                   else result.distance_at_conclude_m),
        "ideal_distance_m": result.ideal_distance_m,
        "conclude_owner": "" if conclude_owner is None else conclude_owner,
        "approach_ticks": len(used),
        "right_target": (sum(1 for o in used if o == 0) / len(used)) if used else "",
        "target_switches": core.target_switches, "target_changes": len(core.target_changes),
        "min_distance_target_m": mins[0], "min_distance_any_m": min(mins),
        "target_boxes": counts.target, "target_boxes_hidden": counts.hidden,
        "target_boxes_clipped": counts.clipped, "other_boxes": counts.other,
        "false_positive_boxes": counts.false_positive,
        "end_reason": result.end_reason,
        "min_distance_target_after_conclude_m": after[0] if after else "",
        "min_distance_any_after_conclude_m": min(after) if after else "",
    }


__all__ = ["LAYOUTS", "MultiDiverSpec", "TRIAL_COLUMNS", "multi_diver_protocol", "others_for",
           "run_multi_diver_trial", "scenario_for"]
