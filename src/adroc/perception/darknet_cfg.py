"""Darknet ``.cfg`` parsing and the ``.weights`` size check.

OpenCV's Darknet importer accepts a truncated or mismatched ``.weights`` file
without complaint (the missing parameters are left uninitialised), so adroc
counts the parameters the ``.cfg`` needs and compares the file size first.

A ``.weights`` file is a header followed by float32 parameters, layer by layer:

* header: ``major``, ``minor``, ``revision`` as int32, then ``seen`` (images
  trained on) as int64 when ``major * 10 + minor >= 2`` (and both are < 1000,
  as Darknet itself checks), else as int32; so 20 bytes for current files;
* ``[convolutional]``: ``filters`` biases; with ``batch_normalize=1`` also
  ``filters`` scales, rolling means and rolling variances; then
  ``filters * (channels / groups) * size * size`` weights;
* ``[connected]``: ``output`` biases, ``output * inputs`` weights, and with
  ``batch_normalize=1`` ``output`` scales, means and variances.

Every other layer OpenCV can import (route, shortcut, maxpool, upsample, yolo,
...) has no parameters.  Pure Python and numpy: no OpenCV needed.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from pathlib import Path

from adroc.errors import InputError

_NO_PARAMS = frozenset(
    {
        "maxpool", "avgpool", "route", "shortcut", "upsample", "yolo", "region", "reorg",
        "dropout", "softmax", "cost", "scale_channels", "sam", "detection", "gaussian_yolo",
    }
)


@dataclass(frozen=True, slots=True)
class CfgSection:
    """One ``[section]`` of a Darknet cfg with its ``key=value`` options."""

    kind: str
    options: dict[str, str]
    line: int

    def get_int(self, key: str, default: int, path: Path) -> int:
        """Integer option ``key`` (or ``default``); InputError naming the file if malformed."""
        raw = self.options.get(key)
        if raw is None:
            return default
        try:
            return int(raw.strip())
        except ValueError:
            raise InputError(
                f"{path}: [{self.kind}] at line {self.line}: {key}={raw!r} is not an integer"
            ) from None

    def get_ints(self, key: str, path: Path) -> list[int]:
        """Comma-separated integer list option ``key`` (empty if absent)."""
        raw = self.options.get(key, "")
        try:
            return [int(v) for v in raw.split(",") if v.strip()]
        except ValueError:
            raise InputError(
                f"{path}: [{self.kind}] at line {self.line}: {key}={raw!r} is not a list of "
                "integers"
            ) from None


@dataclass(frozen=True, slots=True)
class LayerInfo:
    """One layer after the ``[net]`` section: its input and output shapes and parameters."""

    section: CfgSection
    in_channels: int
    out_shape: tuple[int, int, int]
    """(channels, height, width) of the layer's output."""
    blocks: tuple[tuple[str, int], ...]
    """Parameter blocks in file order, e.g. (('biases', 32), ('scales', 32), ...)."""


@dataclass(frozen=True, slots=True)
class DarknetNetwork:
    """What adroc needs to know about a Darknet network."""

    path: Path
    width_px: int
    height_px: int
    channels: int
    classes: int
    """Classes of the last yolo/region layer (0 when there is none)."""
    parameter_count: int
    """float32 parameters the weights file must hold."""
    layers: tuple[LayerInfo, ...] = ()


