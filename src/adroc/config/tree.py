"""The configuration tree from plain data, files and presets, with key-path error messages.

:func:`config_from_dict` builds an :class:`~adroc.config.sections.AdrocConfig`
from plain data (as read from TOML or YAML), rejecting unknown keys and
wrongly typed values with a :class:`~adroc.errors.ConfigError` that names the
key path and the value; each section then checks its own ranges and choices.
Presets are data files in ``adroc/presets``, read, like every configuration
file, through :class:`adroc.config.files.DataFiles` (so ``preset =`` works the
same in all of them).
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal, TypeVar

from adroc._validate import short_repr
from adroc.config.files import DataFiles, deep_merge
from adroc.config.sections import AdrocConfig
from adroc.errors import ConfigError

DEFAULT_PRESET = "paper"
"""The preset a command line uses when it names none (the tree's defaults are this preset)."""
PRESETS = DataFiles(what="configuration file", kind="preset", package="adroc", folder="presets")
"""The configuration files: bundled presets by name, the user's by path."""

T = TypeVar("T")


def _set_dotted(data: dict[str, Any], dotted: str, value: Any) -> None:
    keys = dotted.split(".")
    node = data
    for key in keys[:-1]:
        child = node.get(key)
        if not isinstance(child, dict):
            raise ConfigError(f"unknown configuration key {dotted!r}")
        node = child
    if keys[-1] not in node:
        raise ConfigError(f"unknown configuration key {dotted!r}")
    node[keys[-1]] = value


def _build(cls: type[T], data: Mapping[str, Any], path: str) -> T:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path or 'configuration'} must be a table, got {short_repr(data)}")
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        where = f"{path}.{key}" if path else str(key)
        if key not in known:
            raise ConfigError(
                f"unknown configuration key {where!r} (value {short_repr(value)}); "
                f"known keys here: {', '.join(sorted(known))}"
            )
        kwargs[key] = _coerce(hints[key], _over_default(known[key], value), where)
    try:
        return cls(**kwargs)
    except TypeError as exc:  # pragma: no cover - guarded by the key check above
        raise ConfigError(f"{path}: {exc}") from exc
    except ConfigError as exc:  # a section that names itself by class: name the key path
        own = f"{cls.__name__}."
        if path and str(exc).startswith(own):
            raise ConfigError(f"{path}.{str(exc)[len(own):]}") from None
        raise


def _over_default(f: dataclasses.Field[Any], value: Any) -> Any:
    """A partial table for a section laid over that section's default (else ``value``).

    So ``[controller.yaw]`` with only ``deadzone`` keeps the default yaw gains, not
    those of a bare :class:`PIDConfig`: a table states what differs from the default.
    """
    if not isinstance(value, Mapping):
        return value
    if f.default is not dataclasses.MISSING:
        default = f.default
    elif f.default_factory is not dataclasses.MISSING:
        default = f.default_factory()
    else:
        return value
    if not dataclasses.is_dataclass(default) or isinstance(default, type):
        return value
    return deep_merge(dataclasses.asdict(default), value)


def _coerce(hint: Any, value: Any, where: str) -> Any:
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, where)  # type: ignore[arg-type]
    origin = typing.get_origin(hint)
    if origin is Literal:
        return value  # each section checks its choices in __post_init__ (check_fields)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where} must be a number, got {short_repr(value)}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer, got {short_repr(value)}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, got {short_repr(value)}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {short_repr(value)}")
        return value
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if type(None) in typing.get_args(hint) and (value is None or value == "none"):
            return None  # an optional section or value switched off
        if len(args) == 1:
            return _coerce(args[0], value, where)
        return value  # pragma: no cover - no wider unions in the tree
    return value  # pragma: no cover


def config_from_dict(data: Mapping[str, Any]) -> AdrocConfig:
    """Build and validate an :class:`AdrocConfig` from plain data."""
    return _build(AdrocConfig, data, "")


def config_to_dict(config: AdrocConfig) -> dict[str, Any]:
    """Plain-data form of a configuration (round-trips through :func:`config_from_dict`)."""
    return dataclasses.asdict(config)


def replace_dotted(config: AdrocConfig, changes: Mapping[str, Any]) -> AdrocConfig:
    """``config`` with dotted-path overrides (``__`` also separates), validated again."""
    data = config_to_dict(config)
    for dotted, value in changes.items():
        _set_dotted(data, dotted.replace("__", "."), value)
    return config_from_dict(data)


def load_config(path: str | Path) -> AdrocConfig:
    """Load and validate a configuration file (TOML or YAML).

    A top-level ``preset = "paper"`` key (a bundled preset's name, or the path
    of another configuration file) starts from that configuration and applies
    the file's other keys on top of it.  A file without it starts from the
    defaults, which are the ``paper`` preset.
    """
    return config_from_dict(PRESETS.load(Path(path)))


def preset_names() -> list[str]:
    """Names of the bundled presets."""
    return list(PRESETS.names())


def load_preset(name: str) -> AdrocConfig:
    """Load a bundled preset by name (``paper``, ``released-code``)."""
    return config_from_dict(PRESETS.load(_preset_name(name)))


def _preset_name(name: str) -> str:
    if not isinstance(name, str) or PRESETS.is_path(name) or name not in PRESETS.names():
        raise ConfigError(f"unknown preset {short_repr(name)}; available: "
                          f"{', '.join(PRESETS.names())}")
    return name


def resolve_config(preset: str | None = None, config_path: str | Path | None = None) -> AdrocConfig:
    """The configuration a command line asks for: a file, else a preset, else ``paper``."""
    if config_path is not None:
        return load_config(config_path)
    return load_preset(preset or DEFAULT_PRESET)
