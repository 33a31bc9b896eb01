"""The configuration files of the README's ADROC+ controller results load and turn their
behaviour on (examples/plus-control/*.toml)."""

from __future__ import annotations

from pathlib import Path

import pytest

from adroc.config import load_config, load_preset

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "plus-control").glob("*.toml"))


def test_there_are_example_configurations():
    assert len(EXAMPLES) >= 10


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_each_example_loads_and_differs_from_the_paper_preset(path):
    assert load_config(path) != load_preset("paper")


def test_the_ardusub_loco_example_is_adroc_plus_with_its_five_changes():
    config = load_config(ROOT / "examples" / "ardusub-loco.toml")
    plus = load_preset("adroc-plus")
    assert config.name == "adroc-plus-ardusub-loco"
    assert config.controller.max_recede_per_s == 1.0
    assert config.controller.degraded.enabled is False
    assert config.state_machine.search.surge_while_turning == -0.08
    assert config.calibration.head_frontal_prior == 0.95
    assert config.controller.surge_profile.speed_gain == 1.0
    assert config.controller.surge_profile.speed_model_accel_m_s2 == 3.5
    assert config.replace(**{"controller.max_recede_per_s": plus.controller.max_recede_per_s,
                             "controller.degraded.enabled": True,
                             "state_machine.search.surge_while_turning": 0.0,
                             "calibration.head_frontal_prior": None,
                             "controller.surge_profile.speed_gain": 0.0,
                             "controller.surge_profile.speed_model_accel_m_s2": 0.0,
                             "name": plus.name, "description": plus.description}) == plus
