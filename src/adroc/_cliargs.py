"""Argument types and checks shared by the ``adroc`` sub-commands.

The ``argparse`` types reject a bad value at parse time (``adroc <cmd>:
error: argument --fps: ...``, exit 2).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path

from adroc._validate import short_repr


def finite_float(low: float, high: float, *, low_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite float in [low, high] ((low, high] with ``low_open``)."""
    bracket = "(" if low_open else "["

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {short_repr(text)}"
                                             ) from None
        if not math.isfinite(value) or (value <= low if low_open else value < low) or (
            value > high
        ):
            raise argparse.ArgumentTypeError(
                f"must be a finite number in {bracket}{low:g}, {high:g}], got {short_repr(text)}"
            )
        return value

    parse.__name__ = "number"  # argparse names the type in its "invalid ..." message
    return parse


def int_in_range(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {short_repr(text)}"
                                             ) from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"must be an integer in [{low}, {high}], got {short_repr(text)}"
            )
        return value

    parse.__name__ = "integer"
    return parse


def out_path(text: str) -> Path:
    """An argparse type for ``--out``: a non-empty path (``''`` would mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty (give a folder name)")
    if "\0" in text:
        raise argparse.ArgumentTypeError("must not contain a NUL character")
    return Path(text)


def backend_name(kind: str) -> Callable[[str], str]:
    """An argparse type: a backend registered in :mod:`adroc.perception.registry`, or 'none'.

    ``kind`` is 'detector' or 'pose'.  The registry is read when the flag is parsed
    (the registry is the one list of names), not when the parser is built, so
    ``adroc --help`` imports no perception code.
    """

    def parse(text: str) -> str:
        from adroc.perception.registry import DETECTORS, POSE_ESTIMATORS

        names = [*(DETECTORS if kind == "detector" else POSE_ESTIMATORS).names(), "none"]
        if text not in names:
            raise argparse.ArgumentTypeError(
                f"unknown {kind} backend {short_repr(text)}; registered: {', '.join(names)}"
            )
        return text

    parse.__name__ = f"{kind} backend"
    return parse
