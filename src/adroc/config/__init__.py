"""One typed, validated configuration tree, and the one builder for every data file.

* :mod:`adroc.config.sections` (with :mod:`adroc.config.state_machine`,
  :mod:`adroc.config.filtering` and the Literal choices in :mod:`adroc.config.common`):
  the tree's sections, frozen dataclasses that validate themselves; their defaults are the
  ``paper`` preset;
* :mod:`adroc.config.perception`, :mod:`adroc.config.vehicle_link`,
  :mod:`adroc.config.targeting`, :mod:`adroc.config.control`: the ``perception``,
  ``vehicle_link`` and ``targeting`` sections and the ADROC+ controller sub-sections;
* :mod:`adroc.config.files`: reading TOML/YAML data files (bounded), bundled
  name or path, ``preset =`` inheritance, deep merge; every data file of the
  project (presets, configuration files, simulator profiles) goes through it;
* :mod:`adroc.config.tree`: the tree from plain data, files and presets.
"""

from __future__ import annotations

from adroc.config.common import MAX_RATE_HZ as MAX_RATE_HZ
from adroc.config.control import GainScheduleConfig as GainScheduleConfig
from adroc.config.control import ProximityGuardConfig as ProximityGuardConfig
from adroc.config.control import SurgeProfileConfig as SurgeProfileConfig
from adroc.config.control import YawFirstConfig as YawFirstConfig
from adroc.config.degraded import DegradedConfig as DegradedConfig
from adroc.config.files import DataFiles as DataFiles
from adroc.config.filtering import CalibrationConfig as CalibrationConfig
from adroc.config.filtering import FilterConfig as FilterConfig
from adroc.config.perception import DetectorConfig as DetectorConfig
from adroc.config.perception import PerceptionConfig as PerceptionConfig
from adroc.config.perception import PoseConfig as PoseConfig
from adroc.config.sections import AdrocConfig as AdrocConfig
from adroc.config.sections import ControllerConfig as ControllerConfig
from adroc.config.sections import DRPConfig as DRPConfig
from adroc.config.sections import PIDConfig as PIDConfig
from adroc.config.sections import PilotConfig as PilotConfig
from adroc.config.sections import WatchdogConfig as WatchdogConfig
from adroc.config.state_machine import SearchConfig as SearchConfig
from adroc.config.state_machine import StabilityConfig as StabilityConfig
from adroc.config.state_machine import StateMachineConfig as StateMachineConfig
from adroc.config.targeting import TargetingConfig as TargetingConfig
from adroc.config.tree import DEFAULT_PRESET as DEFAULT_PRESET
from adroc.config.tree import config_from_dict as config_from_dict
from adroc.config.tree import config_to_dict as config_to_dict
from adroc.config.tree import load_config as load_config
from adroc.config.tree import load_preset as load_preset
from adroc.config.tree import preset_names as preset_names
from adroc.config.tree import resolve_config as resolve_config
from adroc.config.vehicle_link import VehicleLinkConfig as VehicleLinkConfig

__all__ = [
    "AdrocConfig", "ControllerConfig", "DRPConfig", "DataFiles", "DetectorConfig", "PIDConfig",
    "PerceptionConfig", "PoseConfig", "SearchConfig", "StabilityConfig", "StateMachineConfig",
    "PilotConfig", "WatchdogConfig",
    "config_from_dict", "config_to_dict", "load_config", "load_preset", "preset_names",
    "resolve_config", "VehicleLinkConfig",
    "FilterConfig", "CalibrationConfig", "TargetingConfig",  # ADROC+ (issue 15)
    "GainScheduleConfig", "ProximityGuardConfig", "SurgeProfileConfig", "YawFirstConfig",
    "DegradedConfig",
]
