from __future__ import annotations

import pytest

from adroc.experiments.rules import approach_time_lower_bound_s, classify_trial
from adroc.experiments.summary import wilson_interval
from adroc.types import State, Transition

S, A, C, INIT = State.SEARCH, State.APPROACH, State.CONCLUDE, State.INIT


def log(*steps):
    """Hand-built transitions: (time, to_state)."""
    out, prev = [], INIT
    for t, to in steps:
        out.append(Transition(t, prev, to, "test"))
        prev = to
    return out


def test_conclude_at_the_ideal_distance_is_a_success():
    o = classify_trial(log((0, A), (20, C)), end_time_s=20, distance_at_conclude_m=1.3,
                       ideal_distance_m=1.2)
    assert (o.success, o.failure, o.time_s) == (True, None, 20)


def test_the_third_search_after_the_first_approach_fails_the_trial():
    o = classify_trial(log((0, S), (2, A), (5, S), (6, A), (8, S), (9, A), (12, S), (13, A),
                           (30, C)),
                       end_time_s=30, distance_at_conclude_m=1.2, ideal_distance_m=1.2)
    assert (o.success, o.failure, o.time_s, o.search_entries) == (False, "search", 12, 3)


def test_searches_before_the_first_approach_do_not_count():
    o = classify_trial(log((0, S), (10, A), (12, S), (13, A), (15, S), (16, A), (25, C)),
                       end_time_s=25, distance_at_conclude_m=1.0, ideal_distance_m=1.2)
    assert o.success and o.search_entries == 2


def test_conclude_far_from_the_diver_is_an_early_conclusion():
    o = classify_trial(log((0, A), (8, C)), end_time_s=8, distance_at_conclude_m=5.0,
                       ideal_distance_m=1.2, tolerance_m=0.5)
    assert (o.success, o.failure) == (False, "early_conclusion")


def test_conclude_too_close_is_its_own_failure():
    o = classify_trial(log((0, A), (8, C)), end_time_s=8, distance_at_conclude_m=0.3,
                       ideal_distance_m=1.2, tolerance_m=0.5)
    assert o.failure == "conclusion_too_close"


def test_reaching_the_time_limit_is_no_conclusion():
    o = classify_trial(log((0, A), (5, S), (6, A)), end_time_s=120,
                       distance_at_conclude_m=None, ideal_distance_m=1.2)
    assert (o.success, o.failure, o.time_s, o.search_entries) == (False, "no_conclusion", 120, 1)


def test_conclude_without_a_distance_is_an_error():
    with pytest.raises(ValueError, match="distance_at_conclude_m"):
        classify_trial(log((0, A), (8, C)), end_time_s=8, distance_at_conclude_m=None,
                       ideal_distance_m=1.2)


def test_lower_bound_is_turn_then_travel():
    b = approach_time_lower_bound_s(initial_distance_m=6.0, ideal_distance_m=1.0,
                                    turn_angle_rad=1.0, yaw_rate_rad_s=0.5, surge_speed_m_s=1.25)
    assert b == pytest.approx(2.0 + 4.0)
    with pytest.raises(ValueError, match="surge_speed_m_s"):
        approach_time_lower_bound_s(initial_distance_m=6, ideal_distance_m=1, turn_angle_rad=0,
                                    yaw_rate_rad_s=1, surge_speed_m_s=0)


def test_wilson_interval_matches_the_textbook_values():
    lo, hi = wilson_interval(132, 162)
    assert (round(lo, 3), round(hi, 3)) == (0.748, 0.867)
    assert wilson_interval(0, 10)[0] == 0.0
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_every_rate_lies_inside_its_own_wilson_interval_to_the_last_bit():
    # At 100 % the rounded bound was 1 - 1e-16, below the rate (a traceback in the figures).
    for n in range(1, 400):
        assert wilson_interval(n, n)[1] == 1.0 and wilson_interval(0, n)[0] == 0.0
        for s in range(n + 1):
            lo, hi = wilson_interval(s, n)
            assert lo <= s / n <= hi
