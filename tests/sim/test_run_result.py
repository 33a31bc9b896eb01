"""What a run reports: success by the trial rule, the start distance, and its rejected inputs."""

from __future__ import annotations

import pytest

from adroc.config import load_preset
from adroc.core.adroc import Adroc
from adroc.experiments.rules import classify_trial
from adroc.sim.closed_loop import RunResult, SimResult, run_adroc
from adroc.sim.env import DiverApproachEnv
from adroc.sim.scenario import Scenario
from adroc.types import Command

PAPER = load_preset("paper")


def test_success_and_failure_come_from_the_experiments_trial_rule():
    ok = run_adroc(Scenario(distance_m=6, angle_deg=45), PAPER, seed=1, log=False)
    early = run_adroc(Scenario(distance_m=9, angle_deg=90), PAPER, seed=1, log=False)
    for r in (ok, early):
        rule = classify_trial(r.transitions, end_time_s=r.end_time_s,
                              distance_at_conclude_m=r.distance_at_conclude_m,
                              ideal_distance_m=r.ideal_distance_m)
        assert (r.success, r.failure) == (rule.success, rule.failure)
    assert ok.success and ok.failure is None
    # 'concluded' is not success: this one concluded 4.86 m out, far beyond ideal + 0.5 m.
    assert early.end_reason == "concluded" and not early.success
    assert early.failure == "early_conclusion"
    assert RunResult is SimResult


def test_the_start_distance_is_camera_to_shoulders_not_the_scenario_separation():
    head_on = run_adroc(Scenario(distance_m=6, angle_deg=0), PAPER, seed=1, log=False)
    side_on = run_adroc(Scenario(distance_m=6, angle_deg=90), PAPER, seed=1, log=False)
    # LoCO's camera sits 0.29 m ahead of its centre: nearer head-on, hardly nearer side-on.
    assert head_on.start_distance_m == pytest.approx(6 - 0.29, abs=0.05)
    assert side_on.start_distance_m == pytest.approx(6.0, abs=0.05)


def test_out_of_order_frames_in_a_clean_run_are_ones_the_latency_let_the_other_module_overtake():
    # Detector (75 ms) and pose (110 ms) latencies differ, and spikes delay frames now and
    # then: a frame captured before one that has already been used is refused, by design.
    env = DiverApproachEnv(Scenario(distance_m=6, angle_deg=45), truth_in_info=False)
    obs, _ = env.reset(seed=1)
    adroc = Adroc(PAPER)
    t, newest, overtaken, frames = obs.time_s, -1.0, 0, obs.frames
    for _ in range(1000):  # 20 s
        for f in frames:
            overtaken += f.timestamp_s < newest
            newest = max(newest, f.timestamp_s)
            adroc.observe(f, t)
        adroc.step(t)
        t, frames = env.advance(Command.zero())
    counts = dict(adroc.estimator.rejections.counts)
    assert set(counts) == {"frame_out_of_order"}
    assert 0 < counts["frame_out_of_order"] <= overtaken


def test_the_run_stops_and_is_judged_by_one_search_limit() -> None:
    # The closed loop stops at the scenario's search limit, and its outcome is judged by that
    # same limit (a scenario without a limit is not a 'search' failure at the third entry).
    from adroc.sim.trial_rule import end_of_trial
    from adroc.types import State

    assert end_of_trial(State.CONCLUDE, 0) == "concluded"
    assert end_of_trial(State.SEARCH, 3) == "search_limit"
    assert end_of_trial(State.SEARCH, 3, None) is None
    assert end_of_trial(State.APPROACH, 2) is None
    s = Scenario(distance_m=9.0, angle_deg=90.0, pool="cloudy", max_search_entries=None,
                 time_limit_s=20.0)
    r = run_adroc(s, load_preset("paper"), seed=0, log=False)
    assert r.search_entries > 2 and r.end_reason != "search_limit"
    assert r.outcome.failure != "search"
