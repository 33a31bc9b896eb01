"""Closed-loop golden logs: ``adroc simulate`` must write the same bytes as the recorded runs.

Each case is one ``adroc simulate`` command line; its ``log.csv`` and ``summary.json`` were
recorded once and are compared byte for byte, so a refactoring of the simulator that changes
any logged quantity, any transition or the verdict fails here. The cases cover the paths of
the closed loop: both presets, both pools, the ArduSub chain, a push, the second vehicle, a
thruster failure with a swimming diver and a current.

Re-record (only for an intended change, in its own commit) with
``ADROC_RECORD_GOLDEN=1 python -m pytest tests/sim/test_golden.py``.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from adroc.cli import main

GOLDEN = Path(__file__).parent / "golden"

CASES: dict[str, list[str]] = {
    "paper_3m_0deg_clear": ["--distance", "3", "--angle", "0"],
    "paper_9m_90deg_cloudy": ["--distance", "9", "--angle", "90", "--pool", "cloudy"],
    "released_6m_45deg": ["--distance", "6", "--angle", "45", "--preset", "released-code"],
    "ardusub_6m_45deg": ["--distance", "6", "--angle", "45", "--actuation", "ardusub"],
    "push_6m_0deg": ["--distance", "6", "--angle", "0", "--push", "40", "--seed", "3"],
    "bluerov2_6m_0deg": ["--distance", "6", "--angle", "0", "--vehicle", "bluerov2"],
    "failure_swim_current": ["--distance", "6", "--angle", "45", "--motion", "swim",
                             "--fail-thruster", "1", "--fail-time", "2", "--current",
                             "0.05", "-0.03", "0", "--seed", "7"],
}
FILES = ("log.csv", "summary.json")
RECORD = os.environ.get("ADROC_RECORD_GOLDEN") == "1"


@pytest.mark.parametrize("name", sorted(CASES))
def test_simulate_matches_golden(name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                 ) -> None:
    out = tmp_path / name
    assert main(["simulate", *CASES[name], "--out", str(out), "--no-figures"]) == 0
    capsys.readouterr()
    for file in FILES:
        recorded = GOLDEN / name / file
        if RECORD:
            recorded.parent.mkdir(parents=True, exist_ok=True)
            recorded.write_bytes((out / file).read_bytes())
        assert (out / file).read_bytes() == recorded.read_bytes(), f"{name}/{file} changed"
