"""The paper's trial rules (§V-B) and failure classes (§V-C).

A trial succeeds when ADROC reaches CONCLUDE at the desired position before
the third SEARCH entry after the first APPROACH.  "At the desired position" is
made concrete here: the true camera-to-diver distance at CONCLUDE within
``tolerance_m`` of the diver's ideal distance (where that diver's shoulders
give pose PD = 1).  Failures are classified as the paper does:

* ``search``: the third SEARCH entry after the first APPROACH;
* ``early_conclusion``: CONCLUDE farther than ideal + tolerance;
* ``no_conclusion``: the trial's time limit reached without either;

plus one class the paper did not need, kept separate so it is not hidden:

* ``conclusion_too_close``: CONCLUDE nearer than ideal − tolerance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from adroc.types import State, Transition

FAILURE_TYPES = ("search", "early_conclusion", "no_conclusion", "conclusion_too_close")

DEFAULT_TOLERANCE_M = 0.5
"""Distance tolerance at CONCLUDE [m] (our choice: the paper gives none)."""

MAX_SEARCH_ENTRIES = 2
"""SEARCH entries allowed after the first APPROACH (the third fails the trial)."""


@dataclass(frozen=True, slots=True)
class TrialOutcome:
    """How one trial ended under the paper's rules."""

    success: bool
    failure: str | None
    """One of :data:`FAILURE_TYPES`, or None on success."""
    time_s: float
    """Time from the start to CONCLUDE, to the failing SEARCH entry, or to the time limit."""
    search_entries: int
    """SEARCH entries after the first APPROACH, up to the end of the trial."""


def classify_trial(
    transitions: Sequence[Transition],
    *,
    end_time_s: float,
    distance_at_conclude_m: float | None,
    ideal_distance_m: float,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
    max_search_entries: int = MAX_SEARCH_ENTRIES,
) -> TrialOutcome:
    """Apply the trial rules to a trial's state transitions.

    Parameters
    ----------
    transitions
        The state machine's transitions, in time order.
    end_time_s
        When the trial stopped (used when neither CONCLUDE nor the search limit came).
    distance_at_conclude_m
        True camera-to-diver distance when CONCLUDE was entered (None if never).
    ideal_distance_m
        The diver's ideal distance.
    tolerance_m
        Allowed |distance − ideal| at CONCLUDE.
    max_search_entries
        SEARCH entries allowed after the first APPROACH.
    """
    approached = False
    searches = 0
    for tr in transitions:
        if tr.to_state is State.APPROACH:
            approached = True
        elif tr.to_state is State.SEARCH and approached:
            searches += 1
            if searches > max_search_entries:
                return TrialOutcome(False, "search", tr.time_s, searches)
        elif tr.to_state is State.CONCLUDE:
            if distance_at_conclude_m is None:
                raise ValueError("a trial that reached CONCLUDE needs distance_at_conclude_m")
            error_m = distance_at_conclude_m - ideal_distance_m
            if error_m > tolerance_m:
                return TrialOutcome(False, "early_conclusion", tr.time_s, searches)
            if error_m < -tolerance_m:
                return TrialOutcome(False, "conclusion_too_close", tr.time_s, searches)
            return TrialOutcome(True, None, tr.time_s, searches)
    return TrialOutcome(False, "no_conclusion", end_time_s, searches)


def approach_time_lower_bound_s(
    *,
    initial_distance_m: float,
    ideal_distance_m: float,
    turn_angle_rad: float,
    yaw_rate_rad_s: float,
    surge_speed_m_s: float,
) -> float:
    """A physical lower bound on the approach time.

    Turn in place at the capped yaw rate to face the diver, then travel at the
    capped top speed to the ideal distance (acceleration neglected, so this is
    a bound, not an estimate).
    """
    if yaw_rate_rad_s <= 0 or surge_speed_m_s <= 0:
        raise ValueError(
            f"yaw_rate_rad_s and surge_speed_m_s must be > 0, got {yaw_rate_rad_s!r}, "
            f"{surge_speed_m_s!r}"
        )
    travel_m = max(0.0, initial_distance_m - ideal_distance_m)
    return abs(turn_angle_rad) / yaw_rate_rad_s + travel_m / surge_speed_m_s
