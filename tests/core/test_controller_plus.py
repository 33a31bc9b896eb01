"""ADROC+ controller behaviours (issue 15, item 3) on constructed inputs and a model plant."""

from __future__ import annotations

import math

import pytest
from conftest import drp_at
from model_plant import Plant, run_closed_loop

from adroc.config import ControllerConfig, PIDConfig, load_preset
from adroc.config.control import (
    GainScheduleConfig,
    ProximityGuardConfig,
    SurgeProfileConfig,
    YawFirstConfig,
)
from adroc.core.adroc import Adroc
from adroc.core.controller import ApproachController, yaw_first_scale
from adroc.core.pid import PID
from adroc.core.surge_profile import ModelSpeed, surge_profile_command
from adroc.errors import ConfigError
from adroc.types import State

# The surge profile with closing-speed feedback, as chosen on the model plant below.
PROFILE = {"controller.surge_profile.enabled": True,
           "controller.surge_profile.speed_gain": 1.0,
           "controller.surge_profile.lead_s": 0.2,
           "controller.surge_profile.speed_tau_s": 0.15}


def _paper(**changes):
    base = {"state_machine.conclude_behaviour": "hold"}  # regulate throughout: no stop
    return load_preset("paper").replace(**base, **changes)


def _approach(cfg, distance_m: float, bearing_deg: float = 0.0, seconds: float = 30.0,
              latency_s: float = 0.1) -> Plant:
    plant = Plant.facing_diver(distance_m, bearing_deg)
    run_closed_loop(Adroc(cfg), plant, seconds, latency_s=latency_s)
    return plant


def _time_to_band_s(plant: Plant, fraction: float = 0.1) -> float:
    ideal = plant.ideal_distance_m
    return next(t for t, d, _ in plant.log if abs(d - ideal) < fraction * ideal)


# -- defaults ---------------------------------------------------------------------------------
def test_every_new_controller_behaviour_is_off_by_default_and_in_both_presets():
    for cfg in (ControllerConfig(), load_preset("paper").controller,
                load_preset("released-code").controller):
        assert not cfg.schedule.enabled
        assert not cfg.surge_profile.enabled
        assert not cfg.yaw_first.enabled
        for axis in (cfg.surge, cfg.yaw, cfg.pitch):
            assert axis.integral_zone is None and not axis.conditional_integration


# -- the surge profile --------------------------------------------------------------------------
def test_the_surge_profile_is_capped_far_away_zero_at_the_ideal_distance_and_reverses_inside():
    cfg = SurgeProfileConfig(enabled=True)
    assert surge_profile_command(cfg, 0.1, 0.6) == 0.6          # 10x the ideal distance
    assert surge_profile_command(cfg, 1.0, 0.6) == 0.0
    assert surge_profile_command(cfg, 1.5, 0.6) < 0.0           # closer than ideal: back off
    assert surge_profile_command(cfg, 1.0 / 1.02, 0.6) > 0.0    # 2 % too far: a little forward


def test_the_surge_profile_is_the_steady_command_of_a_constant_deceleration_speed():
    cfg = SurgeProfileConfig(enabled=True, deceleration_m_s2=0.3, nominal_ideal_distance_m=1.5,
                             full_speed_m_s=1.5, speed_exponent=0.5, brake_zone=0.05)
    pd = 1.0 / 1.4  # 40 % beyond the ideal distance: 0.6 m to go at 1.5 m
    v = math.sqrt(2 * 0.3 * 0.6)
    assert surge_profile_command(cfg, pd, 1.0) == pytest.approx((v / 1.5) ** 2)


def test_the_surge_profile_rises_monotonically_with_distance_and_is_continuous_at_the_brake_zone():
    cfg = SurgeProfileConfig(enabled=True, brake_zone=0.05)
    es = [k / 1000 for k in range(0, 3000)]
    us = [surge_profile_command(cfg, 1.0 / (1.0 + e), 1.0) for e in es]
    assert all(b >= a for a, b in zip(us, us[1:], strict=False))
    edge = [surge_profile_command(cfg, 1.0 / (1.0 + e), 1.0) for e in (0.0499999, 0.0500001)]
    assert edge[0] == pytest.approx(edge[1], rel=1e-5)


