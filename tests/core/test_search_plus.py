"""ADROC+ SEARCH strategies (issue 15, item 4): coverage, direction, growth, hand-over."""

from __future__ import annotations

import math

import pytest
from conftest import W, drp_at, frame
from model_plant import HFOV_DEG, Plant, run_closed_loop

from adroc.config import SearchConfig, StateMachineConfig, load_preset
from adroc.core.adroc import Adroc
from adroc.core.search import SEARCH_BEHAVIOURS, make_search_behaviour
from adroc.core.search_plus import (
    ExpandingSweep,
    LastSeenTurn,
    last_seen_bearing_rad,
    rate_for_yaw_command,
    sweep_rate_rad_s,
    yaw_command_for_rate,
)
from adroc.core.state_machine import StateMachine
from adroc.errors import ConfigError
from adroc.types import Command, State

LOCO = SearchConfig(hfov_deg=HFOV_DEG, detector_rate_hz=15.0, frames_in_view=30,
                    yaw_rate_full_rad_s=0.771, yaw_rate_exponent=0.5)


def _headings(behaviour, seconds: float, dt: float = 0.02, tick_s: float = 0.1):
    """Drive the model plant's yaw with ``behaviour`` alone; return (t, heading) samples."""
    plant = Plant(x_m=1000.0)  # no diver in view: yaw dynamics only
    behaviour.enter(0.0, None)
    out, next_tick = [], 0.0
    for _ in range(round(seconds / dt)):
        t = plant.t_s
        if t + 1e-9 >= next_tick:
            behaviour.tick(t)
            next_tick += tick_s
        plant.step(behaviour.command(t).capped(0.6))
        out.append((plant.t_s, plant.psi_rad))
    return out


def test_the_new_strategies_are_registered_by_name_and_an_unknown_name_is_rejected():
    for name in ("sweep", "last_seen", "expanding", "pulsed_yaw"):
        assert name in SEARCH_BEHAVIOURS
        make_search_behaviour(SearchConfig(behaviour=name))
    with pytest.raises(ConfigError, match="state_machine.search.behaviour"):
        make_search_behaviour(SearchConfig(behaviour="spiral"))


def test_the_sweep_rate_keeps_a_diver_in_view_for_n_detector_frames():
    rate = sweep_rate_rad_s(LOCO)
    assert rate == pytest.approx(math.radians(64.0) * 15.0 / 30)  # 0.559 rad/s
    u = yaw_command_for_rate(LOCO, rate)
    assert rate_for_yaw_command(LOCO, u) == pytest.approx(rate)
    assert u == pytest.approx((rate / 0.771) ** 2)  # quadratic yaw drag: rate ~ sqrt(u)
    linear = SearchConfig(yaw_rate_full_rad_s=3.53, yaw_rate_exponent=1.0)
    assert yaw_command_for_rate(linear, 1.0) == pytest.approx(1.0 / 3.53)
    assert yaw_command_for_rate(LOCO, 100.0) == 1.0  # out of reach: a full command


def test_a_continuous_sweep_covers_360_degrees_within_its_period_and_every_bearing_stays_in_view():
    """On the model plant: the heading covers a full turn within 360 deg / rate + 1 s (the
    lag of spinning up), and once turning, every bearing stays within the 64 deg view for
    at least 30 detector frames (2 s at 15 Hz)."""
    sweep = make_search_behaviour(SearchConfig(**{**LOCO.__dict__, "behaviour": "sweep"}))
    rate = sweep_rate_rad_s(LOCO)
    period_s = 2 * math.pi / rate
    samples = _headings(sweep, period_s + 1.0)
    assert samples[-1][1] >= 2 * math.pi
    # Time each bearing of the second half-turn spends within ±32 deg of the bow.
    half_fov = math.radians(HFOV_DEG / 2)
    for bearing_deg in range(200, 360, 10):
        b = math.radians(bearing_deg)
        in_view = [t for t, h in samples if abs(h - b) < half_fov]
        assert in_view and (in_view[-1] - in_view[0]) * 15.0 >= 30 - 1, bearing_deg