def parse_cfg(path: str | Path) -> list[CfgSection]:
    """Parse a Darknet cfg file into sections; InputError naming the file if it is not one."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(f"cannot read Darknet cfg {str(p)!r}: {exc.strerror or exc}") from exc
    sections: list[CfgSection] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].split(";", 1)[0].strip()
        if not line:
            continue
        if line.startswith("["):
            if not line.endswith("]") or len(line) < 3:
                raise InputError(f"{p}: line {number}: malformed section header {raw.strip()!r}")
            sections.append(CfgSection(line[1:-1].strip().lower(), {}, number))
            continue
        if "=" not in line or not sections:
            raise InputError(
                f"{p}: line {number}: expected '[section]' or 'key=value', got {raw.strip()!r}"
            )
        key, value = line.split("=", 1)
        sections[-1].options[key.strip()] = value.strip()
    if not sections or sections[0].kind not in ("net", "network"):
        raise InputError(f"{p}: not a Darknet cfg (its first section must be [net])")
    return sections


def analyse_cfg(path: str | Path) -> DarknetNetwork:
    """Parse a cfg and count the parameters its layers need (see the module docstring)."""
    p = Path(path)
    sections = parse_cfg(p)
    net = sections[0]
    width = net.get_int("width", 416, p)
    height = net.get_int("height", 416, p)
    channels = net.get_int("channels", 3, p)
    if min(width, height, channels) < 1:
        raise InputError(f"{p}: [net] width, height, channels must be >= 1, got {width}, "
                         f"{height}, {channels}")
    # (channels, height, width) after each layer, for routes and connected layers.
    shapes: list[tuple[int, int, int]] = []
    c, h, w = channels, height, width
    count = 0
    classes = 0
    infos: list[LayerInfo] = []
    for index, sec in enumerate(sections[1:]):
        kind = sec.kind
        in_c = c
        blocks: list[tuple[str, int]] = []
        if kind in ("convolutional", "conv"):
            filters = sec.get_int("filters", 1, p)
            size = sec.get_int("size", 1, p)
            stride = sec.get_int("stride", 1, p)
            groups = max(1, sec.get_int("groups", 1, p))
            pad = sec.get_int("padding", size // 2 if sec.get_int("pad", 0, p) else 0, p)
            if filters < 1 or size < 1 or stride < 1 or c % groups:
                raise InputError(
                    f"{p}: [convolutional] at line {sec.line}: filters={filters}, size={size}, "
                    f"stride={stride}, groups={groups} do not fit {c} input channels"
                )
            blocks.append(("biases", filters))
            if sec.get_int("batch_normalize", 0, p):
                blocks += [("scales", filters), ("rolling_mean", filters),
                           ("rolling_variance", filters)]
            blocks.append(("weights", filters * (c // groups) * size * size))
            h = (h + 2 * pad - size) // stride + 1
            w = (w + 2 * pad - size) // stride + 1
            c = filters
        elif kind == "connected":
            outputs = sec.get_int("output", 1, p)
            inputs = c * h * w
            blocks += [("biases", outputs), ("weights", outputs * inputs)]
            if sec.get_int("batch_normalize", 0, p):
                blocks += [("scales", outputs), ("rolling_mean", outputs),
                           ("rolling_variance", outputs)]
            c, h, w = outputs, 1, 1
        elif kind == "maxpool":
            size = sec.get_int("size", 1, p)
            stride = sec.get_int("stride", size, p)
            pad = sec.get_int("padding", size - 1, p)
            h, w = (h + pad - size) // stride + 1, (w + pad - size) // stride + 1
        elif kind == "avgpool":
            h, w = 1, 1
        elif kind == "upsample":
            stride = sec.get_int("stride", 2, p)
            h, w = h * stride, w * stride
        elif kind == "reorg":
            stride = sec.get_int("stride", 2, p)
            c, h, w = c * stride * stride, h // stride, w // stride
        elif kind == "route":
            refs = sec.get_ints("layers", p)
            groups = max(1, sec.get_int("groups", 1, p))
            picked = []
            for ref in refs:
                j = index + ref if ref < 0 else ref
                if not 0 <= j < index:
                    raise InputError(
                        f"{p}: [route] at line {sec.line}: layer {ref} does not exist"
                    )
                picked.append(shapes[j])
            if not picked:
                raise InputError(f"{p}: [route] at line {sec.line} has no layers=")
            c, h, w = sum(s[0] for s in picked) // groups, picked[0][1], picked[0][2]
        elif kind in ("yolo", "region", "gaussian_yolo", "detection"):
            classes = sec.get_int("classes", 20, p)
        elif kind not in _NO_PARAMS:
            raise InputError(
                f"{p}: layer [{kind}] at line {sec.line} is not supported by adroc's weights "
                "size check (supported: convolutional, connected and parameter-free layers)"
            )
        if h < 1 or w < 1:
            raise InputError(f"{p}: [{kind}] at line {sec.line} shrinks the image to {w}x{h}")
        shapes.append((c, h, w))
        count += sum(n for _, n in blocks)
        infos.append(LayerInfo(sec, in_c, (c, h, w), tuple(blocks)))
    # ``[net] letter_box`` is not used (the detector config's ``letterbox`` decides how to
    # resize), but a malformed value is still refused.
    net.get_int("letter_box", 0, p)
    return DarknetNetwork(p, width, height, channels, classes, count, tuple(infos))


def weights_header_bytes(header: bytes) -> int:
    """Size of a weights file's header given its first 12 bytes (major, minor, revision)."""
    major, minor, _revision = struct.unpack("<3i", header[:12])
    if major * 10 + minor >= 2 and major < 1000 and minor < 1000:
        return 12 + 8
    return 12 + 4


def check_weights(network: DarknetNetwork, weights_path: str | Path) -> int:
    """Check that a ``.weights`` file holds exactly the parameters ``network`` needs.

    Returns the file size in bytes.  Raises InputError naming both files when it
    is unreadable, truncated, or longer than the network (a cfg/weights mismatch).
    """
    wp = Path(weights_path)
    try:
        size = wp.stat().st_size
        with wp.open("rb") as fh:
            head = fh.read(12)
    except OSError as exc:
        raise InputError(f"cannot read Darknet weights {str(wp)!r}: {exc.strerror or exc}") from exc
    if len(head) < 12:
        raise InputError(f"Darknet weights {str(wp)!r} is {size} bytes, too short for a header")
    expected = weights_header_bytes(head) + 4 * network.parameter_count
    if size != expected:
        missing = expected - size
        what = (
            f"truncated: {missing} bytes ({math.ceil(missing / 4)} parameters) missing"
            if missing > 0
            else f"{-missing} bytes longer than the network needs (wrong cfg/weights pair?)"
        )
        raise InputError(
            f"Darknet weights {str(wp)!r} is {size} bytes but {str(network.path)!r} needs "
            f"{expected} ({network.parameter_count} parameters + header): {what}"
        )
    return size
