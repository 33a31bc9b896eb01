from __future__ import annotations

import json
import math

import pytest

from adroc.cli import main
from adroc.config import load_preset
from adroc.sim.closed_loop import run_adroc
from adroc.sim.env import DiverApproachEnv
from adroc.sim.scenario import Scenario
from adroc.types import Command, State

PAPER = load_preset("paper")


def _csv(result, tmp_path, name):
    path = tmp_path / name
    result.log.write_csv(path)
    return path.read_bytes()


def test_the_same_seed_gives_byte_identical_logs_and_different_seeds_differ(tmp_path):
    s = Scenario(distance_m=6.0, angle_deg=45.0, time_limit_s=20.0)
    a = _csv(run_adroc(s, PAPER, seed=11), tmp_path, "a.csv")
    b = _csv(run_adroc(s, PAPER, seed=11), tmp_path, "b.csv")
    c = _csv(run_adroc(s, PAPER, seed=12), tmp_path, "c.csv")
    assert a == b
    assert a != c


def test_gym_style_reset_and_step():
    env = DiverApproachEnv(Scenario(distance_m=3.0, time_limit_s=1.0, warmup_s=0.0))
    obs, info = env.reset(seed=3)
    assert obs.time_s == 0.0 and info["distance_m"] == pytest.approx(3.0, abs=0.4)
    frames, truncated, n = [], False, 0
    while not truncated:
        obs, terminated, truncated, info = env.step(Command(surge=0.5))
        frames += obs.frames
        n += 1
        assert not terminated
    assert n == 50  # 1 s at 0.02 s
    assert frames and all(f.timestamp_s <= obs.time_s for f in frames)
    assert info["distance_m"] < 3.0  # it moved towards the diver


def test_a_head_on_approach_from_3_m_concludes_near_the_ideal_distance():
    r = run_adroc(Scenario(distance_m=3.0, angle_deg=0.0), PAPER, seed=1, log=False)
    assert r.final_state is State.CONCLUDE and r.end_reason == "concluded"
    assert r.transitions[0].to_state is State.APPROACH
    assert abs(r.distance_at_conclude_m - r.ideal_distance_m) < 0.5


def test_a_turned_away_start_searches_first():
    r = run_adroc(Scenario(distance_m=6.0, angle_deg=90.0), PAPER, seed=2, log=False)
    assert r.transitions[0].to_state is State.SEARCH
    assert any(t.to_state is State.APPROACH for t in r.transitions)


def test_the_ideal_distance_follows_the_pinhole_and_the_pose_ratio():
    r = run_adroc(Scenario(distance_m=3.0, time_limit_s=1.0, shoulder_width_m=0.4), PAPER,
                  seed=1, log=False)
    f_px = 320 / math.tan(math.radians(40)) * 1.333  # 80 deg in air behind a flat port
    assert r.ideal_distance_m == pytest.approx(f_px * 0.4 / (0.2 * 640))


def test_a_push_yaws_the_vehicle_during_approach(tmp_path):
    s = Scenario(distance_m=9.0, push_deg=30.0, push_delay_s=1.0, time_limit_s=4.0,
                 max_search_entries=None)
    r = run_adroc(s, PAPER, seed=4)
    yaw = r.log.column("yaw_rad")
    assert math.degrees(yaw.min()) < -10.0  # pushed to port


def test_a_failed_thruster_and_a_current_change_the_run():
    base = run_adroc(Scenario(distance_m=6.0, time_limit_s=8.0), PAPER, seed=5)
    failed = run_adroc(Scenario(distance_m=6.0, time_limit_s=8.0, thruster_failure=0,
                                thruster_failure_time_s=1.0), PAPER, seed=5)
    current = run_adroc(Scenario(distance_m=6.0, time_limit_s=8.0,
                                 current_ned_m_s=(0.0, 0.3, 0.0)), PAPER, seed=5)
    y = base.log.column("y_m")
    assert not (failed.log.column("x_m")[-1] == pytest.approx(base.log.column("x_m")[-1]))
    assert current.log.column("y_m").max() > y.max() + 0.05


