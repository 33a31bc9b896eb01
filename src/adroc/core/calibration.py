"""Calibrating target_shoulder_ratio (paper §IV-B, steps 1-4), inverting PD, online box ratio.

Through a pinhole camera an object of width S at distance D spans
``w_px = f * S / D * (W_px / sensor_width)`` pixels, so the ratio of apparent
shoulder width to image width at the ideal distance is

    target_shoulder_ratio = f * S / (D_ideal * sensor_width)

(the image width cancels).  The inverse gives an approximate distance for a
pseudo distance: ``D ≈ f * S / (PD * ratio * sensor_width)``.
"""

from __future__ import annotations

import bisect
import math
from collections import deque

from adroc._validate import check_positive
from adroc.config import CalibrationConfig
from adroc.errors import ConfigError
from adroc.types import RejectionCounter

DEFAULT_SHOULDER_WIDTH_MM = 400.0
"""Population default biacromial breadth: adult men's median ≈ 40 cm
(US NHANES 1988-94, McDowell et al. 2009; women's mean ≈ 36.7 cm)."""


def apparent_width_px(
    width_mm: float,
    distance_mm: float,
    *,
    sensor_width_mm: float,
    focal_length_mm: float,
    image_width_px: float,
) -> float:
    """Pinhole projection: the width in pixels of an object ``width_mm`` wide at ``distance_mm``."""
    check_positive(width_mm, "width_mm")
    check_positive(distance_mm, "distance_mm")
    check_positive(sensor_width_mm, "sensor_width_mm")
    check_positive(focal_length_mm, "focal_length_mm")
    check_positive(image_width_px, "image_width_px")
    return focal_length_mm * width_mm / distance_mm * image_width_px / sensor_width_mm


def target_shoulder_ratio(
    *,
    sensor_width_mm: float,
    focal_length_mm: float,
    image_width_px: float,
    ideal_distance_mm: float,
    shoulder_width_mm: float = DEFAULT_SHOULDER_WIDTH_MM,
) -> float:
    """target_shoulder_ratio from camera figures, shoulder width and the ideal distance.

    Example: a 6.17 mm sensor, 4.0 mm lens, 1920 px image, 400 mm shoulders and
    a 1.5 m ideal distance give 0.1729.
    """
    check_positive(ideal_distance_mm, "ideal_distance_mm")
    check_positive(shoulder_width_mm, "shoulder_width_mm")
    w = apparent_width_px(
        shoulder_width_mm,
        ideal_distance_mm,
        sensor_width_mm=sensor_width_mm,
        focal_length_mm=focal_length_mm,
        image_width_px=image_width_px,
    )
    return w / image_width_px


def target_shoulder_ratio_from_measurement(
    shoulder_width_px: float, image_width_px: float
) -> float:
    """Steps 3-4: the measured shoulder width [px] at the ideal distance over the image width."""
    check_positive(shoulder_width_px, "shoulder_width_px")
    check_positive(image_width_px, "image_width_px")
    if shoulder_width_px > image_width_px:
        raise ConfigError(
            f"shoulder_width_px ({shoulder_width_px!r}) cannot exceed image_width_px "
            f"({image_width_px!r})"
        )
    return shoulder_width_px / image_width_px


def distance_from_pd_mm(
    pd: float,
    target_ratio: float,
    *,
    sensor_width_mm: float,
    focal_length_mm: float,
    shoulder_width_mm: float = DEFAULT_SHOULDER_WIDTH_MM,
) -> float:
    """Approximate metric distance [mm] for a PD, given the diver's real shoulder width."""
    check_positive(pd, "pd")
    check_positive(target_ratio, "target_ratio")
    check_positive(sensor_width_mm, "sensor_width_mm")
    check_positive(focal_length_mm, "focal_length_mm")
    check_positive(shoulder_width_mm, "shoulder_width_mm")
    return focal_length_mm * shoulder_width_mm / (pd * target_ratio * sensor_width_mm)


def ideal_distance_mm(
    target_ratio: float,
    *,
    sensor_width_mm: float,
    focal_length_mm: float,
    shoulder_width_mm: float = DEFAULT_SHOULDER_WIDTH_MM,
) -> float:
    """The distance [mm] at which a diver of ``shoulder_width_mm`` gives PD = 1."""
    return distance_from_pd_mm(
        1.0,
        target_ratio,
        sensor_width_mm=sensor_width_mm,
        focal_length_mm=focal_length_mm,
        shoulder_width_mm=shoulder_width_mm,
    )


def focal_length_px(horizontal_fov_rad: float, image_width_px: float) -> float:
    """Focal length in pixels for a pinhole camera of horizontal FOV and width."""
    check_positive(horizontal_fov_rad, "horizontal_fov_rad")
    if horizontal_fov_rad >= math.pi:
        raise ConfigError(f"horizontal_fov_rad must be < pi, got {horizontal_fov_rad!r}")
    check_positive(image_width_px, "image_width_px")
    return 0.5 * image_width_px / math.tan(0.5 * horizontal_fov_rad)


def _quantile(ordered: list[float], q: float) -> float:
    """The ``q`` quantile of sorted values: the median at 0.5, else linear between neighbours."""
    n = len(ordered)
    if q == 0.5:  # the median, computed as it always was (bit-identical results)
        mid = n // 2
        return ordered[mid] if n % 2 else 0.5 * (ordered[mid - 1] + ordered[mid])
    pos = q * (n - 1)
    lo = int(pos)
    if lo >= n - 1:
        return ordered[-1]
    frac = pos - lo
    return ordered[lo] + frac * (ordered[lo + 1] - ordered[lo])


