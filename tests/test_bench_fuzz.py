"""`adroc bench fuzz` counts what it says (its timings are figures, never asserted)."""

from __future__ import annotations

import argparse
from pathlib import Path

from adroc.bench import fuzz
from adroc.config import load_config

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_the_quick_fuzz_run_finds_no_exception_and_no_command_out_of_the_cap():
    result = fuzz.run(argparse.Namespace(quick=True, json=True))
    assert result["exceptions"] == 0
    assert result["out_of_cap_commands"] == 0
    assert set(result["presets"]) == {"paper", "released-code", "adroc-plus"}
    for preset in ("paper", "released-code", "adroc-plus"):
        r = result["presets"][preset]
        assert r["calls"] == r["frames"] + r["steps"] and r["frames"] == 10_000
        # It is hostile: every kind of rejection and clock fault occurs, and good frames pass.
        for reason in ("frame_timestamp_not_finite", "box_not_finite",
                       "frame_timestamp_out_of_range", "frame_image_size_invalid"):
            assert r["rejected_frames"][reason] > 0, reason
        if preset != "released-code":  # it ages frames from arrival: none is "future"
            assert r["rejected_frames"]["frame_from_future"] > 0
        for reason in ("clock_jump_forwards", "clock_jump_backwards", "time_invalid",
                       "time_backwards"):
            assert r["rejected_or_faulted_steps"][reason] > 0, reason
        assert r["frames_accepted"] > r["frames"] // 2


def test_the_same_seed_gives_the_same_counts():
    a = fuzz.fuzz_preset("paper", 2_000, seed=3, progress=False)
    b = fuzz.fuzz_preset("paper", 2_000, seed=3, progress=False)
    for key in ("rejected_frames", "rejected_or_faulted_steps", "frames_accepted", "steps"):
        assert a[key] == b[key]


def test_the_ardusub_example_survives_the_same_hostile_run():
    """Its keys (the recede limit, the surge while turning, the frontal-ratio bound) are off
    in every fuzzed preset, so they meet the hostile inputs only here."""
    config = load_config(EXAMPLES / "ardusub-loco.toml")
    r = fuzz.fuzz_preset("ardusub-loco", 10_000, seed=7, progress=False, config=config)
    assert r["exceptions"] == 0 and r["out_of_cap_commands"] == 0
    assert r["frames_accepted"] > r["frames"] // 2
