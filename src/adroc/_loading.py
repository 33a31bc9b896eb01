"""Reading configuration-like files (TOML, YAML) and merging tables, in one place.

Used by the configuration tree and the simulator's vehicle and water
profiles, so every loader reports an unreadable or malformed file the same
way.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from adroc.errors import ConfigError


def parse_table(text: str, *, suffix: str, what: str, where: str) -> dict[str, Any]:
    """Parse TOML (``suffix`` '.toml') or YAML ('.yaml'/'.yml') text holding a table."""
    suffix = suffix.lower()
    try:
        if suffix == ".toml":
            data: Any = tomllib.loads(text)
        elif suffix in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
            data = {} if data is None else data
        else:
            raise ConfigError(f"{what} {where!r} must end in .toml, .yaml or .yml")
    except ConfigError:
        raise
    except Exception as exc:  # tomllib.TOMLDecodeError, yaml.YAMLError
        raise ConfigError(f"cannot parse {what} {where!r}: {exc}") from exc
    if not isinstance(data, Mapping):
        raise ConfigError(f"{what} {where!r} must hold a table, got {data!r}")
    return dict(data)


ALL_SUFFIXES = (".toml", ".yaml", ".yml")


def read_table(
    path: str | Path, *, what: str, suffixes: tuple[str, ...] = ALL_SUFFIXES
) -> dict[str, Any]:
    """Read a TOML or YAML file holding a table; errors name ``what`` and the path."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise ConfigError(f"{what} {str(p)!r} must end in {', '.join(suffixes)}")
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {str(p)!r}: {exc}") from exc
    return parse_table(text, suffix=p.suffix, what=what, where=str(p))


def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``over`` laid on top, tables merged key by key."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out
