from __future__ import annotations

import math

from conftest import drp_at

from adroc.config import SearchConfig, StabilityConfig, StateMachineConfig
from adroc.core.search import ConstantYaw, PulsedYaw, make_search_behaviour
from adroc.core.state_machine import StateMachine
from adroc.types import State


def machine(policy: str = "mean_error", **kw) -> StateMachine:
    return StateMachine(StateMachineConfig(stability=StabilityConfig(policy=policy, **kw)))


def run(sm: StateMachine, drps, until: float, dt: float = 0.05):
    """Feed DRPs (time -> (ex, ey, pd) or None) at 20 Hz and tick at 10 Hz."""
    k = 0
    while k * dt <= until + 1e-9:
        t = round(k * dt, 6)
        e = drps(t)
        if e is not None:
            sm.observe(drp_at(t, *e))
        if k % 2 == 0:
            sm.tick(t)
        k += 1
    return sm


def test_diver_visible_at_start_goes_straight_to_approach():
    sm = run(machine(), lambda t: (0.3, 0.0, 0.5), until=0.0)
    assert sm.state is State.APPROACH
    assert sm.transitions[0].reason == "diver visible at start"
    assert sm.search_entries_after_approach == 0


def test_no_diver_at_start_searches_then_approaches_when_found():
    sm = run(machine(), lambda t: None if t < 2.0 else (0.3, 0.0, 0.5), until=3.0)
    assert [(tr.from_state, tr.to_state) for tr in sm.transitions] == [
        (State.INIT, State.SEARCH),
        (State.SEARCH, State.APPROACH),
    ]
    assert sm.transitions[1].time_s == 2.0
    assert sm.search_entries_after_approach == 0


def test_lost_diver_during_approach_returns_to_search_and_is_reacquired():
    def seen(t):
        return None if 1.0 < t < 3.0 else (0.3, 0.0, 0.5)

    sm = run(machine(), seen, until=4.0)
    states = [tr.to_state for tr in sm.transitions]
    assert states == [State.APPROACH, State.SEARCH, State.APPROACH]
    lost = sm.transitions[1]
    assert lost.reason == "diver lost"
    # Visible means a DRP younger than 1 s: the last DRP at 1.0 s keeps it visible to 2.0 s.
    assert math.isclose(lost.time_s, 2.1)
    assert sm.search_entries_after_approach == 1


def test_stable_at_the_ideal_position_concludes_and_stays_concluded():
    sm = run(machine(), lambda t: (0.01, -0.01, 0.98), until=2.0)
    assert sm.state is State.CONCLUDE
    assert sm.transitions[-1].reason == "stable at the ideal position"
    sm.tick(10.0)
    assert sm.state is State.CONCLUDE


def _oscillation(t: float):
    # PD swings 0.6 .. 1.4 about 1: never within 0.1 of ideal, mean ~ 0.
    return (0.0, 0.0, 1.0 + 0.4 * (1 if int(round(t / 0.05)) % 2 else -1))


def test_mean_error_policy_lets_an_oscillation_pass_as_stable():
    sm = run(machine("mean_error", samples=6), _oscillation, until=3.0)
    assert sm.state is State.CONCLUDE


def test_window_policy_does_not_let_an_oscillation_pass():
    sm = run(machine("window", samples=5, window_s=1.0), _oscillation, until=10.0)
    assert sm.state is State.APPROACH


def test_window_policy_concludes_once_a_whole_window_is_within_tolerance():
    sm = run(machine("window", samples=5, window_s=1.0),
             lambda t: (0.3, 0, 0.5) if t < 2.0 else (0.0, 0.0, 1.02), until=4.0)
    assert sm.state is State.CONCLUDE
    assert 3.0 <= sm.transitions[-1].time_s <= 3.2


def test_without_clearing_history_the_released_code_judges_stale_errors():
    # The released code never cleared the buffer: stable DRPs seen during SEARCH count.
    sm = machine("mean_error", clear_on_transition=False)
    sm.tick(0.0)  # -> SEARCH (nothing seen)
    for k in range(5):
        sm.observe(drp_at(0.05 * (k + 1), 0.0, 0.0, 1.0))
    sm.tick(0.3)  # -> APPROACH
    sm.tick(0.4)  # buffer already full of stable errors -> CONCLUDE at once
    assert sm.state is State.CONCLUDE


def test_search_entries_after_first_approach_are_counted():
    def seen(t):
        return (0.3, 0, 0.5) if int(t) % 3 == 0 else None

    sm = run(machine(), seen, until=9.0)
    assert sm.search_entries_after_approach == 3


def test_search_issues_the_pulsed_yaw_and_concluded_commands_zero():
    sm = machine()
    sm.tick(0.0)
    assert sm.state is State.SEARCH
    assert sm.search_command(0.5).yaw == 0.2
    assert sm.search_command(1.5).yaw == 0.0
    assert sm.search_command(2.2).yaw == 0.2


def test_search_behaviours_are_chosen_by_name():
    assert isinstance(make_search_behaviour(SearchConfig(behaviour="pulsed_yaw")), PulsedYaw)
    b = make_search_behaviour(SearchConfig(behaviour="constant_yaw", yaw=-0.3))
    assert isinstance(b, ConstantYaw) and b.command(5.0).yaw == -0.3
