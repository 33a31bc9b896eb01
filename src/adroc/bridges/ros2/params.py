"""The configuration tree as a flat table of ROS 2 parameters, and back.

Every key of :class:`~adroc.config.AdrocConfig` is one parameter, named by its
dotted path (``controller.yaw.kp``), so a params YAML nests exactly as a
configuration file does.  Two encodings are needed because ROS parameters
cannot be null:

- an optional section (``perception.detector``, ``perception.pose``) gets an
  extra ``<section>.enabled`` boolean, and its keys are present with the
  section's defaults when it is switched off;
- an optional text value uses ``""`` for "not set", an optional integer ``0``.

Values are checked by the configuration's own validation
(:func:`adroc.config.config_from_dict`), so a refusal carries the
configuration's :class:`~adroc.errors.ConfigError` message.  Pure Python: no
rclpy here.
"""

from __future__ import annotations

import ast
import dataclasses
import functools
import inspect
import types
import typing
from dataclasses import dataclass
from typing import Any, Literal

from adroc.config import AdrocConfig, config_from_dict
from adroc.errors import ConfigError

Kind = Literal["double", "integer", "bool", "string"]

READ_ONLY_PREFIXES = ("perception.", "name", "description", "vehicle_link.")
"""Backends are loaded once at start-up; the name and description label the run; the vehicle
link (``--mavlink``) is connected once, with the values at start-up."""
READ_ONLY_SUFFIXES = (".rate_hz",)
"""The rate schedule of a run is fixed (cmd_vel's rate, the DRP, state-machine and
perception slots): changing it mid-run would break determinism."""

RANGES: dict[str, tuple[float, float]] = {
    "controller.speed_cap": (0.0, 1.0),
    "drp.box_target_ratio": (0.0, 1.0),
    "drp.pose_target_ratio": (0.0, 1.0),
    "drp.min_box_confidence": (0.0, 1.0),
    "drp.min_shoulder_confidence": (0.0, 1.0),
    "state_machine.search.yaw": (-1.0, 1.0),
    "controller.surge.sign": (-1.0, 1.0),
    "controller.yaw.sign": (-1.0, 1.0),
    "controller.pitch.sign": (-1.0, 1.0),
    "perception.detector.confidence_threshold": (0.0, 1.0),
    "perception.detector.nms_iou_threshold": (0.0, 1.0),
    "perception.pose.confidence_threshold": (0.0, 1.0),
    "perception.pose.nms_iou_threshold": (0.0, 1.0),
    "perception.pose.crop_margin": (0.0, 2.0),
}
"""Closed ranges for the parameter descriptors, as the configuration checks them.  Open
ends (``(0, 1]``) are left to the configuration, whose message then explains the refusal."""


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: its name, type, value, and descriptor fields."""

    name: str
    kind: Kind
    value: Any
    description: str
    read_only: bool
    range: tuple[float, float] | None
    choices: tuple[str, ...] = ()


def _optional_arg(hint: Any) -> Any | None:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if type(None) in typing.get_args(hint) and len(args) == 1:
            return args[0]
    return None


@functools.cache
def _field_docs(cls: type) -> dict[str, str]:
    """Attribute docstrings (the string after a field) of a dataclass, from its source."""
    try:
        tree = ast.parse(inspect.getsource(cls))
    except (OSError, TypeError, SyntaxError):  # pragma: no cover - source not available
        return {}
    body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
    docs: dict[str, str] = {}
    for prev, node in zip(body, body[1:], strict=False):
        if (isinstance(prev, ast.AnnAssign) and isinstance(prev.target, ast.Name)
                and isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)):
            docs[prev.target.id] = " ".join(node.value.value.split())
    return docs


def _kind(hint: Any, where: str) -> tuple[Kind, tuple[str, ...]]:
    if typing.get_origin(hint) is Literal:
        return "string", tuple(str(a) for a in typing.get_args(hint))
    for py, kind in ((bool, "bool"), (float, "double"), (int, "integer"), (str, "string")):
        if hint is py:
            return kind, ()  # type: ignore[return-value]
    raise TypeError(f"configuration key {where!r} has a type parameters cannot hold: {hint!r}")


def _walk(cls: type, obj: Any, prefix: str, out: list[ParamSpec]) -> None:
    hints = typing.get_type_hints(cls)
    docs = _field_docs(cls)
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        hint = hints[f.name]
        value = getattr(obj, f.name)
        inner = _optional_arg(hint)
        if dataclasses.is_dataclass(hint):
            _walk(hint, value, f"{name}.", out)  # type: ignore[arg-type]
            continue
        if inner is not None and dataclasses.is_dataclass(inner):
            out.append(_spec(f"{name}.enabled", "bool", value is not None,
                             f"run this section (false: {f.name} = none)"))
            _walk(inner, value if value is not None else inner(), f"{name}.", out)  # type: ignore[arg-type,operator]
            continue
        doc = docs.get(f.name, "")
        if inner is not None:
            kind, choices = _kind(inner, name)
            unset = "" if kind == "string" else 0
            doc = f"{doc} ({unset!r} = not set)".strip()
            value = unset if value is None else value
        else:
            kind, choices = _kind(hint, name)
        if choices:
            doc = f"{doc} One of: {', '.join(choices)}.".strip()
        out.append(_spec(name, kind, value, doc, choices))


def _spec(name: str, kind: Kind, value: Any, doc: str, choices: tuple[str, ...] = ()
          ) -> ParamSpec:
    read_only = name.startswith(READ_ONLY_PREFIXES) or name.endswith(READ_ONLY_SUFFIXES)
    if kind == "double":
        value = float(value)
    return ParamSpec(name, kind, value, doc, read_only, RANGES.get(name), choices)


def parameter_specs(config: AdrocConfig) -> list[ParamSpec]:
    """Every key of ``config`` as a parameter spec, in the tree's order."""
    out: list[ParamSpec] = []
    _walk(AdrocConfig, config, "", out)
    return out