@pytest.mark.parametrize("pd", [0.0, -1.0, math.nan, math.inf])
def test_the_surge_profile_gives_zero_for_a_pd_that_is_not_a_positive_number(pd):
    assert surge_profile_command(SurgeProfileConfig(enabled=True), pd, 0.6) == 0.0


def test_the_surge_profile_approach_overshoots_less_and_arrives_sooner_than_the_paper_gains():
    """Model plant (quadratic-drag surge, 0.1 s perception latency): from 3, 6 and 9 m the
    profile with speed feedback comes at most 0.1 m inside the ideal distance (the paper's
    P-only surge: about 0.33 m) and reaches the ±10 % band no later."""
    for distance_m in (3.0, 6.0, 9.0):
        paper = _approach(_paper(), distance_m)
        plus = _approach(_paper(**PROFILE), distance_m)
        ideal = plus.ideal_distance_m
        overshoot_paper = ideal - min(d for _, d, _ in paper.log)
        overshoot_plus = ideal - min(d for _, d, _ in plus.log)
        assert overshoot_plus <= 0.10, (distance_m, overshoot_plus)
        assert overshoot_paper > 0.25, (distance_m, overshoot_paper)  # the comparison is real
        assert _time_to_band_s(plus) <= _time_to_band_s(paper), distance_m
    # From 9 m the band is reached within 8.5 s (the paper's gains: about 9.3 s).
    assert _time_to_band_s(_approach(_paper(**PROFILE), 9.0)) < 8.5


def test_the_surge_profile_without_speed_feedback_arrives_sooner_but_does_not_remove_overshoot():
    profile_only = {"controller.surge_profile.enabled": True}
    paper = _approach(_paper(), 9.0)
    plus = _approach(_paper(**profile_only), 9.0)
    assert _time_to_band_s(plus) < _time_to_band_s(paper) - 1.0
    assert plus.ideal_distance_m - min(d for _, d, _ in plus.log) > 0.25


# -- yaw before surge ---------------------------------------------------------------------------
def test_yaw_first_scales_surge_from_one_to_zero_between_start_and_stop():
    cfg = YawFirstConfig(enabled=True, start=0.1, stop=0.3)
    assert [yaw_first_scale(cfg, e) for e in (0.0, 0.1, 0.2, 0.3, 0.5, -0.2)] == \
        pytest.approx([1.0, 1.0, 0.5, 0.0, 0.0, 0.5])


def test_yaw_first_holds_surge_while_the_diver_is_at_the_edge_of_the_view():
    cfg = ControllerConfig(min_samples=1,
                           yaw_first=YawFirstConfig(enabled=True, start=0.1, stop=0.25))
    c = ApproachController(cfg)
    c.enable(True)
    edge = c.update(drp_at(0.0, ex=0.4, pd=0.3), 0.0)
    assert edge.surge == 0.0 and edge.yaw > 0.0
    c.reset()
    centred = c.update(drp_at(1.0, ex=0.05, pd=0.3), 1.0)
    assert centred.surge == pytest.approx(0.5 * 0.7)


def test_yaw_first_turns_to_the_diver_before_driving_on_the_model_plant():
    """Start 6 m out with the diver 28 deg to starboard (the view's edge is 32 deg): with
    yaw first the vehicle has turned to within |error_yaw| 0.1 of the diver before it has
    driven 0.3 m; with the paper's controller it is still 15 deg off by then."""
    def bearing_after_0_3_m(on: bool) -> float:
        plant = _approach(_paper(**{"controller.yaw_first.enabled": on}), 6.0,
                          bearing_deg=28.0, seconds=20.0)
        assert max(abs(b) for _, _, b in plant.log) < math.radians(32.0)  # never lost
        return abs(next(b for _, d, b in plant.log if d < 6.0 - 0.3))

    start_bearing = math.atan(0.1 * 2 * math.tan(math.radians(32.0)))  # |error_yaw| = 0.1
    assert bearing_after_0_3_m(True) < start_bearing
    assert bearing_after_0_3_m(False) > math.radians(12.0)