def test_the_paper_pulsed_yaw_covers_360_degrees_more_slowly_than_the_sweep():
    pulsed = make_search_behaviour(SearchConfig(yaw=0.2, on_s=1.0, off_s=1.1))
    sweep = make_search_behaviour(SearchConfig(**{**LOCO.__dict__, "behaviour": "sweep"}))
    t_pulsed = next(t for t, h in _headings(pulsed, 60.0) if h >= 2 * math.pi)
    t_sweep = next(t for t, h in _headings(sweep, 60.0) if h >= 2 * math.pi)
    assert t_sweep < 0.5 * t_pulsed


@pytest.mark.parametrize(("ex", "sign"), [(0.4, 1.0), (-0.3, -1.0)])
def test_last_seen_turns_towards_the_side_the_diver_was_last_seen_on(ex, sign):
    turn = LastSeenTurn(SearchConfig(yaw=-0.2))  # the default direction is to port
    turn.enter(0.0, drp_at(0.0, ex=ex))
    assert math.copysign(1.0, turn.command(0.0).yaw) == sign
    turn.enter(5.0, None)  # nothing handed over: the configured direction
    assert turn.command(5.0).yaw < 0.0


def test_the_expanding_pattern_sweeps_about_the_last_seen_bearing_with_growing_half_widths():
    cfg = SearchConfig(**{**LOCO.__dict__, "behaviour": "expanding",
                          "expand_first_deg": 30.0, "expand_step_deg": 30.0})
    pattern = ExpandingSweep(cfg)
    pattern.enter(0.0, drp_at(0.0, ex=-0.25))  # last seen to port
    centre = last_seen_bearing_rad(drp_at(0.0, ex=-0.25), cfg.hfov_deg)
    assert centre < 0.0 and pattern.command(0.0).yaw < 0.0  # first sweep towards it
    turns, widths, t = [], [], 0.0
    direction = pattern.direction
    while t < 60.0:
        t += 0.1
        pattern.tick(t)
        if pattern.direction != direction:
            direction = pattern.direction
            turns.append(pattern.heading_rad)
            widths.append(pattern.half_width_rad)
    # Turning points alternate about the centre, each farther out than the one before.
    offsets = [h - centre for h in turns]
    assert len(offsets) >= 4
    assert all(a * b < 0 for a, b in zip(offsets, offsets[1:], strict=False))
    assert all(abs(b) > abs(a) for a, b in zip(offsets, offsets[1:], strict=False))
    assert all(b > a for a, b in zip(widths, widths[1:], strict=False))
    assert offsets[0] == pytest.approx(-math.radians(30.0), abs=0.06)


def test_the_expanding_pattern_handed_nothing_keeps_turning_one_way():
    pattern = ExpandingSweep(SearchConfig(behaviour="expanding"))
    pattern.enter(0.0, None)
    for k in range(1, 600):
        pattern.tick(k * 0.1)
    assert pattern.sweeps == 0 and pattern.heading_rad > 2 * math.pi


def test_last_seen_bearing_is_the_pinhole_angle_of_the_target_point():
    d = drp_at(0.0, ex=0.5)  # the right edge of the image
    assert last_seen_bearing_rad(d, 64.0) == pytest.approx(math.radians(32.0))
    assert last_seen_bearing_rad(drp_at(0.0), 64.0) == 0.0
    assert W == d.image_width_px


def _machine(behaviour: str, handover: int = 3) -> StateMachine:
    # The configured direction is to port, so a turn to starboard can only come from a DRP.
    search = SearchConfig(behaviour=behaviour, yaw=-0.2, handover_min_observations=handover)
    return StateMachine(StateMachineConfig(search=search))


def test_the_state_machine_hands_the_last_drp_to_search_after_a_confirmed_approach():
    sm = _machine("last_seen")
    for k in range(5):  # five distinct observations, the diver drifting to starboard
        sm.observe(drp_at(k * 0.1, ex=0.1 * k, pd=0.3))
        sm.tick(k * 0.1)
    assert sm.state is State.APPROACH
    sm.tick(2.0)  # 1.6 s after the last DRP: lost
    assert sm.state is State.SEARCH
    assert sm.search.command(2.0).yaw > 0.0  # towards starboard, where it was last seen


