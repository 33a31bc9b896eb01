"""The figures show what they claim: checked on the data behind them and their metadata."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")
from PIL import Image  # noqa: E402  (Pillow comes with matplotlib)

from adroc.config import load_preset  # noqa: E402
from adroc.experiments.experiment import _timeline_title  # noqa: E402
from adroc.experiments.figures import success_figure, time_figure  # noqa: E402
from adroc.experiments.protocol import pool_protocol  # noqa: E402
from adroc.experiments.summary import PAPER_TABLE, summarize  # noqa: E402
from adroc.experiments.trials import scenario_for  # noqa: E402
from adroc.sim.closed_loop import run_adroc  # noqa: E402
from adroc.sim.diver.body import KEYPOINT_NAMES  # noqa: E402
from adroc.sim.scenario import Scenario  # noqa: E402
from adroc.viz.sim_plots import (  # noqa: E402
    camera_animation,
    timeline_figure,
    trajectory_figure,
)

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"
PAPER = load_preset("paper")


def _rows(name: str) -> list[dict[str, str]]:
    with (RESULTS / name / "trials.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def _dpi(path: Path) -> float:
    return float(Image.open(path).info["dpi"][0])


def test_the_success_figure_draws_the_papers_interval_and_both_ns(tmp_path):
    rows = _rows("pool-paper")
    drawn = success_figure(summarize(rows), tmp_path / "s.png", label="simulation, preset 'paper'")
    for section, bars in drawn["groups"].items():
        for bar in bars:
            rate, lo, hi, n = bar["paper"]
            assert rate == PAPER_TABLE[section][bar["key"]][0]
            assert lo < rate < hi and hi - lo > 0.1  # n = 54 or 108: a wide interval
            assert n == (108 if bar["key"] == "clear" else 54)
            assert bar["ours"][3] == (108 if bar["key"] == "clear" else 54)
    assert _dpi(tmp_path / "s.png") >= 150


def test_the_time_figure_boxes_successes_only_and_shows_failures_apart(tmp_path):
    rows = _rows("pool-paper")
    drawn = time_figure(rows, tmp_path / "t.png")
    groups = drawn["groups"]
    assert [g["name"] for g in groups] == ["3 m", "6 m", "9 m"]
    assert sum(len(g["time_s"]["success"]) for g in groups) == sum(r["success"] == "1"
                                                                   for r in rows)
    assert sum(len(g["time_s"]["failure"]) for g in groups) == sum(r["success"] == "0"
                                                                   for r in rows)
    three = [float(r["time_s"]) for r in rows if r["distance_m"] == "3.0" and r["success"] == "1"]
    assert sorted(groups[0]["time_s"]["success"]) == sorted(three)
    assert drawn["paper_mean_s"] == [21.0, 28.0, 29.0]
    assert _dpi(tmp_path / "t.png") >= 150


def test_the_limits_time_figure_keeps_each_part_apart(tmp_path):
    rows = _rows("limits-paper")
    drawn = time_figure(rows, tmp_path / "t.png")
    parts = {r["experiment"] for r in rows}
    for g in drawn["groups"]:
        assert sum(g["name"].startswith(p + " ") for p in parts) == 1, g["name"]
    assert "paper_mean_s" not in drawn  # the paper's pool means do not apply to these parts


def test_a_timeline_has_the_true_distance_the_band_and_only_the_states_it_shows(tmp_path):
    r = run_adroc(Scenario(distance_m=6, angle_deg=45), PAPER, seed=1)
    w, h = r.image_size_px
    drawn = timeline_figure(r.log, tmp_path / "tl.png", width_px=w, height_px=h,
                            ideal_distance_m=r.ideal_distance_m)
    assert drawn["distance_trace"]
    assert drawn["band_m"] == pytest.approx([r.ideal_distance_m - 0.5, r.ideal_distance_m + 0.5])
    assert drawn["legend_states"] == ["SEARCH", "APPROACH"]  # no INIT, no empty CONCLUDE band
    assert drawn["final_instant_state"] == "CONCLUDE"  # drawn as a line instead
    assert _dpi(tmp_path / "tl.png") >= 150


def test_a_search_failure_timeline_marks_the_third_search(tmp_path):
    row = next(r for r in _rows("pool-paper") if r["failure"] == "search")
    spec = next(s for s in pool_protocol(2) if s.key == row["key"])
    r = run_adroc(scenario_for(spec), PAPER, seed=int(row["seed"]))
    w, h = r.image_size_px
    drawn = timeline_figure(r.log, tmp_path / "tl.png", width_px=w, height_px=h,
                            ideal_distance_m=r.ideal_distance_m, title=_timeline_title(spec, row))
    assert drawn["final_instant_state"] == "SEARCH"
    assert drawn["title"].count("failure") == 1 and "third SEARCH" in drawn["title"]


def test_the_trajectory_legend_names_the_arrows_and_marks_the_switch_to_approach(tmp_path):
    r = run_adroc(Scenario(distance_m=6, angle_deg=45), PAPER, seed=1)
    drawn = trajectory_figure(r.log, tmp_path / "tr.png", ideal_distance_m=r.ideal_distance_m)
    assert {"vehicle heading", "diver facing", "SEARCH → APPROACH"} <= set(drawn["legend"])
    assert drawn["approach_at_s"] == pytest.approx(r.transitions[1].time_s, abs=0.021)
    assert _dpi(tmp_path / "tr.png") >= 150


def test_the_camera_view_has_a_colour_key_a_latency_note_and_the_cameras_size(tmp_path):
    r = run_adroc(Scenario(distance_m=3, time_limit_s=1.0), PAPER, seed=1, view_every_s=0.25)
    w, h = r.image_size_px
    drawn = camera_animation(r.log.view, tmp_path / "v.gif", width_px=w, height_px=h,
                             keypoint_names=KEYPOINT_NAMES, fps=10.0)
    assert "detector box (delivered)" in drawn["legend"] and "ms after capture" in \
        drawn["latency_note"]
    assert Image.open(tmp_path / "v.gif").size == (w, h) == (640, 480)
    assert drawn["fps"] == 10


def test_a_cell_at_100_percent_draws_without_error(tmp_path):
    # At 100 % the Wilson upper bound was once 1 - 1e-16, and matplotlib refused the tiny
    # negative bar (found running the adroc-plus preset: a traceback instead of success.png).
    rows = [dict(r, success="1", failure="") for r in _rows("pool-paper")]
    summary = summarize(rows)
    assert summary["overall"]["success_rate"] == 1.0
    drawn = success_figure(summary, tmp_path / "s.png", label="all successes")
    assert all(b["ours"][0] == 1.0 for bars in drawn["groups"].values() for b in bars)
    assert (tmp_path / "s.png").stat().st_size > 0