# -- gain schedule --------------------------------------------------------------------------------
def test_the_gain_schedule_interpolates_each_axis_over_pd_and_holds_beyond_the_ends():
    sch = GainScheduleConfig(enabled=True, pd_low=0.2, pd_high=0.6, yaw_at_low=0.5)
    cfg = ControllerConfig(min_samples=1, schedule=sch, yaw=PIDConfig(kp=0.8))
    for pd, scale in ((0.1, 0.5), (0.2, 0.5), (0.4, 0.75), (0.6, 1.0), (3.0, 1.0)):
        c = ApproachController(cfg)
        c.enable(True)
        cmd = c.update(drp_at(0.0, ex=0.2, pd=pd), 0.0)
        assert cmd.yaw == pytest.approx(0.8 * 0.2 * scale), pd
        assert cmd.surge == pytest.approx(max(-0.6, min(0.6, 0.5 * (1 - pd))))  # unscheduled
    off = ApproachController(ControllerConfig(min_samples=1,
                                              schedule=GainScheduleConfig(yaw_at_low=0.5),
                                              yaw=PIDConfig(kp=0.8)))
    off.enable(True)
    assert off.update(drp_at(0.0, ex=0.2, pd=0.1), 0.0).yaw == pytest.approx(0.16)


def test_a_scaled_pid_scales_all_three_terms_and_stays_within_its_limit():
    cfg = PIDConfig(kp=1.0, ki=0.5, kd=0.2, derivative_tau_s=0.0)
    a, b = PID(cfg, 10.0), PID(cfg, 10.0)
    for k, e in enumerate((0.1, 0.3, 0.2)):
        ua = a.update(e, 0.0 if k == 0 else 0.1)
        ub = b.update(e, 0.0 if k == 0 else 0.1, scale=0.5)
        assert ub == pytest.approx(0.5 * ua)
    capped = PID(cfg, 0.6)
    assert capped.update(5.0, 0.0, scale=3.0) == 0.6


@pytest.mark.parametrize(("bad", "key"), [
    ({"pd_low": 0.5, "pd_high": 0.5}, "controller.schedule.pd_high"),
    ({"pd_low": 0.0}, "controller.schedule.pd_low"),
    ({"yaw_at_low": -1.0}, "controller.schedule.yaw_at_low"),
    ({"surge_at_high": "fast"}, "controller.schedule.surge_at_high"),
    ({"enabled": 1}, "controller.schedule.enabled"),
])
def test_a_bad_gain_schedule_is_rejected_with_its_key(bad, key):
    from adroc.config import config_from_dict
    with pytest.raises(ConfigError, match=key):
        config_from_dict({"controller": {"schedule": bad}})


def test_bad_profile_and_yaw_first_values_are_rejected_with_their_keys():
    with pytest.raises(ConfigError, match="controller.surge_profile.deceleration_m_s2"):
        SurgeProfileConfig(deceleration_m_s2=0.0)
    with pytest.raises(ConfigError, match="controller.yaw_first.stop"):
        YawFirstConfig(start=0.3, stop=0.2)


# -- integral action ------------------------------------------------------------------------------
def test_the_integral_zone_integrates_only_near_the_setpoint():
    pid = PID(PIDConfig(kp=0.0, ki=1.0, integral_zone=0.1), 1.0)
    pid.update(0.5, 0.0)
    pid.update(0.5, 1.0)            # outside the zone: no integral
    assert pid.components.i == 0.0
    pid.update(0.05, 1.0)           # inside: integrates
    assert pid.components.i == pytest.approx(0.05)


