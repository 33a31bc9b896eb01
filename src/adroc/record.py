"""One per-tick record of a closed loop, for every writer: ``log.csv`` and ``drp.csv``.

The simulator's log (:mod:`adroc.sim.log`) and the video pipeline's table
(:mod:`adroc.replay.video`) both write a :class:`TickRecord` per row, under the
column names of :data:`RECORD_COLUMNS`; each adds its own columns around them
(the simulator's truth, the pipeline's frame number and timings).  The box is the
one the DRP estimator uses from a detector output
(:func:`adroc.core.drp_input.select_diver_box`: valid, labelled as the diver,
confident enough, clipped to the image), not merely the most confident one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from adroc.types import DRP, BoundingBox, Command, Shoulders, State

RECORD_COLUMNS: tuple[str, ...] = (
    "time_s",
    "box_x_min", "box_y_min", "box_x_max", "box_y_max", "box_confidence",
    "left_shoulder_x", "left_shoulder_y", "right_shoulder_x", "right_shoulder_y",
    "drp_target_x", "drp_target_y", "drp_pseudo_distance", "drp_target_source", "drp_pd_source",
    "state", "cmd_surge", "cmd_yaw", "cmd_pitch",
)
"""The record's columns, in order: time, diver box, shoulder pair, DRP, state, command."""
TEXT_COLUMNS = frozenset({"drp_target_source", "drp_pd_source", "state"})
"""The record's columns that hold text (the others are numbers; empty when absent)."""

Cell = float | str
_NO_BOX: tuple[Cell, ...] = (math.nan,) * 5
_NO_PAIR: tuple[Cell, ...] = (math.nan,) * 4
_NO_DRP: tuple[Cell, ...] = (math.nan, math.nan, math.nan, "", "")
_NO_COMMAND: tuple[Cell, ...] = (math.nan,) * 3


@dataclass(frozen=True, slots=True)
class TickRecord:
    """What the loop had and did at one tick; None where a part is absent."""

    time_s: float
    box: BoundingBox | None
    """The diver box the estimator uses (see the module docstring)."""
    shoulders: Shoulders | None
    """The shoulder pair (the pose estimator's first)."""
    drp: DRP | None
    state: State | None
    command: Command | None

    def cells(self) -> tuple[Cell, ...]:
        """The values in :data:`RECORD_COLUMNS` order: NaN for an absent number, '' for text."""
        b, s, d, c = self.box, self.shoulders, self.drp, self.command
        box = _NO_BOX if b is None else (b.x_min, b.y_min, b.x_max, b.y_max, b.confidence)
        pair = _NO_PAIR if s is None else (s.left.x_px, s.left.y_px, s.right.x_px, s.right.y_px)
        drp = _NO_DRP if d is None else (d.target_x_px, d.target_y_px, d.pseudo_distance,
                                         d.target_source.value, d.pd_source.value)
        cmd = _NO_COMMAND if c is None else (c.surge, c.yaw, c.pitch)
        state = "" if self.state is None else self.state.value
        return (self.time_s, *box, *pair, *drp, state, *cmd)
