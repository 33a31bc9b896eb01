"""The paper's trial rule (§V-B) and failure classes (§V-C): one rule, shared.

It lives here, below the experiments, so that a simulated run can say whether
it succeeded (:attr:`adroc.sim.closed_loop.SimResult.success`) by the very rule the
experiments count with (:mod:`adroc.experiments.rules` re-exports it).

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

WRONG_TARGET = "wrong_target"
"""With several divers: CONCLUDE on a diver other than the target (:func:`on_target`).
Not one of :data:`FAILURE_TYPES`, which the one-diver protocols count."""

DEFAULT_TOLERANCE_M = 0.5
"""Distance tolerance at CONCLUDE [m] (our choice: the paper gives none)."""

TIME_LIMIT_S = 120.0
"""Trial time limit [s] (our choice: the paper gives none; its longest mean was 33 s)."""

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


def end_of_trial(state: State, search_entries_after_approach: int,
                 max_search_entries: int | None = MAX_SEARCH_ENTRIES) -> str | None:
    """Whether a running trial ends now, by the same rule :func:`classify_trial` judges with.

    ``"concluded"`` in CONCLUDE, ``"search_limit"`` past ``max_search_entries`` SEARCH
    entries after the first APPROACH (None: no limit), else None: the trial goes on
    (until its time limit, which the caller keeps).
    """
    if state is State.CONCLUDE:
        return "concluded"
    if max_search_entries is not None and search_entries_after_approach > max_search_entries:
        return "search_limit"
    return None


def classify_trial(
    transitions: Sequence[Transition],
    *,
    end_time_s: float,
    distance_at_conclude_m: float | None,
    ideal_distance_m: float,
    tolerance_m: float = DEFAULT_TOLERANCE_M,
    max_search_entries: int | None = MAX_SEARCH_ENTRIES,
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
        SEARCH entries allowed after the first APPROACH (None: any number).
    """
    approached = False
    searches = 0
    for tr in transitions:
        if tr.to_state is State.APPROACH:
            approached = True
        elif tr.to_state is State.SEARCH and approached:
            searches += 1
            if max_search_entries is not None and searches > max_search_entries:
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


def on_target(outcome: TrialOutcome, concluded_on: int | None) -> TrialOutcome:
    """``outcome`` judged against the target when several divers are in the scene.

    ``concluded_on`` is the owner of the box in use at CONCLUDE (0: the target, another
    diver's index, -1: a false positive; None: no CONCLUDE or no box).  A CONCLUDE on
    anything but the target is the failure :data:`WRONG_TARGET`, whatever its distance.
    """
    if concluded_on is None or concluded_on == 0:
        return outcome
    return TrialOutcome(False, WRONG_TARGET, outcome.time_s, outcome.search_entries)