def test_conditional_integration_does_not_wind_up_while_saturated():
    cfg = dict(kp=1.0, ki=1.0, integral_limit=10.0)
    plain = PID(PIDConfig(**cfg), 0.6)
    conditional = PID(PIDConfig(**cfg, conditional_integration=True), 0.6)
    for k in range(50):  # 5 s with the output pinned at the limit by a large error
        plain.update(1.0, 0.0 if k == 0 else 0.1)
        conditional.update(1.0, 0.0 if k == 0 else 0.1)
    assert plain.components.i > 4.0
    assert conditional.components.i == 0.0
    # When the error reverses, the conditional PID leaves saturation at once.
    assert conditional.update(-0.1, 0.1) < 0.0
    assert plain.update(-0.1, 0.1) == 0.6


def test_the_integral_is_reset_when_the_controller_is_enabled_and_on_a_stale_drp():
    cfg = ControllerConfig(min_samples=1, yaw=PIDConfig(kp=0.0, ki=1.0))
    c = ApproachController(cfg)
    c.enable(True)
    for k in range(5):
        c.update(drp_at(k * 0.1, ex=0.2), k * 0.1)
    assert c.yaw.components.i > 0.0
    c.update(drp_at(0.4, ex=0.2), 2.0)   # 1.6 s old: stale
    assert c.yaw.components.i == 0.0


# -- conclude hold --------------------------------------------------------------------------------
def test_conclude_hold_keeps_station_on_the_model_plant_and_stop_drifts_on():
    """After CONCLUDE, 'hold' keeps regulating: with a diver who drifts away at 5 cm/s for
    20 s it ends within 0.3 m of the ideal distance; 'stop' coasts on with the speed it
    concluded at and the diver drifts, ending more than 0.8 m off."""
    results = {}
    for behaviour in ("stop", "hold"):
        cfg = load_preset("paper").replace(**{"state_machine.conclude_behaviour": behaviour})
        adroc = Adroc(cfg)
        plant = Plant.facing_diver(4.0)
        run_closed_loop(adroc, plant, 15.0)
        assert adroc.state is State.CONCLUDE
        plant.diver_speed_m_s = -0.05  # away from the vehicle, along -x
        out = run_closed_loop(adroc, plant, 20.0)
        assert all(s is State.CONCLUDE for _, _, s in out)
        results[behaviour] = plant.distance_m() - plant.ideal_distance_m
    assert abs(results["hold"]) < 0.3
    assert abs(results["stop"]) > 0.8


def _held(hold_max: float | None, diver_speed_m_s: float) -> list:
    cfg = load_preset("paper").replace(**{"state_machine.conclude_behaviour": "hold",
                                          "state_machine.hold_max_surge": hold_max})
    adroc = Adroc(cfg)
    plant = Plant.facing_diver(4.0)
    approach = run_closed_loop(adroc, plant, 15.0)
    assert adroc.state is State.CONCLUDE
    plant.diver_speed_m_s = diver_speed_m_s  # + towards -x: away from the vehicle
    return approach, run_closed_loop(adroc, plant, 6.0)


def test_hold_max_surge_caps_forward_surge_at_conclude_only_and_lets_it_back_away():
    # (the paper's P-only surge reaches about 0.085 in these 6 s: a cap of 0.03 binds)
    approach, away = _held(0.03, -0.3)  # the diver swims off at 0.3 m/s
    assert max(c.surge for _, c, s in approach if s is State.APPROACH) > 0.03  # not capped
    held = [c.surge for _, c, s in away if s is State.CONCLUDE]
    assert held and max(held) == pytest.approx(0.03)
    _, uncapped = _held(None, -0.3)
    assert max(c.surge for _, c, _ in uncapped) > 0.08  # without the key it chases harder
    _, towards = _held(0.03, 0.2)  # the diver comes at the vehicle: backing off is not cut
    assert min(c.surge for _, c, _ in towards) < -0.03


