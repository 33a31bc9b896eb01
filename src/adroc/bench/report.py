"""The human view of a benchmark: a short table, each figure rounded, with its target.

A benchmark module may define ``rows(result) -> list[Row]`` beside
``run(args) -> dict``; ``adroc bench`` prints those rows with
:func:`format_table` (and the raw dict, unchanged, with ``--json``).  A
benchmark without ``rows`` gets one row per top-level number.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class Row:
    """One line of a benchmark table."""

    label: str
    value: float | int | str | bool | None
    unit: str = ""
    target: str = ""
    """The target as text (``"<= 50 µs"``), or empty when the figure has none."""
    passed: bool | None = None
    """Whether the figure meets the target; None when there is no target."""


def at_most(label: str, value: float, limit: float, unit: str) -> Row:
    """A row whose figure must not exceed ``limit``."""
    return Row(label, value, unit, f"<= {limit:g} {unit}".rstrip(), value <= limit)


def at_least(label: str, value: float, limit: float, unit: str) -> Row:
    """A row whose figure must reach ``limit``."""
    return Row(label, value, unit, f">= {limit:g} {unit}".rstrip(), value >= limit)


def rounded(value: Any, digits: int = 3) -> str:
    """A number to ``digits`` significant digits (no exponent below 1e6); other values as text."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None:
        return "-"
    if isinstance(value, int):
        return f"{value:,}".replace(",", " ") if abs(value) >= 10_000 else str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        if value == 0.0:
            return "0"
        magnitude = math.floor(math.log10(abs(value)))
        decimals = max(0, digits - 1 - magnitude)
        return f"{value:.{decimals}f}"
    return str(value)


def format_table(title: str, rows: Sequence[Row], footer: Sequence[str] = ()) -> str:
    """The rows as an aligned plain-text table under ``title``, with a verdict column."""
    cells = [("", "measured", "target", "")]
    for r in rows:
        verdict = "" if r.passed is None else ("PASS" if r.passed else "FAIL")
        cells.append((r.label, f"{rounded(r.value)} {r.unit}".rstrip(), r.target, verdict))
    widths = [max(len(c[i]) for c in cells) for i in range(4)]
    lines = [title]
    for c in cells:
        lines.append("  " + "  ".join(x.ljust(w) for x, w in zip(c, widths, strict=True)).rstrip())
    lines += [f"  {f}" for f in footer]
    return "\n".join(lines)


def generic_rows(result: dict[str, Any]) -> list[Row]:
    """One row per top-level number or flag of a result (for a benchmark without ``rows``)."""
    return [Row(k, v) for k, v in result.items()
            if isinstance(v, int | float | bool) and k != "machine"]


class Stages:
    """Progress through a benchmark's stages on stderr (tqdm when installed), or nothing.

    ``Stages(total, "perception")`` then ``advance("darknet latency")`` after
    each stage; ``close()`` at the end.  With ``enabled=False`` it is silent.
    """

    def __init__(self, total: int, desc: str, *, enabled: bool = True) -> None:
        self._bar: Any = None
        self._plain: Callable[[str], None] | None = None
        self.total, self.done = total, 0
        if not enabled:
            return
        try:
            from tqdm import tqdm
        except ImportError:  # pragma: no cover - tqdm is in the sim extra
            self._plain = lambda s: print(f"{desc}: {self.done}/{total} {s}", file=sys.stderr)
            return
        self._bar = tqdm(total=total, desc=desc, unit="stage", file=sys.stderr,
                         dynamic_ncols=True, mininterval=0.0)

    def start(self, stage: str) -> None:
        """Name the stage now running."""
        if self._bar is not None:
            self._bar.set_postfix_str(stage)

    def advance(self, stage: str = "") -> None:
        """Count one stage done."""
        self.done += 1
        if self._bar is not None:
            self._bar.update(1)
        elif self._plain is not None:
            self._plain(stage)

    def close(self) -> None:
        """End the progress display."""
        if self._bar is not None:
            self._bar.close()