def test_commands_in_the_log_are_finite_and_within_the_cap():
    r = run_adroc(Scenario(distance_m=9.0, angle_deg=45.0, pool="cloudy"), PAPER, seed=6)
    for name in ("cmd_surge", "cmd_yaw", "cmd_pitch"):
        col = r.log.column(name)
        assert all(math.isfinite(v) and abs(v) <= 0.6 + 1e-12 for v in col)


def test_simulate_writes_summary_log_and_figures(tmp_path):
    pytest.importorskip("matplotlib")  # the figures
    out = tmp_path / "run"
    code = main(["simulate", "--distance", "6", "--angle", "45", "--pool", "clear",
                 "--shoulder-width", "0.40", "--preset", "paper", "--seed", "1",
                 "--out", str(out), "--time-limit", "40"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("success", "time_s", "final_distance_m", "final_state", "search_entries"):
        assert key in summary
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    assert {"time_s", "distance_m", "bearing_deg", "state", "cmd_surge", "drp_pseudo_distance",
            "box_x_min", "left_shoulder_x", "diver_heading_rad"} <= set(header)
    for name in ("timeline.png", "trajectory.png", "camera_view.gif"):
        assert (out / name).stat().st_size > 1000


def test_the_simulate_summary_has_what_the_drp_filter_gated():
    # The paper's pass-through gates nothing; adroc-plus's Kalman filter gates some outliers
    # on the way in (counts by reason: the README's "Outputs").
    from adroc.config import load_preset
    from adroc.sim.closed_loop import run_adroc

    scenario = Scenario(distance_m=6.0, angle_deg=45.0, shoulder_width_m=0.40)
    paper = run_adroc(scenario, load_preset("paper"), seed=1, log=False)
    plus = run_adroc(scenario, load_preset("adroc-plus"), seed=1, log=False)
    assert paper.filter_rejections == {}
    assert plus.filter_rejections and all(
        isinstance(v, int) and v > 0 for v in plus.filter_rejections.values())
    assert "pd_not_positive" not in plus.filter_rejections


def test_a_bad_scenario_names_the_key():
    from adroc.errors import ConfigError

    with pytest.raises(ConfigError, match="scenario.distance_m"):
        Scenario(distance_m=-1)
    with pytest.raises(ConfigError, match="scenario.diver_motion"):
        Scenario(diver_motion="dance")


def test_the_cheap_distance_equals_the_true_distance():
    env = DiverApproachEnv(Scenario(distance_m=5.0, angle_deg=30.0, warmup_s=0.0))
    env.reset(seed=2)
    for _ in range(40):
        env.step(Command(surge=0.4, yaw=0.2))
    assert env.distance_m() == pytest.approx(env.truth()[0], rel=1e-12)


def test_a_written_log_reads_back_to_the_same_bytes(tmp_path):
    from adroc.sim.log import read_log_csv

    r = run_adroc(Scenario(distance_m=3.0, time_limit_s=5.0), PAPER, seed=9)
    first = tmp_path / "a.csv"
    r.log.write_csv(first)
    again = tmp_path / "b.csv"
    read_log_csv(first).write_csv(again)
    assert again.read_bytes() == first.read_bytes()
    assert r.image_size_px == (640, 480)


def test_the_logged_box_is_the_one_the_estimator_uses() -> None:
    # log.csv records the box the DRP estimator takes from a detector output
    # (core.drp_input.select_diver_box), not merely the most confident one: with a
    # confidence floor, boxes below it leave the box columns empty.
    import dataclasses

    import numpy as np

    from adroc.config import load_preset
    from adroc.sim.closed_loop import run_adroc
    from adroc.sim.scenario import Scenario

    paper = load_preset("paper")
    floor = dataclasses.replace(paper, drp=dataclasses.replace(paper.drp, min_box_confidence=0.9))
    s = Scenario(distance_m=9.0, time_limit_s=6.0)
    runs = [run_adroc(s, c, seed=4, log=True) for c in (paper, floor)]
    conf = [r.log.column("box_confidence") for r in runs if r.log is not None]
    seen = [c[np.isfinite(c)] for c in conf]
    assert (seen[0] < 0.9).any() and (seen[1] >= 0.9).all()
    assert 0 < len(seen[1]) < len(seen[0])
