"""What the DRP estimator accepts from perception: times, image sizes, boxes, shoulders (§IV-B).

Untrusted input is checked here, once, for :class:`~adroc.core.drp.DRPEstimator`:
timestamps must be finite numbers within ±:data:`MAX_ABS_TIME_S`; image sizes whole
and sane; boxes finite, with a confidence in [0, 1], not inverted or empty, not wholly
outside the image (clipped to it otherwise), of the diver's class; shoulder joints
finite, confident enough, inside the image, not at (0, 0) and not coincident.  numpy
scalars and integers become plain Python numbers; anything else is refused and counted.
"""

from __future__ import annotations

import math
import numbers

from adroc._validate import as_real
from adroc.config import DRPConfig
from adroc.types import BoundingBox, Keypoint, RejectionCounter, Shoulders

MAX_ABS_TIME_S = 1e10
"""Timestamps beyond ±this [s] are rejected: about the year 2286 in Unix epoch seconds,
so epoch time (about 1.7e9 s, as ROS gives it) keeps full precision, while a nanosecond
count (about 1.7e18) or a garbage stamp is refused instead of absorbing the schedule."""


def as_time(t: object) -> float | None:
    """``t`` as a timestamp [s]: a finite float within ±:data:`MAX_ABS_TIME_S`, or None."""
    v = as_real(t)
    if v is None or not -MAX_ABS_TIME_S <= v <= MAX_ABS_TIME_S:
        return None
    return v


def image_size(w: object, h: object) -> tuple[int, int] | None:
    """The image size as two ints in [1, 1e6), or None."""
    if type(w) is int and type(h) is int:  # the common case; an int is always finite
        return (w, h) if 1 <= w < 1e6 and 1 <= h < 1e6 else None
    fw, fh = as_real(w), as_real(h)
    if fw is None or fh is None or not (1 <= fw < 1e6 and 1 <= fh < 1e6):
        return None
    return int(fw), int(fh)


def _label_is_diver(label: object, match: str, diver_label: str) -> bool:
    if match == "any":
        return True
    if not isinstance(label, str):
        return False
    if match == "exact":
        return label == diver_label
    return diver_label in label


_FIVE_FLOATS = (float,) * 5
"""The types of a box's four corners and confidence when all are plain floats."""


def _clean_box(
    box: object, w: int, h: int, rejections: RejectionCounter | None
) -> BoundingBox | None:
    """Return the box clipped to the image, or None (counted, if counting) when invalid."""
    if not isinstance(box, BoundingBox):
        if rejections is not None:
            rejections.add("box_not_a_box")
        return None
    raw = (box.x_min, box.y_min, box.x_max, box.y_max, box.confidence)
    plain = tuple(map(type, raw)) == _FIVE_FLOATS
    if plain:  # as_real of a float, written out (five calls a box): itself if finite
        x0, y0, x1, y1, conf = raw if all(map(math.isfinite, raw)) else (None,) * 5
    else:
        x0, y0, x1, y1, conf = map(as_real, raw)
    if x0 is None or y0 is None or x1 is None or y1 is None or conf is None:
        if rejections is not None:
            rejections.add("box_not_finite")
        return None
    if not 0.0 <= conf <= 1.0:
        if rejections is not None:
            rejections.add("box_confidence_out_of_range")
        return None
    if x1 <= x0 or y1 <= y0:
        if rejections is not None:
            rejections.add("box_inverted_or_empty")
        return None
    track_id = box.track_id  # track_id_of(box.track_id), its common cases written out
    if not (track_id is None or type(track_id) is int):
        track_id = track_id_of(track_id)
    if x0 >= 0.0 and y0 >= 0.0 and x1 <= w and y1 <= h:
        if plain and track_id is box.track_id:
            return box  # plain floats inside the image: nothing to clip or convert
        return BoundingBox(x0, y0, x1, y1, conf, box.label, track_id)
    cx0, cy0, cx1, cy1 = max(x0, 0.0), max(y0, 0.0), min(x1, float(w)), min(y1, float(h))
    if cx1 <= cx0 or cy1 <= cy0:
        if rejections is not None:
            rejections.add("box_outside_image")
        return None
    return BoundingBox(cx0, cy0, cx1, cy1, conf, box.label, track_id)


def is_empty(items: object) -> bool:
    """Whether a detector or pose output holds nothing at all (``()`` or ``[]``)."""
    return isinstance(items, (tuple, list)) and len(items) == 0  # (a constant, not a new union)


def track_id_of(value: object) -> int | None:
    """A tracker's identity as a plain int, or None when it is not an integer."""
    if value is None or type(value) is int:
        return value
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    return None


