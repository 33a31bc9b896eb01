"""Geometry of the paper's DRP visualisation, shared by every renderer.

The paper (Fig. 2) draws a circle centred on the target point whose radius
represents the pseudo distance.  Renderers (OpenCV for video, matplotlib for
the simulator's animation) call :func:`drp_circle` so the picture means the
same everywhere.  This module is pure: no drawing library is imported.
"""

from __future__ import annotations

from dataclasses import dataclass

from adroc.types import DRP

RADIUS_AT_IDEAL_FRACTION = 0.1
"""Circle radius at PD = 1, as a fraction of the image width."""

MAX_RADIUS_FRACTION = 0.5
"""The radius is clipped at this fraction of the image width."""


@dataclass(frozen=True, slots=True)
class Circle:
    """A circle in pixels."""

    x_px: float
    y_px: float
    radius_px: float


def drp_circle(drp: DRP) -> Circle:
    """The DRP circle: centre at the target point, radius proportional to PD.

    The radius is ``PD * 0.1 * image_width`` (clipped to half the width), so the
    circle grows as the robot closes in and equals :func:`ideal_circle` at the
    ideal distance.
    """
    return Circle(
        drp.target_x_px, drp.target_y_px, drp_radius_px(drp.pseudo_distance, drp.image_width_px)
    )


def drp_radius_px(pseudo_distance: float, image_width_px: int) -> float:
    """The DRP circle's radius [px] for a pseudo distance in an image this wide."""
    r = max(0.0, pseudo_distance) * RADIUS_AT_IDEAL_FRACTION * image_width_px
    return min(r, MAX_RADIUS_FRACTION * image_width_px)


def ideal_circle(image_width_px: int, image_height_px: int) -> Circle:
    """The reference circle: image centre, radius at PD = 1 (where the DRP circle should end)."""
    return Circle(
        0.5 * image_width_px, 0.5 * image_height_px, RADIUS_AT_IDEAL_FRACTION * image_width_px
    )