def test_hold_max_surge_is_checked():
    from adroc.config import StateMachineConfig

    with pytest.raises(ConfigError, match="state_machine.hold_max_surge"):
        StateMachineConfig(hold_max_surge=1.5)
    with pytest.raises(ConfigError, match="state_machine.hold_max_surge"):
        StateMachineConfig(hold_max_surge=math.inf)
    with pytest.raises(ConfigError, match="state_machine.hold_max_surge"):
        StateMachineConfig(hold_max_surge=0.0)  # 0 is "not set" in a ROS 2 parameter file


def test_conclude_hold_still_zeroes_every_command_when_perception_goes_stale():
    cfg = load_preset("paper").replace(**{"state_machine.conclude_behaviour": "hold"})
    adroc = Adroc(cfg)
    plant = Plant.facing_diver(4.0)
    run_closed_loop(adroc, plant, 15.0)
    assert adroc.state is State.CONCLUDE
    stop_s = plant.t_s
    out = run_closed_loop(adroc, plant, 3.0, perception_until_s=stop_s)
    timeout_s = cfg.watchdog.perception_timeout_s + 1.0 / cfg.controller.rate_hz
    late = [cmd for t, cmd, _ in out if t > stop_s + 0.1 + timeout_s]  # + the frames' latency
    assert late and all(c.surge == c.yaw == c.pitch == 0.0 for c in late)


# -- the proximity guard ----------------------------------------------------------------------
def _guarded(pd: float, *, box_pd: float | None = None, limit: float = 1.5, reverse: float = 1.0):
    import dataclasses

    from adroc.types import PDComponents

    cfg = load_preset("paper").controller
    cfg = dataclasses.replace(cfg, proximity_guard=ProximityGuardConfig(limit, reverse))
    c = ApproachController(cfg)
    c.enable(True)
    cmd = None
    for k in range(4):  # past min_samples
        d = dataclasses.replace(drp_at(0.1 * k, ex=0.1, pd=pd),
                                components=PDComponents(box_pd, 0.1 * k, pd, 0.1 * k))
        cmd = c.update(d, 0.1 * k)
    return cmd, cfg.speed_cap


def test_the_proximity_guard_backs_off_at_the_cap_when_any_pd_says_the_diver_is_near():
    near, cap = _guarded(1.6)
    assert near.surge == -cap and near.yaw > 0  # yaw still turns to the diver
    boxed, _ = _guarded(0.9, box_pd=2.0)  # the fused PD says far, the raw box says near
    assert boxed.surge == -cap
    half, _ = _guarded(1.6, reverse=0.5)
    assert half.surge == pytest.approx(-0.5 * cap)
    far, _ = _guarded(1.4)  # under the limit: the surge loop's own (reverse) command
    assert -cap < far.surge < 0


def test_the_proximity_guard_is_off_by_default_and_rejects_bad_values():
    assert load_preset("paper").controller.proximity_guard.max_pseudo_distance == 0.0
    assert load_preset("adroc-plus").controller.proximity_guard.max_pseudo_distance == 0.0
    for kwargs, key in (({"max_pseudo_distance": 0.8}, "max_pseudo_distance"),
                        ({"max_pseudo_distance": -1.0}, "max_pseudo_distance"),
                        ({"max_pseudo_distance": 1.5, "reverse_command": 0.0},
                         "reverse_command"),
                        ({"max_pseudo_distance": 1.5, "reverse_command": math.nan},
                         "reverse_command")):
        with pytest.raises(ConfigError, match=f"controller.proximity_guard.{key}"):
            ProximityGuardConfig(**kwargs)


# -- the recede limit ---------------------------------------------------------------------------
def _receding(pds, *, rate: float = 0.5, dt: float = 0.1):
    """Surge commands of the paper's controller fed ``pds`` every ``dt``, with the limit."""
    cfg = load_preset("paper").replace(**{"controller.max_recede_per_s": rate}).controller
    c = ApproachController(cfg)
    c.enable(True)
    return [c.update(drp_at(dt * k, pd=pd), dt * k).surge for k, pd in enumerate(pds)], c