def _select_diver_box(
    boxes: object,
    w: int,
    h: int,
    label_match: str,
    diver_label: str,
    min_confidence: float,
    rejections: RejectionCounter | None,
) -> BoundingBox | None:
    best: BoundingBox | None = None
    try:
        items: tuple[object, ...] = tuple(boxes)  # type: ignore[arg-type]
    except TypeError:
        if rejections is not None:
            rejections.add("boxes_not_a_sequence")
        return None
    for raw in items:
        box = _clean_box(raw, w, h, rejections)
        if box is None:
            continue
        if not _label_is_diver(box.label, label_match, diver_label):
            continue
        if box.confidence < min_confidence:
            continue
        if best is None or box.confidence > best.confidence:
            best = box
    return best


def select_diver_box(
    boxes: object,
    config: DRPConfig,
    width: int,
    height: int,
    rejections: RejectionCounter | None = None,
) -> BoundingBox | None:
    """The box the estimator uses from one detector output (assumption A3), or None.

    The most confident box that is valid (finite, confidence in [0, 1], not inverted
    or empty, not wholly outside the ``width`` x ``height`` image), whose label
    matches ``config.diver_label`` the ``config.label_match`` way and whose confidence
    reaches ``config.min_box_confidence``; clipped to the image.  The first of equally
    confident boxes wins.  Invalid boxes are counted in ``rejections`` when one is given.
    """
    return _select_diver_box(
        boxes, width, height, config.label_match, config.diver_label, config.min_box_confidence,
        rejections,
    )


def diver_boxes(
    boxes: object,
    config: DRPConfig,
    width: int,
    height: int,
    rejections: RejectionCounter | None = None,
) -> list[BoundingBox]:
    """Every box of one detector output that :func:`select_diver_box` could choose, in order.

    Valid (and clipped), of the diver's label, at least ``config.min_box_confidence``
    confident: the boxes a tracker of several divers is given.
    """
    try:
        items: tuple[object, ...] = tuple(boxes)  # type: ignore[arg-type]
    except TypeError:
        if rejections is not None:
            rejections.add("boxes_not_a_sequence")
        return []
    out: list[BoundingBox] = []
    match, label, min_conf = config.label_match, config.diver_label, config.min_box_confidence
    for raw in items:
        box = _clean_box(raw, width, height, rejections)
        if box is not None and _label_is_diver(box.label, match, label):
            if box.confidence >= min_conf:
                out.append(box)
    return out


def _joint(kp: object, w: int, h: int, min_confidence: float) -> tuple[float, float, float] | None:
    """A usable joint as plain floats (x, y, confidence), or None."""
    if not isinstance(kp, Keypoint):
        return None
    x, y, c = kp.x_px, kp.y_px, kp.confidence
    if type(x) is float and type(y) is float and type(c) is float:
        # as_real of a float, written out (three calls a joint): itself if finite
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(c)):
            return None
    else:
        fx, fy, fc = as_real(x), as_real(y), as_real(c)
        if fx is None or fy is None or fc is None:
            return None
        x, y, c = fx, fy, fc
    if x == 0.0 and y == 0.0:  # the released pose node's "missing" marker
        return None
    if c < min_confidence:
        return None
    if not (0.0 <= x <= w and 0.0 <= y <= h):
        return None
    return x, y, c


def usable_shoulders(
    poses: object, w: int, h: int, min_confidence: float, rejections: RejectionCounter
) -> list[tuple[float, float, float, float, int | None]]:
    """Every pose of one output whose two shoulders are usable, in order; the others counted.

    Each is (midpoint x, midpoint y, width [px], confidence, track id).  A list, not a
    generator: one output holds a pose or two, and a generator's frame costs more.
    A joint is usable when finite, at least ``min_confidence``, inside the ``w`` x ``h``
    image and not at (0, 0); the pair's confidence is the lower of the two.
    """
    try:
        items: tuple[object, ...] = tuple(poses)  # type: ignore[arg-type]
    except TypeError:
        rejections.add("shoulders_not_a_sequence")
        return []
    usable: list[tuple[float, float, float, float, int | None]] = []
    for pose in items:
        if not isinstance(pose, Shoulders):
            rejections.add("shoulders_not_shoulders")
            continue
        left = _joint(pose.left, w, h, min_confidence)
        right = _joint(pose.right, w, h, min_confidence)
        if left is None or right is None:
            rejections.add("shoulders_missing")
            continue
        (lx, ly, lc), (rx, ry, rc) = left, right
        width = math.hypot(lx - rx, ly - ry)
        if width <= 0.0:
            rejections.add("shoulders_coincident")
            continue
        track_id = pose.track_id  # track_id_of(pose.track_id), its common cases written out
        if not (track_id is None or type(track_id) is int):
            track_id = track_id_of(track_id)
        conf = rc if rc < lc else lc  # min(lc, rc), without the call
        usable.append((0.5 * (lx + rx), 0.5 * (ly + ry), width, conf, track_id))
    return usable
