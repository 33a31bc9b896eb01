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