def test_the_recede_limit_holds_a_pd_that_suddenly_reads_far_and_lets_it_go_at_its_rate():
    from adroc.core.controller import RecedeLimit

    r = RecedeLimit(0.5)
    assert r.limit(1.5, 0.0) == 1.5
    # 1/PD may grow by 0.5 a second: from 1/1.5, after 0.2 s at most 1/1.5 + 0.1.
    assert r.limit(0.4, 0.2) == pytest.approx(1.0 / (1.0 / 1.5 + 0.1))
    assert r.limit(0.4, 1.2) == pytest.approx(1.0 / (1.0 / 1.5 + 0.6))
    assert r.limit(0.4, 4.0) == 0.4  # by now a real move away is possible: unchanged
    assert r.limit(2.0, 4.1) == 2.0  # nearer: at once
    assert r.limited == 2
    assert math.isnan(r.limit(math.nan, 4.2))  # the controller resets on it
    assert r.limit(0.0, 4.3) == pytest.approx(1.0 / (0.5 + 0.5 * 0.2))  # <= 0: far, limited
    assert r.limit(0.3, 1.0) == 0.3  # a clock gone back: nothing to allow for


def test_the_recede_limit_keeps_the_vehicle_from_charging_a_diver_who_suddenly_reads_far():
    pds = [1.5] * 5 + [0.4] * 5  # near, then (side on) far for 0.5 s
    free, _ = _receding(pds, rate=0.0)
    held, c = _receding(pds)
    assert free[-1] > 0.2  # the paper's controller surges at the far reading
    assert all(s <= 0.0 for s in held)  # with the limit it never surges forward
    assert c.recede_limited == 5 and _receding(pds, rate=0.0)[1].recede_limited == 0
    assert c.config.max_recede_per_s == 0.5
    approaching = [0.3, 0.5, 0.8, 1.0, 1.2]  # nearer readings are never held
    assert _receding(approaching)[0] == _receding(approaching, rate=0.0)[0]


@pytest.mark.parametrize("pd", [0.0, -0.2, math.nan, math.inf])
def test_with_the_recede_limit_a_pd_that_is_no_distance_still_gives_zero_and_a_reset(pd):
    # The PD is judged before the limit: the limit would otherwise turn it into a held,
    # positive PD for the controller to act on.
    surges, c = _receding([1.5] * 3 + [pd])
    assert surges[-1] == 0.0 and c.surge.samples == 0 and c.recede_limited == 0


def test_the_recede_limit_is_off_by_default_and_rejects_bad_values():
    for name in ("paper", "released-code", "adroc-plus"):
        assert load_preset(name).controller.max_recede_per_s == 0.0
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(ConfigError, match="controller.max_recede_per_s"):
            ControllerConfig(max_recede_per_s=bad)


# -- the closing speed predicted from the commands (speed_model_accel_m_s2) ---------------------
MODEL = {"controller.surge_profile.enabled": True,
         "controller.surge_profile.speed_gain": 1.0,
         "controller.surge_profile.speed_model_accel_m_s2": 3.5}  # LoCO: 2 x 23.15 N / 13.2 kg


MODEL_PROFILE = SurgeProfileConfig(enabled=True, speed_gain=1.0, speed_model_accel_m_s2=3.5)


def _model_speed_after(surge: float, seconds: float, v0: float = 0.0) -> float:
    cfg = MODEL_PROFILE
    model = ModelSpeed()
    model.speed_m_s = v0
    model.advance(cfg, surge, 0.0)
    for k in range(1, int(round(seconds / 0.05)) + 1):
        model.advance(cfg, surge, 0.05 * k)
    return model.speed_m_s


