"""Diver-relative position estimation: target point and pseudo distance (paper §IV-B).

The estimator keeps the newest accepted detector output and the newest
accepted pose output, each with its own timestamp.  :meth:`DRPEstimator.estimate`
combines whichever of the two is younger than the observation timeout.  A frame
takes effect at its own timestamp: an estimate at time t uses only frames
stamped at or before t, however early they were handed in, so results do not
depend on how a caller interleaves ``observe`` and ``estimate``.

Untrusted input is checked here, once: invalid boxes (non-finite, inverted,
zero-area, wholly outside the image) are rejected and counted; shoulders that
are NaN, at (0, 0), under the confidence threshold, outside the image or
coincident are treated as missing; whole frames with a non-finite timestamp,
a bad image size or a timestamp older than the newest one already accepted
are rejected and counted.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from adroc.config import DRPConfig
from adroc.types import (
    DRP,
    BoundingBox,
    DRPSource,
    Keypoint,
    PerceptionFrame,
    RejectionCounter,
    Shoulders,
)


def pseudo_distance(width_px: float, image_width_px: float, target_ratio: float) -> float:
    """Eq. 1: PD = w_shoulder / (w_img * target_shoulder_ratio).

    PD < 1 when the diver is farther than the ideal distance, 1 at it, > 1 closer.

    Parameters
    ----------
    width_px
        Apparent shoulder width (or box width) [px].
    image_width_px
        Image width [px].
    target_ratio
        The calibrated target_shoulder_ratio (apparent width / image width at the
        ideal distance).
    """
    if image_width_px <= 0 or target_ratio <= 0:
        raise ValueError(
            f"image_width_px and target_ratio must be > 0, got {image_width_px!r}, {target_ratio!r}"
        )
    return width_px / (image_width_px * target_ratio)


# The two observation records are never mutated, but are not frozen: a frozen dataclass
# pays an object.__setattr__ call per field, and one of these is built for most frames.
@dataclass(slots=True)
class _BoxObservation:
    timestamp_s: float
    box: BoundingBox
    image_width_px: int
    image_height_px: int


@dataclass(slots=True)
class _PoseObservation:
    timestamp_s: float
    mid_x_px: float
    mid_y_px: float
    width_px: float
    image_width_px: int
    image_height_px: int
    track_id: int | None


# Hot-path aliases: on Python 3.11 every `DRPSource.X` lookup goes through EnumType.__getattr__
# (several times slower than a global); 3.12 dropped that hook.
_BOX, _POSE, _BOTH = DRPSource.BOX, DRPSource.POSE, DRPSource.BOTH

_UNCHANGED = object()
"""Marker: this frame carried no output of that module."""


def _finite_time(t: object) -> bool:
    if type(t) is float:  # the common case first
        return math.isfinite(t)
    return isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t)


def _valid_image_size(w: object, h: object) -> bool:
    if type(w) is int and type(h) is int:  # the common case; an int is always finite
        return 1 <= w < 1e6 and 1 <= h < 1e6
    return (
        isinstance(w, int | float)
        and isinstance(h, int | float)
        and not isinstance(w, bool)
        and not isinstance(h, bool)
        and math.isfinite(w)
        and math.isfinite(h)
        and w >= 1
        and h >= 1
        and w < 1e6
        and h < 1e6
    )


def is_fresh(observed_s: float, t: float, timeout_s: float) -> bool:
    """Whether an observation stamped ``observed_s`` may be used at time ``t`` [s].

    The estimator's age rule: neither older than ``timeout_s`` nor from the future.
    """
    return 0.0 <= t - observed_s <= timeout_s


def _label_is_diver(label: object, match: str, diver_label: str) -> bool:
    if match == "any":
        return True
    if not isinstance(label, str):
        return False
    if match == "exact":
        return label == diver_label
    return diver_label in label


def _clean_box(
    box: object, w: int, h: int, rejections: RejectionCounter | None
) -> BoundingBox | None:
    """Return the box clipped to the image, or None (counted, if counting) when invalid."""
    if not isinstance(box, BoundingBox):
        if rejections is not None:
            rejections.add("box_not_a_box")
        return None
    x0, y0, x1, y1, conf = box.x_min, box.y_min, box.x_max, box.y_max, box.confidence
    try:
        finite = (
            math.isfinite(x0)
            and math.isfinite(y0)
            and math.isfinite(x1)
            and math.isfinite(y1)
            and math.isfinite(conf)
        )
    except TypeError:
        finite = False
    if not finite:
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
    if x0 >= 0.0 and y0 >= 0.0 and x1 <= w and y1 <= h:
        return box  # inside the image: nothing to clip
    cx0, cy0, cx1, cy1 = max(x0, 0.0), max(y0, 0.0), min(x1, float(w)), min(y1, float(h))
    if cx1 <= cx0 or cy1 <= cy0:
        if rejections is not None:
            rejections.add("box_outside_image")
        return None
    return BoundingBox(cx0, cy0, cx1, cy1, conf, box.label, box.track_id)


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
    )  # fmt: skip


class DRPEstimator:
    """Turns perception frames into DRPs (paper §IV-B).

    Parameters
    ----------
    config
        The ``drp`` section of the configuration.
    """

    def __init__(self, config: DRPConfig) -> None:
        self._config = config
        # The config is frozen: read it once, not for every box, joint and estimate.
        self._timeout_s = config.observation_timeout_s
        self._min_box_confidence = config.min_box_confidence
        self._min_shoulder_confidence = config.min_shoulder_confidence
        self._label_match = config.label_match
        self._diver_label = config.diver_label
        self._mean_target = config.target_point == "mean"
        self.rejections = RejectionCounter()
        self._box: _BoxObservation | None = None
        self._pose: _PoseObservation | None = None
        self._newest_frame_s = -math.inf
        self._pending: deque[tuple[float, object, object]] = deque()
        self.frames_accepted = 0

    @property
    def config(self) -> DRPConfig:
        """The ``drp`` section of the configuration (fixed at construction)."""
        return self._config

    def reset(self) -> None:
        """Forget every observation (counters are kept)."""
        self._box = None
        self._pose = None
        self._newest_frame_s = -math.inf
        self._pending.clear()

    # -- input ---------------------------------------------------------------------------
    def observe(self, frame: PerceptionFrame) -> bool:
        """Take one perception frame; return False if it was rejected (and counted)."""
        t = frame.timestamp_s
        if not _finite_time(t):
            self.rejections.add("frame_timestamp_not_finite")
            return False
        w, h = frame.image_width_px, frame.image_height_px
        if not _valid_image_size(w, h):
            self.rejections.add("frame_image_size_invalid")
            return False
        if t < self._newest_frame_s:
            self.rejections.add("frame_out_of_order")
            return False
        self._newest_frame_s = t
        w, h = int(w), int(h)
        box_obs: object = _UNCHANGED
        pose_obs: object = _UNCHANGED
        if frame.boxes is not None:
            box = self._select_box(frame.boxes, w, h)
            box_obs = None if box is None else _BoxObservation(t, box, w, h)
        if frame.shoulders is not None:
            pose_obs = self._select_pose(frame.shoulders, t, w, h)
        self._pending.append((t, box_obs, pose_obs))
        self.frames_accepted += 1
        return True

    def _apply_pending(self, t: float) -> None:
        pending = self._pending
        while pending and pending[0][0] <= t:
            _, box_obs, pose_obs = pending.popleft()
            if box_obs is not _UNCHANGED:
                self._box = box_obs  # type: ignore[assignment]
            if pose_obs is not _UNCHANGED:
                self._pose = pose_obs  # type: ignore[assignment]

    def _select_box(self, boxes: object, w: int, h: int) -> BoundingBox | None:
        """The most confident valid diver box (assumption A3), or None; rejections counted."""
        return _select_diver_box(
            boxes, w, h, self._label_match, self._diver_label, self._min_box_confidence,
            self.rejections,
        )  # fmt: skip

    def _joint_ok(self, kp: object, w: int, h: int) -> bool:
        if not isinstance(kp, Keypoint):
            return False
        x, y, c = kp.x_px, kp.y_px, kp.confidence
        try:
            if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(c)):
                return False
        except TypeError:
            return False
        if x == 0.0 and y == 0.0:  # the released pose node's "missing" marker
            return False
        if c < self._min_shoulder_confidence:
            return False
        return 0.0 <= x <= w and 0.0 <= y <= h

    def _select_pose(
        self, poses: object, t: float, w: int, h: int
    ) -> _PoseObservation | None:
        """The most confident pose whose two shoulders are both usable, or None."""
        best: _PoseObservation | None = None
        best_conf = -math.inf
        try:
            items: tuple[object, ...] = tuple(poses)  # type: ignore[arg-type]
        except TypeError:
            self.rejections.add("shoulders_not_a_sequence")
            return None
        for pose in items:
            if not isinstance(pose, Shoulders):
                self.rejections.add("shoulders_not_shoulders")
                continue
            left, right = pose.left, pose.right
            if not (self._joint_ok(left, w, h) and self._joint_ok(right, w, h)):
                self.rejections.add("shoulders_missing")
                continue
            width = math.hypot(left.x_px - right.x_px, left.y_px - right.y_px)
            if width <= 0.0:
                self.rejections.add("shoulders_coincident")
                continue
            conf = min(left.confidence, right.confidence)
            if conf > best_conf:
                best_conf = conf
                best = _PoseObservation(
                    t,
                    0.5 * (left.x_px + right.x_px),
                    0.5 * (left.y_px + right.y_px),
                    width,
                    w,
                    h,
                    pose.track_id,
                )
        return best

    # -- output --------------------------------------------------------------------------
    def estimate(self, t: float) -> DRP | None:
        """The DRP at time ``t`` [s] from inputs younger than the timeout, or None."""
        if self._pending:
            self._apply_pending(t)
        box, pose = self._box, self._pose
        timeout_s = self._timeout_s
        # is_fresh(), inlined: this runs for every estimate.
        if box is not None and not 0.0 <= t - box.timestamp_s <= timeout_s:
            box = None  # too old (or from the future)
        if pose is not None and not 0.0 <= t - pose.timestamp_s <= timeout_s:
            pose = None
        cfg = self._config
        if pose is not None:
            w, h = pose.image_width_px, pose.image_height_px
            pd = pose.width_px / (w * cfg.pose_target_ratio)
            pd_source = _POSE
            if box is not None and self._mean_target:
                bx, by = box.box.center_px
                # The two observations may come from images of different sizes only if the
                # camera changed; use normalised coordinates to stay safe.
                sx, sy = w / box.image_width_px, h / box.image_height_px
                tx = 0.5 * (pose.mid_x_px + bx * sx)
                ty = 0.5 * (pose.mid_y_px + by * sy)
                target_source = _BOTH
            else:
                tx, ty = pose.mid_x_px, pose.mid_y_px
                target_source = _POSE
            observed = pose.timestamp_s if box is None else max(pose.timestamp_s, box.timestamp_s)
            track = pose.track_id
        elif box is not None:
            w, h = box.image_width_px, box.image_height_px
            pd = box.box.width_px / (w * cfg.box_target_ratio)
            pd_source = _BOX
            tx, ty = box.box.center_px
            target_source = _BOX
            observed = box.timestamp_s
            track = box.box.track_id
        else:
            return None
        return DRP(t, observed, tx, ty, pd, target_source, pd_source, w, h, track)
