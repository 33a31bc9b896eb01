"""The per-tick log of a simulated run (``log.csv``), and the camera-view record for animations."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from adroc.record import RECORD_COLUMNS, TEXT_COLUMNS

TRUTH_COLUMNS: tuple[str, ...] = (
    "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad",
    "u_m_s", "v_m_s", "w_m_s", "p_rad_s", "q_rad_s", "r_rad_s",
    "diver_x_m", "diver_y_m", "diver_z_m", "diver_heading_rad",
    "distance_m", "bearing_deg",
)
"""The simulator's truth at a tick: vehicle pose (NED, ZYX Euler) and body velocity, diver
pose, true camera-to-diver distance and bearing (positive: diver to starboard of the optical
axis)."""
LOG_COLUMNS: tuple[str, ...] = (RECORD_COLUMNS[0], *TRUTH_COLUMNS, *RECORD_COLUMNS[1:])
"""Columns of ``log.csv``: time, the truth, then the rest of the tick's
:class:`~adroc.record.TickRecord` (the column names ``drp.csv`` uses too): the
estimator's box and the shoulders delivered in the tick (empty when none), the DRP made
in the tick, the state and the command."""

Row = tuple[float | str, ...]


@dataclass(slots=True)
class ViewFrame:
    """What the camera saw at one instant, for the animation."""

    time_s: float
    keypoints_uv: NDArray[np.float64]
    """(K, 2) projected diver keypoints [px]; NaN where behind the camera."""
    box: tuple[float, float, float, float] | None
    shoulders: tuple[float, float, float, float] | None
    drp: tuple[float, float, float] | None
    """(target_x, target_y, PD)."""
    state: str
    command: tuple[float, float, float]


@dataclass(slots=True)
class RunLog:
    """Rows of :data:`LOG_COLUMNS`, one per physics tick."""

    rows: list[Row] = field(default_factory=list)
    view: list[ViewFrame] = field(default_factory=list)

    def append(self, row: Row) -> None:
        """Add one tick."""
        self.rows.append(row)

    def write_csv(self, path: Path) -> None:
        """Write the log as CSV (floats with 6 significant decimals, byte-reproducible)."""
        with path.open("w", encoding="utf-8", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(LOG_COLUMNS)
            for row in self.rows:
                w.writerow([_cell(v) for v in row])

    def column(self, name: str) -> NDArray[np.float64]:
        """One numeric column as an array (NaN where empty)."""
        i = LOG_COLUMNS.index(name)
        return np.array([_num(r[i]) for r in self.rows], dtype=np.float64)

    def text_column(self, name: str) -> list[str]:
        """One text column."""
        i = LOG_COLUMNS.index(name)
        return [str(r[i]) for r in self.rows]


def _cell(v: float | str) -> str:
    if isinstance(v, str):
        return v
    if not math.isfinite(v):
        return ""
    return f"{v:.6g}"


def _num(v: float | str) -> float:
    if isinstance(v, str):
        try:
            return float(v) if v else math.nan
        except ValueError:
            return math.nan
    return float(v)


def read_log_csv(path: Path) -> RunLog:
    """Read a ``log.csv`` back (numbers as floats, text columns as text)."""
    text_cols = TEXT_COLUMNS
    log = RunLog()
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        if tuple(header) != LOG_COLUMNS:
            from adroc.errors import InputError

            raise InputError(f"{path} is not an adroc run log (columns differ)")
        for values in reader:
            log.append(tuple(v if c in text_cols else _num(v) for c, v in zip(header, values,
                                                                             strict=True)))
    return log
