"""What the ADROC+ behaviours add to the video overlay: the words, without a drawing library.

With a DRP filter (``filter.kind = "kalman"``) a DRP carries its standard deviations
(:attr:`~adroc.types.DRP.uncertainty`) and whether it is a prediction through a dropout
(:attr:`~adroc.types.DRP.predicted`); with online box calibration
(``calibration.online``) the estimator's
:class:`~adroc.core.calibration.OnlineBoxCalibration` holds the pairs collected and the
learned box/shoulder ratio, and the DRP carries both PDs
(:attr:`~adroc.types.DRP.components`).  :func:`plus_lines` turns these into the overlay's
extra text lines; :func:`stability_waits` names what keeps the current DRP from counting
towards a conclusion.  Every function returns nothing when its feature is off, so the
paper's overlay is unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

from adroc.config import StabilityConfig
from adroc.core.calibration import OnlineBoxCalibration
from adroc.core.stability import turned_diver, uncalibrated_box
from adroc.types import DRP


@dataclass(frozen=True, slots=True)
class CalibrationView:
    """The online box calibration's state at one frame."""

    pairs: int
    """Pairs accepted since the last reset."""
    needed: int
    """Pairs needed before the learned ratio is used (``calibration.min_pairs``)."""
    ratio: float | None
    """The learned box/shoulder width ratio, None until calibrated."""

    @classmethod
    def of(cls, calibration: OnlineBoxCalibration) -> CalibrationView:
        """Snapshot ``calibration``."""
        return cls(calibration.pairs, calibration.config.min_pairs, calibration.ratio)

    @property
    def calibrated(self) -> bool:
        """Whether the box PD uses the learned ratio."""
        return self.ratio is not None

    def text(self) -> str:
        """One overlay line: the ratio once calibrated, else the pairs collected / needed."""
        if self.ratio is not None:
            return f"box cal ratio {self.ratio:.2f} ({self.pairs} pairs): box PD calibrated"
        return f"box cal {min(self.pairs, self.needed)}/{self.needed} pairs: box PD uncalibrated"


def pd_text(drp: DRP) -> str:
    """The PD line: ``PD 0.83 (pose)``; with a filter ``PD 0.83 +/- 0.04 (pose)``.

    A prediction is marked ``(pose predicted)``.  ASCII only: OpenCV's fonts have no ±.
    """
    u = drp.uncertainty
    std = "" if u is None else f" +/- {u.pd_std:.2f}"
    tag = " predicted" if drp.predicted else ""
    return f"PD {drp.pseudo_distance:.2f}{std} ({drp.pd_source.value}{tag})"


def components_text(drp: DRP) -> str | None:
    """Both PDs behind the DRP, ``box PD 0.80 cal | pose PD 0.84`` (None without components)."""
    c = drp.components
    if c is None:
        return None
    box = "-" if c.box_pd is None else f"{c.box_pd:.2f}" + (" cal" if c.box_calibrated else "")
    pose = "-" if c.pose_pd is None else f"{c.pose_pd:.2f}"
    return f"box PD {box} | pose PD {pose}"


def stability_waits(drp: DRP, config: StabilityConfig) -> tuple[str, ...]:
    """What keeps ``drp`` from counting as stable, by the policy's own per-DRP tests.

    An error outside its tolerance (``yaw``, ``pitch``, ``PD``; for 'mean_error' the
    policy judges the mean, so this is the current DRP's share), a PD from an uncalibrated
    box under ``require_calibrated_box`` (``calibrated box``), a turned diver's corrected
    PD under ``require_frontal`` (``frontal diver``) and, for the 'filtered' policy, a
    standard deviation over its ``max_std_*`` (``std x``, ``std y``, ``std PD``).
    Empty when this DRP passes them (the window, or the mean, may still be filling).
    """
    waits = [
        name
        for name, error, tol in (
            ("yaw", drp.error_yaw, config.tolerance_x),
            ("pitch", drp.error_pitch, config.tolerance_y),
            ("PD", drp.error_forward, config.tolerance_pd),
        )
        if not abs(error) < tol
    ]
    if uncalibrated_box(drp, config):
        waits.append("calibrated box")
    if turned_diver(drp, config):
        waits.append("frontal diver")
    u = drp.uncertainty
    if config.policy == "filtered":
        if u is None:
            waits.append("filter")
        else:
            for name, std, cap in (
                ("std x", u.target_x_std_px / drp.image_width_px, config.max_std_x),
                ("std y", u.target_y_std_px / drp.image_height_px, config.max_std_y),
                ("std PD", u.pd_std, config.max_std_pd),
            ):
                if not std < cap:
                    waits.append(name)
    return tuple(waits)


def stability_text(waits: tuple[str, ...]) -> str:
    """The overlay line for :func:`stability_waits`."""
    return "stable: waiting for " + ", ".join(waits) if waits else "stable: in band"


def plus_lines(
    drp: DRP | None, calibration: CalibrationView | None, stability_note: str | None
) -> list[str]:
    """The overlay's extra lines (empty when every ADROC+ feature is off)."""
    lines = []
    comps = None if drp is None else components_text(drp)
    if comps is not None:
        lines.append(comps)
    if calibration is not None:
        lines.append(calibration.text())
    if stability_note is not None:
        lines.append(stability_note)
    return lines
