"""The ADROC+ columns of ``drp.csv`` and keys of the video summary (issue 15, item 9).

They are written only when the runner carries both PDs on each DRP
(:attr:`~adroc.core.drp.DRPEstimator.with_components`: a DRP filter, online box
calibration or ``require_calibrated_box``), after every column of the paper's table, so
a run of the ``paper`` preset writes the same table and summary as before.  Within them a
cell is empty when its feature is off (no filter: no standard deviations; no calibration:
no pairs or ratio) or when there is no DRP.
"""

from __future__ import annotations

from typing import Any

from adroc.core.adroc import Adroc
from adroc.core.calibration import OnlineBoxCalibration
from adroc.core.filters import KalmanDRPFilter
from adroc.types import DRP

PLUS_COLUMNS = (
    "drp_predicted", "drp_target_x_std_px", "drp_target_y_std_px", "drp_pd_std",
    "box_pd", "pose_pd", "box_pd_calibrated", "calibration_pairs", "calibration_ratio",
)
"""The extra columns: whether the DRP is a filter's prediction (1/0), the filter's standard
deviations of the target point [px] and of the PD, both PDs the estimator computed and whether
the box's used the learned ratio (1/0), the calibration's accepted pairs and learned
box/shoulder width ratio (empty until calibrated)."""


def plus_enabled(adroc: Adroc) -> bool:
    """Whether a run of ``adroc`` writes the ADROC+ columns and summary keys."""
    return adroc.estimator.with_components


def _num(value: float | None, places: int) -> str:
    return "" if value is None else f"{value:.{places}f}"


def plus_cells(drp: DRP | None, calibration: OnlineBoxCalibration | None) -> dict[str, Any]:
    """The :data:`PLUS_COLUMNS` cells of one frame."""
    row: dict[str, Any] = dict.fromkeys(PLUS_COLUMNS, "")
    if drp is not None:
        row["drp_predicted"] = int(drp.predicted)
        u = drp.uncertainty
        if u is not None:
            row["drp_target_x_std_px"] = _num(u.target_x_std_px, 2)
            row["drp_target_y_std_px"] = _num(u.target_y_std_px, 2)
            row["drp_pd_std"] = _num(u.pd_std, 4)
        c = drp.components
        if c is not None:
            row["box_pd"] = _num(c.box_pd, 4)
            row["pose_pd"] = _num(c.pose_pd, 4)
            row["box_pd_calibrated"] = "" if c.box_pd is None else int(c.box_calibrated)
    if calibration is not None:
        row["calibration_pairs"] = calibration.pairs
        row["calibration_ratio"] = _num(calibration.ratio, 4)
    return row


class PlusTally:
    """Counts over a run for the summary: predicted DRPs and the last learned ratio."""

    def __init__(self, adroc: Adroc) -> None:
        self.adroc = adroc
        self.predicted = 0
        self.last_ratio: float | None = None

    def add(self, drp: DRP | None) -> None:
        """Count one processed frame's DRP."""
        if drp is not None and drp.predicted:
            self.predicted += 1
        cal = self.adroc.estimator.calibration
        if cal is not None and cal.ratio is not None:
            self.last_ratio = cal.ratio

    def summary(self) -> dict[str, Any]:
        """The summary's ADROC+ keys (only those of the features that are on)."""
        out: dict[str, Any] = {}
        f = self.adroc.drp_filter
        if isinstance(f, KalmanDRPFilter):
            out["frames_with_predicted_drp"] = self.predicted
            out["filter_gated"] = dict(f.rejections.counts)
        cal = self.adroc.estimator.calibration
        if cal is not None:
            out["calibration"] = {
                "final_ratio": None if cal.ratio is None else round(cal.ratio, 4),
                "final_pairs": cal.pairs,
                "last_learned_ratio": (
                    None if self.last_ratio is None else round(self.last_ratio, 4)
                ),
                "rejections": dict(cal.rejections.counts),
            }
        return out
