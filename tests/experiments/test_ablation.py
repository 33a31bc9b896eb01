"""The ablation: additions found by section or given in a file, reverted, run paired."""

from __future__ import annotations

import json

import pytest

from adroc.config import load_preset
from adroc.errors import ConfigError
from adroc.experiments.ablation import (
    additions_by_section,
    additions_from_file,
    revert,
    run_ablation,
)
from adroc.experiments.manifest import RunMismatch
from adroc.experiments.protocol import pool_protocol

PAPER = load_preset("paper")


def test_additions_are_the_sections_in_which_a_preset_differs_from_paper():
    released = load_preset("released-code")
    groups = additions_by_section(released, PAPER)
    assert "controller.surge" in groups and "drp" in groups
    assert "drp.box_target_ratio" in groups["drp"]
    assert not any(g.split(".")[0] in ("name", "perception") for g in groups)
    assert additions_by_section(PAPER, PAPER) == {}


def test_reverting_every_addition_gives_paper_back():
    tuned = PAPER.replace(**{"controller.yaw.kp": 1.5, "controller.surge.kp": 0.9,
                             "drp.box_target_ratio": 0.25})
    groups = additions_by_section(tuned, PAPER)
    assert groups == {"controller.yaw": ["controller.yaw.kp"],
                      "controller.surge": ["controller.surge.kp"],
                      "drp": ["drp.box_target_ratio"]}
    keys = [k for g in groups.values() for k in g]
    back = revert(tuned, PAPER, keys)
    assert back.controller == PAPER.controller and back.drp == PAPER.drp
    assert revert(tuned, PAPER, groups["drp"]).controller.yaw.kp == 1.5


def test_an_additions_file_groups_keys_and_sections(tmp_path):
    tuned = PAPER.replace(**{"controller.yaw.kp": 1.5, "controller.surge.kp": 0.9})
    f = tmp_path / "additions.toml"
    f.write_text('[additions]\ngains = ["controller"]\n')
    assert additions_from_file(f, tuned, PAPER) == {
        "gains": ["controller.surge.kp", "controller.yaw.kp"]}
    f.write_text('[additions]\nnothing = ["drp"]\n')
    with pytest.raises(ConfigError, match="equals 'paper' in"):
        additions_from_file(f, tuned, PAPER)
    f.write_text('[additions]\nbad = ["controller.nope"]\n')
    with pytest.raises(ConfigError, match="'controller.nope' is not a configuration key"):
        additions_from_file(f, tuned, PAPER)
    f.write_text('gains = ["controller"]\n')
    with pytest.raises(ConfigError, match=r"one \[additions\] table"):
        additions_from_file(f, tuned, PAPER)


def test_the_ablation_runs_every_variant_on_the_same_trials_and_refuses_a_mixed_resume(tmp_path):
    tuned = PAPER.replace(**{"controller.yaw.kp": 2.0, "state_machine.search.yaw": 0.4})
    specs = [s for s in pool_protocol(1) if s.diver_id in ("D1", "D2") and s.distance_m == 3.0]
    out = tmp_path / "abl"
    outcome = run_ablation(tuned, out, seed=3, workers=1, progress=False, specs=specs)
    s = outcome.summary
    assert s is not None
    assert list(s["runs"]) == ["full", "without controller.yaw",
                               "without state_machine.search", "paper"]
    for name in ("full", "paper"):
        rows = (out / "runs" / name / "trials.csv").read_text().splitlines()
        assert len(rows) == len(specs) + 1
    seeds = {name: [line.split(",")[10] for line in
                    (out / "runs" / name / "trials.csv").read_text().splitlines()]
             for name in ("full", "paper")}
    assert seeds["full"] == seeds["paper"]  # paired: the same trials, the same seeds
    for name, r in s["runs"].items():
        if name != "full":
            v = r["vs_full"]
            assert v["difference"] == pytest.approx(s["runs"]["full"]["success_rate"]
                                                    - r["success_rate"])
            assert 0.0 <= v["mcnemar_p"] <= 1.0
    assert "McNemar" in (out / "table.md").read_text()
    assert (out / "ablation.png").stat().st_size > 0
    assert json.loads((out / "summary.json").read_text())["runs"]["paper"]["n"] == len(specs)
    other = PAPER.replace(**{"controller.yaw.kp": 1.0})
    with pytest.raises(RunMismatch, match="additions"):
        run_ablation(other, out, seed=3, workers=1, progress=False, specs=specs)


def test_a_preset_equal_to_paper_has_nothing_to_ablate(tmp_path):
    with pytest.raises(ConfigError, match="nothing to ablate"):
        run_ablation(PAPER, tmp_path / "x", progress=False)


def test_the_cli_refuses_additions_outside_the_ablation(tmp_path, capsys):
    from adroc.cli import main

    f = tmp_path / "a.toml"
    f.write_text('[additions]\ng = ["controller"]\n')
    assert main(["experiment", "pool", "--out", str(tmp_path / "o"), "--additions", str(f)]) == 1
    assert "--additions is for the ablation experiment only" in capsys.readouterr().err
    assert main(["experiment", "ablation", "--out", str(tmp_path / "o")]) == 1
    assert "nothing to ablate" in capsys.readouterr().err
