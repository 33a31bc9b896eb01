"""The experiment registry, the moving and faults parts, derived perception profiles."""

from __future__ import annotations

import json
import tomllib

import pytest

from adroc.cli import main
from adroc.config import load_preset
from adroc.errors import ConfigError
from adroc.experiments.experiment import run_experiment
from adroc.experiments.registry import experiment_names, get_experiment
from adroc.experiments.trials import scenario_for
from adroc.experiments.variants import (
    FAULT_PARTS,
    MOVING_PARTS,
    derived_profile_text,
    parts_protocol,
    scenario_changes,
    write_derived_profiles,
)
from adroc.sim.perception.profile import load_perception_profile
from adroc.sim.water import load_water_profile


def test_the_cli_offers_every_registered_experiment(capsys):
    with pytest.raises(SystemExit):
        main(["experiment", "--help"])
    text = capsys.readouterr().out
    for name in experiment_names():
        assert name in text
    assert {"pool", "limits", "moving", "faults", "ablation"} <= set(experiment_names())


def test_an_unknown_experiment_is_refused_with_the_known_ones():
    with pytest.raises(ConfigError, match="unknown experiment 'nope'; available: pool"):
        get_experiment("nope")


def test_each_part_is_the_pool_protocol_once():
    specs = parts_protocol(FAULT_PARTS, repeats=1)
    assert len(specs) == 81 * len(FAULT_PARTS)
    assert len({s.key for s in specs}) == len(specs)
    assert {s.push_deg for s in specs if s.experiment == "push"} == {40.0}
    assert {s.push_deg for s in specs if s.experiment != "push"} == {0.0}


def test_a_derived_profile_inherits_the_bundled_one_and_overrides_only_its_values(tmp_path):
    paths = write_derived_profiles(FAULT_PARTS, ["clear", "cloudy"], tmp_path)
    assert set(paths) == {"dropout_bursts", "lag_spikes", "false_positives"}
    clear = load_perception_profile("clear")
    lag_water = load_water_profile(paths["lag_spikes"]["clear"])
    assert lag_water.beam_attenuation_per_m == load_water_profile("clear").beam_attenuation_per_m
    lag = load_perception_profile(lag_water.perception)
    assert (lag.lag.spike_probability, lag.lag.spike_min_s, lag.lag.spike_max_s) == (
        0.05, 0.5, 0.5)
    assert lag.detector == clear.detector and lag.pose == clear.pose
    fp_water = load_water_profile(paths["false_positives"]["cloudy"])
    fp = load_perception_profile(fp_water.perception)
    assert fp.detector.false_positives_per_frame == 1.0
    assert fp.pose == load_perception_profile("cloudy").pose
    assert fp_water.beam_attenuation_per_m == load_water_profile("cloudy").beam_attenuation_per_m
    # Named by content: written again, the same files; other values, another file.
    assert write_derived_profiles(FAULT_PARTS, ["clear", "cloudy"], tmp_path) == paths
    text = derived_profile_text("clear", {"lag": {"spike_probability": 0.5}})
    assert tomllib.loads(text) == {"preset": "clear", "lag": {"spike_probability": 0.5}}


def test_a_part_changes_the_scenario_of_its_trials_only(tmp_path):
    changes = scenario_changes(FAULT_PARTS, write_derived_profiles(FAULT_PARTS, ["clear"],
                                                                   tmp_path))
    by_part = {s.experiment: s for s in parts_protocol(FAULT_PARTS, 1) if s.pool == "clear"}
    assert scenario_for(by_part["none"], changes=changes) == scenario_for(by_part["none"])
    assert scenario_for(by_part["current"], changes=changes).current_ned_m_s == (0.0, 0.2, 0.0)
    assert scenario_for(by_part["thruster_failure"], changes=changes).thruster_failure == 0
    assert scenario_for(by_part["dropout_bursts"], changes=changes).pool.endswith(".toml")
    moving = scenario_changes(MOVING_PARTS, {})
    spec = next(s for s in parts_protocol(MOVING_PARTS, 1) if s.experiment == "drift")
    s = scenario_for(spec, changes=moving)
    assert (s.diver_motion, s.diver_speed_m_s) == ("drift", 0.1)


def test_a_faults_run_records_its_parts_and_resumes(tmp_path):
    specs = [s for s in parts_protocol(FAULT_PARTS, 1)
             if s.diver_id == "D1" and s.distance_m == 3.0 and s.angle_deg == 0.0]
    out = tmp_path / "faults"
    first = run_experiment("faults", load_preset("paper"), out, seed=4, workers=1,
                           progress=False, specs=specs, figures=True)
    assert first.complete and len(first.rows) == len(FAULT_PARTS)
    manifest = json.loads((out / "run.json").read_text())
    assert manifest["parts"]["lag_spikes"]["perception"]["lag"]["spike_min_s"] == 0.5
    assert manifest["parts"]["current"]["scenario"]["current_ned_m_s"] == [0.0, 0.2, 0.0]
    assert list(json.loads((out / "summary.json").read_text())["parts"]) == [
        p.name for p in FAULT_PARTS]
    assert "| lag_spikes |" in (out / "table.md").read_text()
    assert (out / "success_by_part.png").stat().st_size > 0
    again = run_experiment("faults", load_preset("paper"), out, seed=4, workers=1,
                           progress=False, specs=specs, figures=False)
    assert again.rows == first.rows  # resumed: nothing re-run, nothing mixed
