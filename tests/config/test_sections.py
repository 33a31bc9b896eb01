"""Every section validates all its fields in ``__post_init__``, however it is built (issue 10)."""

from __future__ import annotations

import dataclasses

import pytest

from adroc.config import (
    AdrocConfig,
    ControllerConfig,
    DetectorConfig,
    DRPConfig,
    PerceptionConfig,
    PIDConfig,
    PilotConfig,
    PoseConfig,
    SearchConfig,
    StabilityConfig,
    StateMachineConfig,
    VehicleLinkConfig,
    WatchdogConfig,
    config_from_dict,
)
from adroc.errors import ConfigError


@pytest.mark.parametrize(
    ("build", "match"),
    [
        # issue 10's reproduced defects (each was accepted, or failed deep inside Adroc)
        (lambda: DRPConfig(target_point="Mean"), r"^drp\.target_point must be one of"),
        (lambda: DRPConfig(label_match="exactly"), r"^drp\.label_match must be one of"),
        (lambda: StabilityConfig(policy="windw"),
         r"^state_machine\.stability\.policy must be one of "
         r"\['mean_error', 'window', 'filtered'\], got 'windw'"),
        (lambda: PIDConfig(kp=-1), r"^PIDConfig\.kp must be >= 0, got -1"),
        (lambda: PIDConfig(sign=3), r"^PIDConfig\.sign must be \+1 or -1, got 3"),
        # fields no check looked at before
        (lambda: DRPConfig(timeout_inclusive="no"), r"^drp\.timeout_inclusive must be true or"),
        (lambda: DRPConfig(diver_label=None), r"^drp\.diver_label must be a string, got None"),
        (lambda: ControllerConfig(reset_on_enable=1), r"^controller\.reset_on_enable must be true"),
        (lambda: ControllerConfig(surge={"kp": 1.0}), r"^controller\.surge must be a PIDConfig"),
        (lambda: StabilityConfig(clear_on_transition="yes"), r"clear_on_transition must be true"),
        (lambda: StabilityConfig(distinct_observations=None), r"distinct_observations must be"),
        (lambda: SearchConfig(behaviour=3), r"^state_machine\.search\.behaviour must be a string"),
        (lambda: SearchConfig(restart_on_entry="false"), r"search\.restart_on_entry must be true"),
        (lambda: StateMachineConfig(visible_timeout_inclusive=0), r"visible_timeout_inclusive"),
        (lambda: StateMachineConfig(stability=None), r"^state_machine\.stability must be a Stab"),
        (lambda: WatchdogConfig(max_clock_jump_s="1"), r"^watchdog\.max_clock_jump_s must be"),
        (lambda: PilotConfig(rate_hz=True), r"^pilot\.rate_hz must be a number, got True"),
        (lambda: DetectorConfig(threads="2"), r"^perception\.detector\.threads must be an int"),
        (lambda: DetectorConfig(letterbox="yes"), r"^perception\.detector\.letterbox must be true"),
        (lambda: DetectorConfig(cfg_path=3), r"^perception\.detector\.cfg_path must be a string"),
        (lambda: PoseConfig(tracking=None), r"^perception\.pose\.tracking must be true or false"),
        (lambda: PoseConfig(threads=1.5), r"^perception\.pose\.threads must be an integer"),
        (lambda: PerceptionConfig(pose="mediapipe"), r"^perception\.pose must be a PoseConfig"),
        (lambda: VehicleLinkConfig(rate_hz="10"), r"^vehicle_link\.rate_hz must be a number"),
        (lambda: AdrocConfig(drp=None), r"^drp must be a DRPConfig, got None"),
        (lambda: AdrocConfig(name=3), r"^name must be a string, got 3"),
    ],
)
def test_a_section_built_in_python_rejects_every_bad_field(build, match):
    with pytest.raises(ConfigError, match=match):
        build()


def test_optional_fields_take_none_and_numbers_take_integers():
    assert DetectorConfig(input_size_px=None, cfg_path=None).input_size_px is None
    assert StabilityConfig(min_samples=None).min_samples is None
    assert PerceptionConfig(detector=None, pose=None).pose is None
    assert DRPConfig(rate_hz=20).rate_hz == 20  # an int where a float is declared is a number


def test_an_unknown_search_behaviour_is_a_config_error_when_the_machine_is_built():
    from adroc.core.adroc import Adroc

    with pytest.raises(ConfigError, match=r"state_machine\.search\.behaviour.*'spiral'"):
        Adroc(AdrocConfig().replace(**{"state_machine.search.behaviour": "spiral"}))


def test_every_field_of_every_section_is_checked_by_type():
    # Each field, set to a value of no declared type, is refused: no field is left out.
    sections = [DRPConfig, PIDConfig, ControllerConfig, StabilityConfig, SearchConfig,
                StateMachineConfig, PilotConfig, WatchdogConfig, DetectorConfig, PoseConfig,
                PerceptionConfig, VehicleLinkConfig, AdrocConfig]
    unchecked = []
    for cls in sections:
        for f in dataclasses.fields(cls):
            try:
                cls(**{f.name: object()})
            except ConfigError:
                continue
            unchecked.append(f"{cls.__name__}.{f.name}")
    assert unchecked == []


def test_the_loader_still_names_the_key_path():
    with pytest.raises(ConfigError, match=r"^controller\.pitch\.sign must be \+1 or -1, got 2"):
        config_from_dict({"controller": {"pitch": {"sign": 2}}})
    with pytest.raises(ConfigError, match=r"^drp\.timeout_inclusive must be true or false"):
        config_from_dict({"drp": {"timeout_inclusive": "no"}})


def test_a_detector_filter_that_drops_the_diver_label_is_refused():
    # class_filter and drp.diver_label are two settings of one fact: they may not disagree.
    with pytest.raises(ConfigError, match=r"class_filter 'person' drops the boxes the DRP looks "
                                          r"for \(drp\.diver_label 'diver'\)"):
        config_from_dict({"perception": {"detector": {"class_filter": "person"}}})
    ok = config_from_dict({"drp": {"diver_label": "scuba diver"},
                           "perception": {"detector": {"class_filter": "diver"}}})
    assert ok.perception.detector is not None
    config_from_dict({"drp": {"label_match": "any"},
                      "perception": {"detector": {"class_filter": "person"}}})
    config_from_dict({"perception": {"detector": {"class_filter": ""}}})