def test_the_model_speed_settles_at_the_steady_speed_the_profile_assumes():
    # full_speed_m_s 1.5, speed_exponent 0.5: a command u holds 1.5 sqrt(u)
    assert _model_speed_after(0.25, 5.0) == pytest.approx(0.75, rel=1e-3)
    assert _model_speed_after(1.0, 5.0) == pytest.approx(1.5, rel=1e-3)
    assert _model_speed_after(-0.25, 5.0) == pytest.approx(-0.75, rel=1e-3)


def test_the_model_speed_coasts_down_on_drag_and_brakes_faster_in_reverse():
    coast = _model_speed_after(0.0, 0.3, v0=0.6)
    brake = _model_speed_after(-0.2, 0.3, v0=0.6)
    assert 0.0 < brake < coast < 0.6
    # quadratic drag alone: v(t) = v0 / (1 + v0 a t / full^2)
    assert coast == pytest.approx(0.6 / (1.0 + 0.6 * 3.5 * 0.3 / 1.5 ** 2), rel=1e-2)


@pytest.mark.parametrize("t", [math.nan, -1.0, 0.0])
def test_a_clock_that_does_not_advance_only_re_anchors_the_model(t):
    cfg = MODEL_PROFILE
    model = ModelSpeed()
    model.speed_m_s = 0.5
    model.advance(cfg, 1.0, 0.0)
    assert model.advance(cfg, 1.0, t) == 0.5


def test_a_long_gap_is_taken_as_two_seconds_and_the_speed_stays_finite():
    cfg = SurgeProfileConfig(enabled=True, speed_gain=1.0, speed_model_accel_m_s2=100.0)
    model = ModelSpeed()
    model.advance(cfg, 1.0, 0.0)
    v = model.advance(cfg, 1.0, 1e9)
    assert math.isfinite(v) and v == pytest.approx(1.5, rel=1e-3)


def test_a_vehicle_the_model_knows_to_be_fast_brakes_in_reverse():
    """Three seconds at the speed cap far out, then a PD 10 % beyond ideal: the profile alone
    asks for its steady command (forward), the predicted speed (about 1.2 m/s against a
    planned 0.3 m/s) for reverse thrust."""
    def command_near(changes):
        cfg = load_preset("paper").replace(**changes).controller
        c = ApproachController(cfg)
        c.enable(True)
        for k in range(61):
            c.update(drp_at(0.05 * k, pd=0.3), 0.05 * k)
        return c.update(drp_at(3.1, pd=1.0 / 1.1), 3.1).surge

    assert command_near({"controller.surge_profile.enabled": True}) > 0.0
    assert command_near(MODEL) < -0.3


def test_the_model_speed_approach_overshoots_little_on_the_model_plant():
    """The model plant is the model (LoCO's drag and thrust), so this bounds the controller,
    not the model: from 3, 6 and 9 m at most 0.1 m inside the ideal distance (measured:
    0.06-0.07 m; the 0.1 s perception latency), against more than 0.25 m for the profile
    alone (0.37-0.38 m)."""
    for distance_m in (3.0, 6.0, 9.0):
        alone = _approach(_paper(**{"controller.surge_profile.enabled": True}), distance_m)
        model = _approach(_paper(**MODEL), distance_m)
        ideal = model.ideal_distance_m
        assert ideal - min(d for _, d, _ in model.log) <= 0.10, distance_m
        assert ideal - min(d for _, d, _ in alone.log) > 0.25, distance_m


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, 1e6])
def test_a_bad_model_acceleration_is_a_config_error_naming_the_key(bad):
    with pytest.raises(ConfigError, match="speed_model_accel_m_s2"):
        SurgeProfileConfig(enabled=True, speed_model_accel_m_s2=bad)


def test_a_model_acceleration_without_a_speed_gain_is_a_config_error():
    with pytest.raises(ConfigError, match="needs speed_gain"):
        SurgeProfileConfig(enabled=True, speed_model_accel_m_s2=3.5)
