"""docs/adroc-plus.md's configuration block (plus-filter) is a configuration that loads."""

from __future__ import annotations

import re
from pathlib import Path

from adroc import Adroc, load_config
from adroc.core.filters import KalmanDRPFilter
from adroc.core.stability import FilteredPolicy

ROOT = Path(__file__).resolve().parents[1]


def test_the_readmes_plus_filter_toml_block_loads_and_turns_every_feature_on(tmp_path):
    readme = (ROOT / "docs" / "adroc-plus.md").read_text(encoding="utf-8")
    section = readme.split("<!-- plus-filter -->", 1)[1].split("<!-- /plus-filter -->", 1)[0]
    (block,) = re.findall(r"```toml\n(.*?)```", section, re.S)
    path = tmp_path / "plus.toml"
    path.write_text(block, encoding="utf-8")
    cfg = load_config(path)
    assert cfg.filter.kind == "kalman" and cfg.calibration.online
    assert cfg.state_machine.stability.require_calibrated_box
    adroc = Adroc(cfg)
    assert isinstance(adroc.drp_filter, KalmanDRPFilter)
    assert isinstance(adroc.state_machine.stability, FilteredPolicy)
    assert adroc.estimator.calibration is not None
