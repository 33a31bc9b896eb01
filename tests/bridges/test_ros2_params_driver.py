"""The parameter table of the configuration tree, and the core driver's tick gating."""

from __future__ import annotations

import math

import pytest

from adroc.bridges.ros2.driver import CoreDriver, Mode
from adroc.bridges.ros2.params import (
    config_from_values,
    flat_values,
    parameter_specs,
    with_values,
)
from adroc.config import config_to_dict, load_preset, preset_names
from adroc.core.adroc import Adroc
from adroc.errors import ConfigError
from adroc.types import Command, Keypoint, PerceptionFrame, Shoulders


def _leaf_keys(data, prefix=""):
    for key, value in data.items():
        if isinstance(value, dict):
            yield from _leaf_keys(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}"


@pytest.mark.parametrize("name", preset_names())
def test_every_key_of_the_tree_is_a_parameter_and_round_trips(name):
    config = load_preset(name)
    names = {s.name for s in parameter_specs(config)}
    assert set(_leaf_keys(config_to_dict(config))) - {"perception.detector"} <= names
    assert config_from_values(flat_values(config)) == config


def test_descriptors_mark_backends_and_rates_read_only_and_carry_ranges():
    specs = {s.name: s for s in parameter_specs(load_preset("paper"))}
    assert specs["perception.pose.backend"].read_only and specs["controller.rate_hz"].read_only
    assert not specs["controller.yaw.kp"].read_only
    assert specs["controller.speed_cap"].range == (0.0, 1.0)
    assert specs["controller.min_samples"].kind == "integer"
    assert specs["drp.target_point"].choices == ("mean", "pose_only")
    assert "[Hz]" in specs["drp.rate_hz"].description


def test_an_invalid_value_raises_the_configs_own_message():
    config = load_preset("paper")
    with pytest.raises(ConfigError, match=r"^controller.min_samples must be >= 1, got 0$"):
        with_values(config, {"controller.min_samples": 0})
    with pytest.raises(ConfigError, match="drp.target_point must be one of"):
        with_values(config, {"drp.target_point": "median"})
    assert with_values(config, {"controller.speed_cap": 0.3}).controller.speed_cap == 0.3


def test_optional_sections_and_values_switch_on_and_off():
    config = load_preset("paper")
    on = with_values(config, {"perception.detector.enabled": True,
                              "perception.detector.backend": "onnx",
                              "perception.detector.model_path": "m.onnx"})
    assert on.perception.detector.model_path == "m.onnx"
    assert on.perception.detector.input_size_px is None
    off = with_values(config, {"perception.pose.enabled": False,
                               "perception.detector.enabled": True})
    assert off.perception.pose is None


def _frame(t):
    return PerceptionFrame(t, 320, 240, None, (Shoulders(Keypoint(140, 100), Keypoint(180, 102)),))


def test_driver_runs_ticks_only_up_to_the_newest_frame_and_matches_the_core_alone():
    config = load_preset("paper")
    driver = CoreDriver(config, 0.5)
    assert driver.advance(10.0) == [] and driver.mode(0.0) == Mode.IDLE
    assert driver.start(0.0)[0]
    reference = Adroc(config)
    ticks = []
    for i in range(30):
        t = i / 15
        driver.observe(_frame(t), t)
        reference.observe(_frame(t))
        ticks += driver.advance(now_s=t + 5.0)  # the clock ahead: the frames gate the core
        assert all(tick.time_s <= t for tick in ticks)
    period = 1.0 / config.controller.rate_hz
    assert [k.time_s for k in ticks] == [k * period for k in range(len(ticks))]
    for tick in ticks:
        assert tick.command == reference.step(tick.time_s)
    assert any(not k.command.is_zero() for k in ticks)


def test_driver_waits_for_the_clock_when_frames_are_ahead_of_it():
    driver = CoreDriver(load_preset("paper"), 0.5)
    driver.start(0.0)
    for i in range(4):
        driver.observe(_frame(i / 15), i / 15)
    assert [k.time_s for k in driver.advance(now_s=0.05)] == [0.0]
    assert [k.time_s for k in driver.advance(now_s=0.15)] == [0.1]


def test_watchdog_goes_stale_after_the_timeout_and_recovers_with_an_image():
    driver = CoreDriver(load_preset("paper"), 0.5)
    driver.start(1.0)
    assert driver.mode(1.5) == "INIT" and driver.mode(1.5001) == Mode.STALE
    assert driver.watchdog_trips == 1
    assert driver.observe(_frame(10.0), arrived_s=2.0)
    assert driver.mode(2.1) == "INIT" and not driver.is_stale(2.5)
    driver.advance(1e12)  # the core reaches the frame at 10.0 and applies it
    # A frame the core refuses (its stamp goes back before an applied one) is no image.
    assert not driver.observe(_frame(9.8), arrived_s=2.4)
    assert driver.is_stale(2.5001) and driver.watchdog_trips == 2


def test_stop_reset_and_a_changed_config_while_running():
    config = load_preset("paper")
    driver = CoreDriver(config, 0.5)
    assert driver.stop() == (False, "not running")
    driver.start(0.0)
    assert driver.start(0.0)[0] is False
    assert driver.set_config(config.replace(**{"controller.speed_cap": 0.1})).startswith(
        "applies at the next")
    assert driver.config.controller.speed_cap == 0.6
    driver.reset(0.0)
    assert driver.config.controller.speed_cap == 0.1 and driver.running
    for i in range(30):
        driver.observe(_frame(i / 15), i / 15)
    cmds = [k.command for k in driver.advance(math.inf)]
    assert cmds and all(abs(c.surge) <= 0.1 and abs(c.yaw) <= 0.1 for c in cmds)
    assert driver.stop()[0] and driver.advance(100.0) == [] and Command.zero().is_zero()


def test_the_shipped_params_file_is_the_paper_preset(capsys):
    from pathlib import Path

    import yaml

    from adroc.cli import main

    shipped = Path(__file__).resolve().parents[2] / "docs" / "ros2" / "adroc_params.yaml"
    assert main(["ros2", "--print-params", "--preset", "paper"]) == 0
    printed = capsys.readouterr().out
    assert yaml.safe_load(shipped.read_text(encoding="utf-8")) == yaml.safe_load(printed)
    tree = yaml.safe_load(printed)["adroc"]["ros__parameters"]
    assert tree["controller"]["pitch"]["sign"] == -1.0 and tree["perception"]["pose"]["enabled"]


def test_a_jump_of_the_stamps_clock_starts_a_fresh_core_instead_of_stalling():
    driver = CoreDriver(load_preset("paper"), 0.5)
    driver.start(0.0)
    for i in range(10):
        driver.observe(_frame(1000.0 + i / 15), i / 15)
    assert driver.advance(1e12)
    first_core = driver.adroc
    # The camera re-syncs to wall time (decades ahead), then restarts (back to zero).
    assert driver.observe(_frame(1.8e9), 1.0) and driver.adroc is not first_core
    assert [k.time_s for k in driver.advance(1e12)] == [1.8e9]  # a fresh schedule, no backlog
    assert driver.observe(_frame(0.5), 1.1) and driver.time_jumps == 2
    driver.advance(1e12)  # applied
    assert driver.observe(_frame(0.4), 1.2) is False  # mere jitter is refused, not a jump
    assert driver.time_jumps == 2
