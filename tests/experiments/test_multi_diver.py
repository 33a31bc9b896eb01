"""``adroc experiment multi-diver``: the protocol, one trial's scoring, a tiny run end to end."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from adroc.cli import main
from adroc.config import resolve_config
from adroc.experiments.multi_diver import (
    LAYOUTS,
    TRIAL_COLUMNS,
    MultiDiverSpec,
    multi_diver_protocol,
    others_for,
    run_multi_diver_trial,
)
from adroc.experiments.multi_diver_report import run_multi_diver


def test_protocol_and_layouts() -> None:
    specs = multi_diver_protocol(2)
    assert len(specs) == 4 * 3 * 3 * 2 * 2
    assert len({s.key for s in specs}) == len(specs)
    assert specs[0].seed(1) != specs[0].seed(2) and specs[0].seed(1) == specs[0].seed(1)
    for layout in LAYOUTS:
        for d in (3.0, 6.0, 9.0):
            others = others_for(layout, d, 45.0)
            assert 1 <= len(others) <= 2
            for o in others:  # never west of the target's line: seen after it in the turn
                north = -d + o.range_m * math.cos(math.radians(o.bearing_deg))
                east = o.range_m * math.sin(math.radians(o.bearing_deg))
                assert east > 0.0
                assert o.motion == "cross" or north > 0.0  # the hovering ones stand behind
                # the protocol's premise: the target is the closest diver at the start
                assert o.range_m >= d + 1.0 - 1e-9, (layout, d, o.range_m)
    with pytest.raises(ValueError, match="layout"):
        others_for("crowd", 3.0, 0.0)


def test_one_trial_is_scored_against_the_target() -> None:
    config = resolve_config("paper", None).replace(**{"targeting.policy": "closest"})
    row = run_multi_diver_trial(MultiDiverSpec("pair", "clear", 3.0, 0.0, 1), 5, config=config)
    assert set(row) == set(TRIAL_COLUMNS)
    assert row["divers"] == 2 and row["policy"] == "closest"
    assert row["target_boxes"] > 0 and row["other_boxes"] > 0
    assert 0.0 <= row["right_target"] <= 1.0 and row["approach_ticks"] > 0
    assert row["min_distance_any_m"] <= row["min_distance_target_m"]
    if row["success"]:
        assert row["conclude_owner"] == 0 and row["failure"] == ""
    elif row["conclude_owner"] not in ("", 0):
        assert row["failure"] == "wrong_target"


@pytest.mark.slow
def test_tiny_run_end_to_end(tmp_path: Path) -> None:
    config = resolve_config("paper", None).replace(**{"targeting.policy": "first_seen"})
    specs = [MultiDiverSpec("cross_front", "clear", 3.0, 0.0, 0),
             MultiDiverSpec("trio", "cloudy", 3.0, 45.0, 0)]
    out = tmp_path / "md"
    outcome = run_multi_diver(config, out, seed=1, workers=1, progress=False, specs=specs)
    assert outcome.complete
    for name in ("trials.csv", "summary.json", "table.md", "multi_diver.png"):
        assert (out / name).stat().st_size > 0
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert [r["key"] for r in rows] == [s.key for s in specs]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["overall"]["n"] == 2 and summary["meta"]["policy"] == "first_seen"
    assert "| cross_front |" in (out / "table.md").read_text()
    before = (out / "trials.csv").read_bytes()
    again = run_multi_diver(config, out, seed=1, workers=1, progress=False, figures=False,
                            specs=specs)
    assert again.complete and (out / "trials.csv").read_bytes() == before  # resumed


def test_cli_refuses_bad_arguments(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as e:
        main(["experiment", "multi-diver", "--out", str(tmp_path / "o"), "--repeats", "0"])
    assert e.value.code == 2
    assert "--repeats" in capsys.readouterr().err


def test_the_time_after_conclude_changes_no_column_of_the_trial(monkeypatch) -> None:
    import adroc.experiments.multi_diver as md

    config = resolve_config("adroc-plus", None).replace(**{"targeting.policy": "closest"})
    spec = MultiDiverSpec("trio", "clear", 6.0, 0.0, 0)
    with_after = run_multi_diver_trial(spec, 3, config=config)
    monkeypatch.setattr(md, "AFTER_CONCLUDE_S", 0.0)
    without = run_multi_diver_trial(spec, 3, config=config)
    assert with_after["end_reason"] == "concluded"
    for key, value in without.items():
        if "after_conclude" not in key:
            assert with_after[key] == value, key
    assert without["min_distance_any_after_conclude_m"] == ""
    assert 0 < with_after["min_distance_any_after_conclude_m"] <= with_after["min_distance_any_m"]
