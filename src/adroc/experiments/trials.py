"""One simulated trial of a protocol: spec → scenario → closed loop → rules → CSV row."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

from adroc.config import AdrocConfig
from adroc.core.degraded import WITHDRAWN
from adroc.experiments.bounds import approach_time_dynamic_bound_s
from adroc.experiments.protocol import TrialSpec
from adroc.experiments.rules import (
    DEFAULT_TOLERANCE_M,
    MAX_SEARCH_ENTRIES,
    approach_time_lower_bound_s,
    classify_trial,
)
from adroc.sim.closed_loop import SimResult, run_adroc
from adroc.sim.scenario import Scenario
from adroc.sim.trial_rule import TIME_LIMIT_S as TIME_LIMIT_S  # the one time limit
from adroc.sim.vehicle.profile import (
    load_vehicle_profile,
    steady_surge_speed_m_s,
    steady_yaw_rate_rad_s,
)

AFTER_CONCLUDE_COLUMNS: tuple[str, ...] = (
    "min_distance_after_conclude_m", "distance_after_conclude_m", "speed_after_conclude_m_s",
)
"""Where the vehicle went in the :data:`AFTER_CONCLUDE_S` after CONCLUDE."""

TRIAL_COLUMNS: tuple[str, ...] = (
    "key", "experiment", "diver", "shoulder_width_m", "pool", "distance_m", "angle_deg",
    "repeat", "scuba", "push_deg", "seed", "success", "failure", "time_s",
    "time_lower_bound_s", "time_ratio_to_bound", "search_entries", "final_distance_m",
    "distance_at_conclude_m", "ideal_distance_m", "min_distance_m", "final_state", "end_reason",
    *AFTER_CONCLUDE_COLUMNS, "time_dynamic_bound_s", "time_ratio_to_dynamic_bound",
    "thruster_fault_at_s",
)

NUMERIC_COLUMNS: frozenset[str] = frozenset(TRIAL_COLUMNS) - {
    "key", "experiment", "diver", "pool", "failure", "final_state", "end_reason",
}
"""Columns whose cells are numbers (or empty, e.g. distance_at_conclude_m with no conclusion)."""

AFTER_CONCLUDE_S = 5.0
"""Every trial runs on this long after CONCLUDE [s] (the rule still reads the distance at
CONCLUDE): the ``*_after_conclude_*`` columns say where the vehicle went next, e.g. how near
the diver it coasted (:class:`adroc.sim.closed_loop.AfterConclude`)."""

PUSH_DELAY_S = 1.0
"""The push comes this long after the first APPROACH [s], early enough to land in every trial
(a 3 m approach concludes in a few seconds in the simulator)."""



@lru_cache(maxsize=8)
def _capped_rates(vehicle: str, cap: float) -> tuple[float, float]:
    profile = load_vehicle_profile(vehicle)
    return steady_surge_speed_m_s(profile, cap), steady_yaw_rate_rad_s(profile, cap)


ScenarioChanges = Mapping[str, Mapping[str, Any]]
"""Per part (a trial's ``experiment``), scenario fields to set; a ``pool`` value may be a
mapping from the trial's pool to the profile to use instead (:mod:`adroc.experiments.variants`)."""


def scenario_for(spec: TrialSpec, vehicle: str = "loco", actuation: str | None = None,
                 changes: ScenarioChanges | None = None) -> Scenario:
    """The simulated setting of a protocol trial, with its part's ``changes`` if any."""
    scenario = _base_scenario(spec, vehicle, actuation)
    fields = (changes or {}).get(spec.experiment)
    if not fields:
        return scenario
    values = {k: (v[spec.pool] if k == "pool" and isinstance(v, Mapping) else v)
              for k, v in fields.items()}
    if "current_ned_m_s" in values:
        values["current_ned_m_s"] = tuple(values["current_ned_m_s"])
    return dataclasses.replace(scenario, **values)


def _base_scenario(spec: TrialSpec, vehicle: str, actuation: str | None) -> Scenario:
    return Scenario(
        distance_m=spec.distance_m,
        angle_deg=spec.angle_deg,
        pool=spec.pool,
        shoulder_width_m=spec.shoulder_width_m,
        scuba=spec.scuba,
        push_deg=spec.push_deg,
        push_delay_s=PUSH_DELAY_S,
        vehicle=vehicle,
        actuation=actuation,
        time_limit_s=TIME_LIMIT_S,
        after_conclude_s=AFTER_CONCLUDE_S,
        max_search_entries=MAX_SEARCH_ENTRIES,
    )


def result_row(spec: TrialSpec, seed: int, result: SimResult, cap: float) -> dict[str, Any]:
    """Apply the trial rules to a result and lay it out as a CSV row."""
    outcome = classify_trial(
        result.transitions,
        end_time_s=result.end_time_s,
        distance_at_conclude_m=result.distance_at_conclude_m,
        ideal_distance_m=result.ideal_distance_m,
        tolerance_m=DEFAULT_TOLERANCE_M,
    )
    speed, rate = _capped_rates(result.scenario.vehicle, cap)
    bound = approach_time_lower_bound_s(
        initial_distance_m=spec.distance_m,
        ideal_distance_m=result.ideal_distance_m,
        turn_angle_rad=math.radians(spec.angle_deg),
        yaw_rate_rad_s=rate,
        surge_speed_m_s=speed,
    )
    dynamic = approach_time_dynamic_bound_s(
        vehicle=result.scenario.vehicle, cap=cap, initial_distance_m=spec.distance_m,
        ideal_distance_m=result.ideal_distance_m, turn_angle_rad=math.radians(spec.angle_deg),
    )
    return {
        "key": spec.key,
        "experiment": spec.experiment,
        "diver": spec.diver_id,
        "shoulder_width_m": spec.shoulder_width_m,
        "pool": spec.pool,
        "distance_m": spec.distance_m,
        "angle_deg": spec.angle_deg,
        "repeat": spec.repeat,
        "scuba": int(spec.scuba),
        "push_deg": spec.push_deg,
        "seed": seed,
        "success": int(outcome.success),
        "failure": outcome.failure or "",
        "time_s": outcome.time_s,
        "time_lower_bound_s": bound,
        "time_ratio_to_bound": outcome.time_s / bound if bound > 0 else math.nan,
        "search_entries": outcome.search_entries,
        "final_distance_m": result.final_distance_m,
        "distance_at_conclude_m": (
            "" if result.distance_at_conclude_m is None else result.distance_at_conclude_m
        ),
        "ideal_distance_m": result.ideal_distance_m,
        "min_distance_m": result.min_distance_m,
        "final_state": result.final_state.value,
        "end_reason": result.end_reason,
        **after_conclude_cells(result),
        "time_dynamic_bound_s": dynamic,
        "time_ratio_to_dynamic_bound": outcome.time_s / dynamic if dynamic > 0 else math.nan,
        "thruster_fault_at_s": thruster_fault_at_s(result),
    }


def thruster_fault_at_s(result: SimResult) -> float | str:
    """When the core first took a rear thruster as failed [s after ADROC's start], or "".

    ``controller.degraded`` only; over the whole run, the time after CONCLUDE included.  On
    a trial without a thruster failure, a time here is a false detection.
    """
    return next((t for t, what in result.thruster_fault_events if what != WITHDRAWN), "")


def after_conclude_cells(result: SimResult) -> dict[str, Any]:
    """The ``*_after_conclude_*`` cells of a row (empty without a CONCLUDE)."""
    after = result.after_conclude
    if after is None:
        return dict.fromkeys(AFTER_CONCLUDE_COLUMNS, "")
    return {"min_distance_after_conclude_m": after.min_distance_m,
            "distance_after_conclude_m": after.final_distance_m,
            "speed_after_conclude_m_s": after.final_speed_m_s}


def run_trial(spec: TrialSpec, seed: int, *, config: AdrocConfig, vehicle: str = "loco",
              actuation: str | None = None, changes: ScenarioChanges | None = None
              ) -> dict[str, Any]:
    """Run one protocol trial in the simulator and return its row."""
    scenario = scenario_for(spec, vehicle, actuation, changes)
    result = run_adroc(scenario, config, seed=seed, log=False)
    return result_row(spec, seed, result, config.controller.speed_cap)