class RunningRatio:
    """A ratio learned from paired frames: a quantile of the last ``window`` accepted ones.

    A ratio outside ``[low, high]`` is rejected (``<prefix>pair_out_of_bounds``); once
    ``min_pairs`` have been accepted the estimate exists, and a ratio further than
    ``gate`` (a fraction) from it is rejected (``<prefix>pair_gated``), or with
    ``one_sided`` only one above it.
    """

    def __init__(self, *, min_pairs: int, window: int, quantile: float, low: float,
                 high: float, gate: float, one_sided: bool, rejections: RejectionCounter,
                 prefix: str = "") -> None:
        self._min_pairs, self._quantile = min_pairs, quantile
        self._low, self._high, self._gate, self._one_sided = low, high, gate, one_sided
        self._pairs: deque[float] = deque(maxlen=window)
        self._ordered: list[float] = []
        """The same ratios as ``_pairs`` (oldest first), kept sorted for the quantile."""
        self._accepted = 0
        self.value: float | None = None
        """The estimate, or None until ``min_pairs`` ratios were accepted."""
        self._rejections = rejections
        self._out, self._gated = f"{prefix}pair_out_of_bounds", f"{prefix}pair_gated"

    def reset(self) -> None:
        """Forget every ratio."""
        self._pairs.clear()
        self._ordered.clear()
        self._accepted = 0
        self.value = None

    @property
    def accepted(self) -> int:
        """Ratios accepted since the last reset."""
        return self._accepted

    def add(self, r: float) -> bool:
        """Take one ratio (finite); return whether it was accepted."""
        if not self._low <= r <= self._high:
            self._rejections.add(self._out)
            return False
        if self.value is not None:
            excess = r / self.value - 1.0
            if excess > self._gate or (not self._one_sided and -excess > self._gate):
                self._rejections.add(self._gated)
                return False
        pairs, ordered = self._pairs, self._ordered
        if len(pairs) == pairs.maxlen:  # the oldest ratio leaves the window
            del ordered[bisect.bisect_left(ordered, pairs[0])]
        pairs.append(r)
        bisect.insort(ordered, r)  # = sorted(pairs): the ratios are finite and positive
        self._accepted += 1
        if self._accepted >= self._min_pairs:
            self.value = _quantile(ordered, self._quantile)
        return True


class OnlineBoxCalibration:
    """Learns this diver's box-to-shoulder width ratio online (``calibration.online``).

    The paper suggests tuning the box's target ratio per diver (§V-D); this does it
    while the robot sees both the box and the shoulders.  Each pair (box width over
    shoulder width, both as fractions of their image's width) is checked against
    ``[min_ratio, max_ratio]`` and, once calibrated, against the running estimate
    (``gate``, both ways or with ``one_sided_gate`` only above it); the ratio is the
    median (or the ``quantile``) of the last ``window`` accepted pairs, used once
    ``min_pairs`` have been accepted.  The box PD then uses
    ``pose_target_ratio * ratio`` as its target ratio, so it agrees with the pose PD.

    Parameters
    ----------
    config
        The ``calibration`` section of the configuration.
    """

    def __init__(self, config: CalibrationConfig) -> None:
        self.config = config
        self.rejections = RejectionCounter()
        """Pairs rejected: ``pair_out_of_bounds``, ``pair_gated``."""
        c = config
        self._ratio = RunningRatio(
            min_pairs=c.min_pairs, window=c.window, quantile=c.quantile, low=c.min_ratio,
            high=c.max_ratio, gate=c.gate, one_sided=c.one_sided_gate,
            rejections=self.rejections,
        )
        self._paired_box_s = -math.inf
        self._paired_pose_s = -math.inf

    def reset(self) -> None:
        """Forget this diver (counters are kept)."""
        self._ratio.reset()
        self._paired_box_s = self._paired_pose_s = -math.inf

    @property
    def ratio(self) -> float | None:
        """The learned box/shoulder width ratio, or None until ``min_pairs`` pairs."""
        return self._ratio.value

    @property
    def pairs(self) -> int:
        """Pairs accepted since the last reset."""
        return self._ratio.accepted

    def offer(
        self, box_s: float, box_fraction: float, pose_s: float, shoulder_fraction: float
    ) -> None:
        """Offer the newest box and pose (stamps [s], widths as fractions of the image).

        They make a pair when stamped at most ``max_pair_dt_s`` apart and neither was
        used in a pair before (the estimator offers the same observations on every tick).
        """
        if (abs(box_s - pose_s) <= self.config.max_pair_dt_s
                and box_s > self._paired_box_s and pose_s > self._paired_pose_s):
            self._paired_box_s, self._paired_pose_s = box_s, pose_s
            self.add_pair(box_fraction, shoulder_fraction)

    def add_pair(self, box_fraction: float, shoulder_fraction: float) -> bool:
        """Take one paired frame: box and shoulder widths as fractions of the image width.

        Returns whether the pair was accepted.
        """
        if not (shoulder_fraction > 0.0 and math.isfinite(box_fraction)):
            self.rejections.add("pair_out_of_bounds")
            return False
        return self._ratio.add(box_fraction / shoulder_fraction)

    def box_target_ratio(self, pose_target_ratio: float) -> float | None:
        """The box's effective target ratio for this diver, or None until calibrated."""
        r = self._ratio.value
        return None if r is None else pose_target_ratio * r