def test_a_lone_false_positive_does_not_choose_the_search_direction():
    sm = _machine("last_seen")
    sm.tick(0.0)
    assert sm.state is State.SEARCH
    sm.observe(drp_at(0.1, ex=0.4, pd=0.3))  # one detection, far to starboard
    sm.tick(0.1)
    assert sm.state is State.APPROACH
    sm.tick(1.5)
    assert sm.state is State.SEARCH
    assert sm.search.command(1.5).yaw < 0.0  # the configured direction, not starboard
    relaxed = _machine("last_seen", handover=1)  # trusting one observation: starboard
    relaxed.tick(0.0)
    relaxed.observe(drp_at(0.1, ex=0.4, pd=0.3))
    relaxed.tick(0.1)
    relaxed.tick(1.5)
    assert relaxed.search.command(1.5).yaw > 0.0


def test_adroc_hands_search_the_drp_it_holds_and_reacquires_a_diver_lost_to_port():
    """Closed loop on the model plant: the diver is found ahead, then the vehicle is pushed
    to starboard at 1 rad/s for 1.2 s, so the diver leaves the view to port; 'last_seen'
    (and 'expanding') turns back to port and finds them again sooner than a sweep that
    keeps turning to starboard."""
    found = {}
    for behaviour in ("last_seen", "expanding", "sweep"):
        cfg = load_preset("paper").replace(**{"state_machine.search.behaviour": behaviour})
        adroc = Adroc(cfg)
        plant = Plant.facing_diver(8.0)
        run_closed_loop(adroc, plant, 1.5)
        assert adroc.state is State.APPROACH
        plant.push_rad_s = 1.0
        out = run_closed_loop(adroc, plant, 1.2)
        plant.push_rad_s = 0.0
        out += run_closed_loop(adroc, plant, 30.0)
        search_at = next(t for t, _, s in out if s is State.SEARCH)
        found[behaviour] = next(t for t, _, s in out if t > search_at and s is State.APPROACH)
    assert found["last_seen"] < found["sweep"] - 3.0
    assert found["expanding"] < found["sweep"] - 3.0


@pytest.mark.parametrize(("key", "value"), [("hfov_deg", 0.0), ("frames_in_view", 0),
                                            ("yaw_rate_full_rad_s", -1.0),
                                            ("expand_step_deg", 0.0),
                                            ("handover_min_observations", 0),
                                            ("surge_while_turning", 1.5),
                                            ("surge_while_turning", math.nan)])
def test_bad_search_values_are_rejected_with_their_keys(key, value):
    with pytest.raises(ConfigError, match=f"state_machine.search.{key}"):
        SearchConfig(**{key: value})


# -- surge while turning (state_machine.search.surge_while_turning) ---------------------------

def _searching(**search) -> StateMachine:
    sm = StateMachine(StateMachineConfig(search=SearchConfig(**search)))
    sm.tick(0.0)  # no diver: SEARCH
    assert sm.state is State.SEARCH
    return sm


def test_the_paper_searches_with_no_surge():
    sm = _searching()
    assert [sm.search_command(t).surge for t in (0.05, 0.5, 1.5)] == [0.0, 0.0, 0.0]


def test_the_surge_goes_with_every_turning_command_and_never_with_a_still_one():
    sm = _searching(surge_while_turning=-0.08)  # pulsed yaw: 1 s turning, 1.1 s still
    turning, still = sm.search_command(0.5), sm.search_command(1.5)
    assert (turning.surge, turning.yaw) == (-0.08, 0.2)
    assert still == Command.zero()
    sweep = _searching(behaviour="sweep", surge_while_turning=-0.08)
    assert all(sweep.search_command(t).surge == -0.08 for t in (0.0, 1.0, 7.0))
    sm.observe(drp_at(2.0, pd=0.5))
    sm.tick(2.0)  # the diver found: APPROACH, where the controller commands the surge
    assert sm.state is State.APPROACH and sm.search_command(2.0) == Command.zero()


def test_the_surge_while_turning_is_capped_as_every_command_is():
    cfg = load_preset("paper").replace(**{"state_machine.search.surge_while_turning": -0.9})
    adroc = Adroc(cfg)
    for k in range(6):  # frames with nobody in them: perception is fresh, no diver
        t = 0.1 * k
        adroc.observe(frame(t, boxes=[], poses=[]))
        cmd = adroc.step(t)
    assert adroc.state is State.SEARCH
    assert cmd.surge == -cfg.controller.speed_cap and cmd.yaw == pytest.approx(0.2)
