"""The run after CONCLUDE (``Scenario.after_conclude_s``): where the vehicle goes next."""

from __future__ import annotations

import dataclasses

import pytest

from adroc.config import load_preset
from adroc.errors import ConfigError
from adroc.sim.closed_loop import run_adroc
from adroc.sim.scenario import Scenario

PAPER = load_preset("paper")
HOLD = PAPER.replace(**{"state_machine.conclude_behaviour": "hold"})
TRIAL = Scenario(distance_m=6, angle_deg=45)


def test_running_on_after_conclude_changes_nothing_the_trial_rule_reads():
    plain = run_adroc(TRIAL, PAPER, seed=1, log=False)
    after = run_adroc(dataclasses.replace(TRIAL, after_conclude_s=4.0), PAPER, seed=1, log=False)
    assert plain.end_reason == "concluded" and plain.after_conclude is None
    for name in ("transitions", "end_time_s", "end_reason", "final_distance_m",
                 "distance_at_conclude_m", "min_distance_m", "search_entries"):
        assert getattr(after, name) == getattr(plain, name), name
    a = after.after_conclude
    assert a is not None and a.duration_s == pytest.approx(4.0, abs=0.03)
    assert a.min_distance_m <= after.min_distance_m


def test_the_papers_zero_command_at_conclude_lets_the_vehicle_coast_on_towards_the_diver():
    # The paper's CONCLUDE commands zero while the vehicle still surges: it coasts on.
    r = run_adroc(dataclasses.replace(TRIAL, after_conclude_s=5.0), PAPER, seed=1, log=False)
    a = r.after_conclude
    assert a is not None and r.distance_at_conclude_m is not None
    assert a.final_distance_m < r.distance_at_conclude_m - 0.3
    assert a.min_distance_m < r.min_distance_m - 0.3


def test_holding_station_at_conclude_keeps_the_vehicle_off_the_diver():
    stop = run_adroc(dataclasses.replace(TRIAL, after_conclude_s=5.0), PAPER, seed=1, log=False)
    hold = run_adroc(dataclasses.replace(TRIAL, after_conclude_s=5.0), HOLD, seed=1, log=False)
    assert stop.after_conclude is not None and hold.after_conclude is not None
    assert hold.after_conclude.min_distance_m > stop.after_conclude.min_distance_m + 0.3
    assert abs(hold.after_conclude.final_distance_m - hold.ideal_distance_m) < 0.5


def test_the_log_covers_the_time_after_conclude():
    r = run_adroc(dataclasses.replace(TRIAL, after_conclude_s=2.0), PAPER, seed=1, log=True)
    assert r.log is not None
    times = r.log.column("time_s")
    assert times[-1] == pytest.approx(r.end_time_s + 2.0, abs=0.05)
    assert r.log.text_column("state")[-1] == "CONCLUDE"


def test_no_conclusion_no_after_conclude():
    lost = Scenario(distance_m=6, angle_deg=45, time_limit_s=1.0, after_conclude_s=5.0)
    r = run_adroc(lost, PAPER, seed=1, log=False)
    assert r.end_reason == "time_limit" and r.after_conclude is None


@pytest.mark.parametrize("bad", [-1.0, 10.5, float("nan")])
def test_a_bad_after_conclude_time_is_a_config_error(bad):
    with pytest.raises(ConfigError, match="scenario.after_conclude_s"):
        Scenario(after_conclude_s=bad)


def test_simulate_reports_the_time_after_conclude(tmp_path, capsys):
    import json

    from adroc.cli import main

    out = tmp_path / "run"
    assert main(["simulate", "--distance", "6", "--angle", "45", "--seed", "1",
                 "--after-conclude", "3", "--out", str(out), "--no-figures"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"]["after_conclude_s"] == 3.0
    assert summary["after_conclude"]["duration_s"] == pytest.approx(3.0, abs=0.03)
    assert "3.0 s after CONCLUDE" in capsys.readouterr().out
    assert main(["simulate", "--after-conclude", "11", "--out", str(tmp_path / "x")]) != 0
    assert "scenario.after_conclude_s must be in [0.0, 10.0]" in capsys.readouterr().err


def test_closest_approach_to_every_diver_before_and_after_conclude():
    from adroc.sim.crowd_env import CrowdEnv
    from adroc.sim.scenario import DiverSpec

    scene = dataclasses.replace(TRIAL, after_conclude_s=3.0, others=(
        DiverSpec(bearing_deg=20.0, range_m=8.0, motion="static"),))
    r = run_adroc(scene, HOLD, seed=1, log=False, env=CrowdEnv(scene, truth_in_info=False))
    assert len(r.min_distance_each_m) == 2 and r.min_distance_each_m[0] == r.min_distance_m
    assert r.after_conclude is not None
    after = r.after_conclude.min_distance_each_m
    assert len(after) == 2
    assert all(a <= b for a, b in zip(after, r.min_distance_each_m, strict=True))
    alone = run_adroc(TRIAL, PAPER, seed=1, log=False)
    assert alone.min_distance_each_m == (alone.min_distance_m,)