def flat_values(config: AdrocConfig) -> dict[str, Any]:
    """``{parameter name: value}`` for ``config``."""
    return {s.name: s.value for s in parameter_specs(config)}


def config_from_values(values: dict[str, Any]) -> AdrocConfig:
    """Rebuild and validate a configuration from a full set of parameter values."""
    return config_from_dict(_unflatten(AdrocConfig, values, ""))


def _unflatten(cls: type, values: dict[str, Any], prefix: str) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    out: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        hint = hints[f.name]
        inner = _optional_arg(hint)
        if dataclasses.is_dataclass(hint):
            out[f.name] = _unflatten(hint, values, f"{name}.")  # type: ignore[arg-type]
        elif inner is not None and dataclasses.is_dataclass(inner):
            enabled = values[f"{name}.enabled"]
            out[f.name] = _unflatten(inner, values, f"{name}.") if enabled else None  # type: ignore[arg-type]
        elif inner is not None:
            value = values[name]
            out[f.name] = None if value in ("", 0) and not isinstance(value, bool) else value
        else:
            out[f.name] = values[name]
    return out


def with_values(config: AdrocConfig, changes: dict[str, Any]) -> AdrocConfig:
    """``config`` with ``changes`` applied; ConfigError (the tree's own message) if invalid."""
    values = flat_values(config)
    for name, value in changes.items():
        if name not in values:
            raise ConfigError(f"unknown configuration key {name!r}")
        values[name] = value
    return config_from_values(values)


def params_yaml(config: AdrocConfig, node_name: str = "adroc") -> str:
    """A ROS 2 params file (``--ros-args --params-file``) giving every key ``config``'s value."""
    import yaml

    tree: dict[str, Any] = {}
    for spec in parameter_specs(config):
        node = tree
        *parents, leaf = spec.name.split(".")
        for key in parents:
            node = node.setdefault(key, {})
        node[leaf] = spec.value
    return yaml.safe_dump({node_name: {"ros__parameters": tree}}, sort_keys=False)
