"""Defaults in one place: the dataclasses hold the paper's values; presets state what differs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from adroc.config import (
    AdrocConfig,
    ControllerConfig,
    config_from_dict,
    config_to_dict,
    load_preset,
)

DATA = Path(__file__).parent / "data"


def _leaves(data: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(_leaves(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def test_the_default_tree_is_the_paper_preset_field_by_field():
    paper = load_preset("paper")
    default = AdrocConfig(name=paper.name, description=paper.description)
    got, want = _leaves(config_to_dict(default)), _leaves(config_to_dict(paper))
    assert got.keys() == want.keys()
    assert {k: v for k, v in got.items() if want[k] != v} == {}
    assert default == paper


@pytest.mark.parametrize("name", ["paper", "released-code"])
def test_each_preset_gives_exactly_the_tree_it_gave_before_the_gains_moved(name):
    # Snapshots taken from the presets before the PID gains left them (tests/config/data).
    # Keys added since (the ADROC+ sections of issue 15) are off by default: their values are
    # the dataclass defaults, and the published results prove they change nothing.
    before = _leaves(json.loads((DATA / f"{name}-tree.json").read_text(encoding="utf-8")))
    now = _leaves(config_to_dict(load_preset(name)))
    default = _leaves(config_to_dict(AdrocConfig()))
    assert {k: now[k] for k in before} == before
    assert {k: v for k, v in now.items() if k not in before} == {
        k: default[k] for k in now if k not in before}


def test_the_presets_state_no_pid_gain():
    from importlib import resources

    for name in ("paper", "released-code"):
        text = (resources.files("adroc") / "presets" / f"{name}.toml").read_text("utf-8")
        lines = [ln.split("#")[0].strip() for ln in text.splitlines()]
        assert not [ln for ln in lines if ln.split("=")[0].strip() in ("kp", "ki", "kd")], name


def test_a_partial_section_table_keeps_that_sections_defaults():
    c = config_from_dict({"controller": {"yaw": {"deadzone": 0.0}}})
    assert c.controller.yaw.kp == ControllerConfig().yaw.kp == 0.8
    assert c.controller.yaw.kd == 0.04 and c.controller.yaw.deadzone == 0.0
    assert c.controller.pitch == ControllerConfig().pitch
