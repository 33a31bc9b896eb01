"""A turned diver's foreshortened shoulders, measured against the head height (ADROC+).

A diver turned by theta about the vertical axis shows shoulders ``cos(theta)`` as wide
as when facing the camera, so eq. 1's pose PD reads them as farther away by
``1 / cos(theta)`` (60 degrees: twice as far), and the robot drives in too close.
Vertical lengths do not foreshorten with such a turn.  The *head height*, from the top
edge of the detector's box (the top of the head, for an upright diver) down to the
shoulder line, is one that stays in view at the ideal distance, where the box is
already cut by the image's bottom edge.  So the ratio

    k = head height / shoulder width

is ``k0 / cos(theta)``, with ``k0`` the diver's frontal ratio.  ``k0`` is learned
online (``calibration.head_foreshortening``) as the ``head_quantile`` (the median) of
the paired frames' ratios, gated one-sidedly: a turn only ever raises k (with
``head_min_shoulder_fraction``, only from pairs whose shoulders are that wide, since
the box's corner noise grows with its side).  When the median of the last
``foreshortening_pairs`` pairs' ratios (against single-frame noise) exceeds ``k0`` by
more than ``foreshortening_margin``, the pose PD is multiplied by ``k / k0``, i.e. it
becomes the PD the head height gives, for the poses stamped up to
``foreshortening_hold_s`` after the pair.

A diver seen only off their facing teaches a turned ``k0``, and then the correction
corrects little.  ``head_frontal_prior``, an upper bound on any diver's ``k0``, is used in
place of a learnt ``k0`` above it, and before one is learnt.
"""

from __future__ import annotations

import math
from collections import deque

from adroc.config import CalibrationConfig
from adroc.core.calibration import RunningRatio
from adroc.types import RejectionCounter


class HeadForeshortening:
    """Learns this diver's frontal head/shoulder ratio and corrects a turned diver's pose PD.

    Parameters
    ----------
    config
        The ``calibration`` section of the configuration.
    rejections
        Where rejected pairs are counted (``head_pair_out_of_bounds``, ``head_pair_gated``).
    """

    def __init__(self, config: CalibrationConfig, rejections: RejectionCounter) -> None:
        self.config = config
        c = config
        self._ratio = RunningRatio(
            min_pairs=c.head_min_pairs, window=c.window, quantile=c.head_quantile,
            low=c.head_min_ratio, high=c.head_max_ratio, gate=c.gate, one_sided=True,
            rejections=rejections, prefix="head_",
        )
        self._above = 1.0 + c.foreshortening_margin
        self._paired_box_s = self._paired_pose_s = -math.inf
        self._factor = 1.0
        self._factor_pose_s = -math.inf
        self._recent: deque[float] = deque(maxlen=c.foreshortening_pairs)

    def reset(self) -> None:
        """Forget this diver."""
        self._ratio.reset()
        self._paired_box_s = self._paired_pose_s = -math.inf
        self._factor, self._factor_pose_s = 1.0, -math.inf
        self._recent.clear()

    @property
    def frontal_ratio(self) -> float | None:
        """The learned frontal head/shoulder ratio ``k0``, or None until ``min_pairs``."""
        return self._ratio.value

    @property
    def reference_ratio(self) -> float | None:
        """The ratio a pair is judged against: the learned ``k0``, at most ``head_frontal_prior``.

        With the prior set, the prior until ``k0`` is learned; without it, None until then.
        """
        k0, prior = self._ratio.value, self.config.head_frontal_prior
        if prior is None or (k0 is not None and k0 <= prior):
            return k0
        return prior

    def offer(self, box_s: float, head_fraction: float, pose_s: float,
              shoulder_fraction: float) -> None:
        """Offer the newest box and pose: head height and shoulder width, fractions of the image.

        A pair (stamped at most ``max_pair_dt_s`` apart, each used once) is first judged
        against :attr:`reference_ratio` (it sets the correction), then learned from.
        """
        if not (abs(box_s - pose_s) <= self.config.max_pair_dt_s
                and box_s > self._paired_box_s and pose_s > self._paired_pose_s):
            return
        if not (shoulder_fraction > 0.0 and 0.0 < head_fraction < math.inf):
            self._paired_box_s, self._paired_pose_s = box_s, pose_s
            return
        k = head_fraction / shoulder_fraction
        k0 = self.reference_ratio
        if pose_s - self._paired_pose_s > self.config.foreshortening_hold_s:
            self._recent.clear()  # the recent pairs are too old to say how the diver stands
        self._paired_box_s, self._paired_pose_s = box_s, pose_s
        self._recent.append(k)
        if k0 is not None:
            ordered = sorted(self._recent)
            n = len(ordered)
            excess = (ordered[n // 2] if n % 2 else
                      0.5 * (ordered[n // 2 - 1] + ordered[n // 2])) / k0
            self._factor = excess if excess > self._above else 1.0
            self._factor_pose_s = pose_s
        if shoulder_fraction >= self.config.head_min_shoulder_fraction:
            self._ratio.add(k)  # head_min_shoulder_fraction: optionally learnt only near

    def factor(self, pose_s: float) -> float:
        """The factor (>= 1) for the pose PD of a pose stamped ``pose_s`` [s]; 1: frontal."""
        age = pose_s - self._factor_pose_s
        return self._factor if 0.0 <= age <= self.config.foreshortening_hold_s else 1.0
