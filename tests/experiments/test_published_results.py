"""The published results in docs/results are reproduced byte for byte by today's code.

Runs ``adroc experiment pool`` (presets paper, released-code and adroc-plus, and paper with the
ArduSub chain) and ``limits`` (paper, adroc-plus) in-process,
with the evaluation seed 0 the published runs used, and compares trials.csv byte for byte and
summary.json (all but the wall-clock time) value for value.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from adroc.config import load_preset
from adroc.experiments.experiment import run_experiment

RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results"
RUNS = [("pool", "paper", None, "pool-paper"),
        ("pool", "released-code", None, "pool-released-code"),
        ("limits", "paper", None, "limits-paper"),
        ("pool", "paper", "ardusub", "pool-ardusub"),
        ("pool", "adroc-plus", None, "pool-adroc-plus"),
        ("limits", "adroc-plus", None, "limits-adroc-plus")]


@pytest.mark.slow
@pytest.mark.parametrize(("experiment", "preset", "actuation", "folder"), RUNS)
def test_published_results_reproduced(experiment: str, preset: str, actuation: str | None,
                                      folder: str, tmp_path: Path) -> None:
    out = run_experiment(experiment, load_preset(preset), tmp_path, progress=False,
                         figures=False, workers=1, actuation=actuation)
    published = RESULTS / folder
    assert (tmp_path / "trials.csv").read_bytes() == (published / "trials.csv").read_bytes()
    assert out.summary is not None
    ours = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    theirs = json.loads((published / "summary.json").read_text(encoding="utf-8"))
    ours.pop("wall_s")
    theirs.pop("wall_s")
    assert ours == theirs
    assert (tmp_path / "table.md").read_text(encoding="utf-8") == (
        published / "table.md").read_text(encoding="utf-8")
