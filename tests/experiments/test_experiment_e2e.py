"""A reduced pool protocol through the real simulator, end to end."""

from __future__ import annotations

import csv
import json

import pytest

from adroc.cli import main
from adroc.config import load_preset
from adroc.experiments.experiment import run_experiment
from adroc.experiments.protocol import pool_protocol
from adroc.experiments.trials import TRIAL_COLUMNS


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    pytest.importorskip("matplotlib")  # the figures
    # One clear and one cloudy diver, every distance and angle, one repeat: 18 trials.
    specs = [s for s in pool_protocol(repeats=1) if s.diver_id in ("D1", "D2")]
    out = tmp_path_factory.mktemp("pool")
    outcome = run_experiment("pool", load_preset("paper"), out, seed=5, workers=2,
                             progress=False, specs=specs)
    return specs, out, outcome


def test_a_reduced_protocol_writes_every_output(reduced):
    specs, out, outcome = reduced
    assert outcome.complete
    for name in ("trials.csv", "summary.json", "table.md", "success.png", "times.png"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "timeline_success.png").exists() or (out / "timeline_failure.png").exists()
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert [r["key"] for r in rows] == [s.key for s in specs]
    assert set(rows[0]) == set(TRIAL_COLUMNS)


def test_trial_rows_obey_the_rules(reduced):
    _, out, _ = reduced
    for r in csv.DictReader((out / "trials.csv").open()):
        ok = r["success"] == "1"
        assert (r["failure"] == "") == ok
        if r["failure"] == "search":
            assert int(r["search_entries"]) == 3
        elif r["final_state"] == "CONCLUDE":
            err = float(r["distance_at_conclude_m"]) - float(r["ideal_distance_m"])
            assert (abs(err) <= 0.5) == ok
        if r["failure"] == "no_conclusion":
            assert float(r["time_s"]) >= 120.0 - 1e-6
        assert float(r["time_s"]) >= float(r["time_lower_bound_s"]) * 0.5
        assert float(r["min_distance_m"]) > 0
        if r["final_state"] == "CONCLUDE":  # the 5 s after CONCLUDE are in the row
            assert 0 < float(r["min_distance_after_conclude_m"]) <= float(r["min_distance_m"])
            assert float(r["distance_after_conclude_m"]) > 0
            assert float(r["speed_after_conclude_m_s"]) >= 0
        else:
            assert r["min_distance_after_conclude_m"] == r["distance_after_conclude_m"] == ""


def test_the_table_counts_the_time_after_conclude(reduced):
    _, out, _ = reduced
    rows = list(csv.DictReader((out / "trials.csv").open()))
    s = json.loads((out / "summary.json").read_text())["overall"]
    near = sum(min(float(r["min_distance_m"]), float(r["min_distance_after_conclude_m"] or "inf"))
               < 0.5 for r in rows)
    assert s["trials_closer_than_0_5_m_after_conclude"] == near
    assert s["concluded"] == sum(r["final_state"] == "CONCLUDE" for r in rows)
    assert "Counting the 5 s after CONCLUDE" in (out / "table.md").read_text()


def test_summary_has_the_papers_groups(reduced):
    _, out, _ = reduced
    s = json.loads((out / "summary.json").read_text())
    assert set(s["by_pool"]) == {"clear", "cloudy"}
    assert set(s["by_distance"]) == {"3", "6", "9"}
    assert set(s["by_angle"]) == {"0", "45", "90"}
    for group in (s["overall"], *s["by_pool"].values(), *s["by_distance"].values()):
        for key in ("n", "success_rate", "ci95", "mean_time_s", "mean_time_ratio_to_bound"):
            assert key in group
        lo, hi = group["ci95"]
        assert 0 <= lo <= group["success_rate"] <= hi <= 1
    assert set(s["failures"]) >= {"search", "early_conclusion", "no_conclusion"}
    table = (out / "table.md").read_text()
    assert "88.9 %" in table and "81.5 %" in table  # the paper's column


def test_results_do_not_depend_on_the_worker_count(reduced, tmp_path):
    specs, out, _ = reduced
    again = run_experiment("pool", load_preset("paper"), tmp_path, seed=5, workers=1,
                           progress=False, specs=specs, figures=False)
    assert (tmp_path / "trials.csv").read_bytes() == (out / "trials.csv").read_bytes()
    assert again.complete


def test_the_cli_refuses_bad_arguments(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["experiment", "pool", "--out", str(tmp_path), "--repeats", "0"])
    assert info.value.code == 2
    assert "--repeats: must be an integer in [1, 1000]" in capsys.readouterr().err
    assert main(["experiment", "pool", "--out", str(tmp_path), "--preset", "nope"]) == 1
    assert "unknown preset 'nope'" in capsys.readouterr().err
