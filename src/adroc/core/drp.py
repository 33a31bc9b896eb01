"""Diver-relative position estimation: target point and pseudo distance (paper §IV-B).

The estimator keeps the newest accepted detector output and the newest
accepted pose output, each with its own timestamp.  :meth:`DRPEstimator.estimate`
combines whichever of the two is younger than the observation timeout.  A frame
takes effect at its own timestamp: an estimate at time t uses only frames
stamped at or before t, however early they were handed in, so results do not
depend on how a caller interleaves ``observe`` and ``estimate``.

Untrusted input is checked once, on the way in (:mod:`adroc.core.drp_input` for
times, image sizes and boxes): invalid boxes are rejected and counted; shoulders
that are NaN, at (0, 0), under the confidence threshold, outside the image or
coincident are treated as missing; whole frames with a bad timestamp or image size,
or stamped before a frame already applied, are rejected and counted.

Size: about 500 lines, over the house's 400, on purpose. The module is one concept (the
frame queue, the choice of box and pose, eqs. 1-4), and the ADROC+ options (a tracked
target, the online calibration, the cut-box rule, the turned diver's head-height
correction of :mod:`adroc.core.foreshortening`) are branches inside those same steps;
split, each half would need the other's private observations.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

from adroc._validate import as_real
from adroc.config import CalibrationConfig, DRPConfig
from adroc.config.targeting import TargetingConfig
from adroc.core.calibration import OnlineBoxCalibration
from adroc.core.drp_input import MAX_ABS_TIME_S as MAX_ABS_TIME_S
from adroc.core.drp_input import as_time as as_time
from adroc.core.drp_input import diver_boxes, image_size, is_empty, usable_shoulders
from adroc.core.drp_input import select_diver_box as select_diver_box
from adroc.core.foreshortening import HeadForeshortening
from adroc.core.targeting import DiverTargeting
from adroc.types import (
    DRP,
    BoundingBox,
    DRPSource,
    PDComponents,
    PerceptionFrame,
    RejectionCounter,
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
    track_id: int | None
    """The box's track when tracking (the box itself is kept as delivered), else its own."""


@dataclass(slots=True)
class _PoseObservation:
    timestamp_s: float
    mid_x_px: float
    mid_y_px: float
    width_px: float
    image_width_px: int
    image_height_px: int
    track_id: int | None


@dataclass(slots=True)
class _Output:
    """Every valid diver box, or every usable pose, of one frame (tracking mode)."""

    items: list[BoundingBox] | list[_PoseObservation]
    image_width_px: int
    image_height_px: int
    empty: bool = False
    """The module's output held nothing at all (``()``), valid or not."""


_UNCHANGED = object()
"""Marker: this frame carried no output of that module."""


def is_fresh(observed_s: float, t: float, timeout_s: float, inclusive: bool = True) -> bool:
    """Whether an observation stamped ``observed_s`` may be used at time ``t`` [s].

    The estimator's age rule: not from the future, and no older than ``timeout_s``
    (strictly younger when not ``inclusive``, as in the released code).
    """
    age = t - observed_s
    return 0.0 <= age <= timeout_s if inclusive else 0.0 <= age < timeout_s


def _fold_oldest(pending: list[tuple[float, object, object]]) -> None:
    """Merge the two oldest queued frames into one, taking effect at the second's time.

    What the first carried survives unless the second replaces it; each observation
    keeps its own timestamp (its age), so only when it takes effect moves later.
    """
    (_, box0, pose0), (t1, box1, pose1) = pending[0], pending[1]
    pending[1] = (
        t1,
        box0 if box1 is _UNCHANGED else box1,
        pose0 if pose1 is _UNCHANGED else pose1,
    )
    del pending[0]


def _stamp(item: tuple[float, object, object]) -> float:
    return item[0]


class DRPEstimator:
    """Turns perception frames into DRPs (paper §IV-B).

    Parameters
    ----------
    config
        The ``drp`` section of the configuration.
    max_pending_frames
        Frames handed in but not yet due are queued up to this many; beyond it the two
        oldest are merged into one (nothing is lost but when the older takes effect; with
        a tracker, the older frame's boxes or shoulders are not tracked).
    targeting
        The ``targeting`` section.  With a policy other than ``"single"`` every diver is
        tracked (:attr:`targeting`) and the estimator uses the target's own box and
        shoulders only; the DRP then carries the target's track id.
    calibration
        With ``online = True``, the box PD uses a box/shoulder ratio learned online
        (:class:`~adroc.core.calibration.OnlineBoxCalibration`) once it is calibrated.
    """

    def __init__(
        self,
        config: DRPConfig,
        max_pending_frames: int = 256,
        targeting: TargetingConfig | None = None,
        calibration: CalibrationConfig | None = None,
    ) -> None:
        self._config = config
        self.targeting: DiverTargeting | None = None
        """The tracker and target choice, or None with the ``"single"`` policy."""
        if targeting is not None and targeting.policy != "single":
            self.targeting = DiverTargeting(targeting, config)
        # The config is frozen: read it once, not for every box, joint and estimate.
        self._timeout_s = config.observation_timeout_s
        self._min_shoulder_confidence = config.min_shoulder_confidence
        self._mean_target = config.target_point == "mean"
        self._hold_misses = config.miss == "hold"
        self._age_from_arrival = config.age_from == "arrival"
        self._inclusive = config.timeout_inclusive
        self._truncate = config.target_rounding == "truncate"
        self._edge_margin = (
            config.edge_margin_fraction if config.edge_box_pd == "ignore" else None
        )
        self._max_pending = max_pending_frames
        self.rejections = RejectionCounter()
        self._box: _BoxObservation | None = None
        self._pose: _PoseObservation | None = None
        self._applied_s = -math.inf
        # Frames not yet due, in timestamp order (equal stamps in arrival order).
        self._pending: list[tuple[float, object, object]] = []
        self.frames_accepted = 0
        self.calibration: OnlineBoxCalibration | None = None
        """The online box calibration (``calibration.online``), else None."""
        self.foreshortening: HeadForeshortening | None = None
        """The turned diver's pose PD correction (``calibration.head_foreshortening``)."""
        if calibration is not None and calibration.online:
            self.calibration = OnlineBoxCalibration(calibration)
            if calibration.head_foreshortening:
                self.foreshortening = HeadForeshortening(
                    calibration, self.calibration.rejections)
        self._top_margin = config.edge_margin_fraction
        self.with_components = True
        """Attach both PDs to each DRP (``DRP.components``); a runner whose consumers do
        not read them may switch this off (a few hundred nanoseconds an estimate)."""

    @property
    def config(self) -> DRPConfig:
        """The ``drp`` section of the configuration (fixed at construction)."""
        return self._config

    @property
    def newest_frame_s(self) -> float:
        """Timestamp of the newest frame whose time has come (applied at an estimate) [s].

        ``-inf`` before any.  Frames handed in but stamped later than the last estimate
        do not count, so one frame stamped far in the future cannot pass for live
        perception.
        """
        return self._applied_s

    @property
    def pending_frames(self) -> int:
        """Frames handed in whose timestamps are not yet due (at most ``max_pending_frames``)."""
        return len(self._pending)

    def reset(self, t: float | None = None) -> None:
        """Forget every observation and track (counters are kept).

        With a tracker, the target's loss is logged at ``t`` [s], else at the newest
        frame's time.
        """
        if self.targeting is not None:
            self.targeting.reset(self._applied_s if t is None else t)
        self._box = None
        self._pose = None
        self._applied_s = -math.inf
        self._pending.clear()
        self.reset_calibration()

    def reset_calibration(self) -> None:
        """Forget the learned box ratio (a new diver, or a clock fault)."""
        if self.calibration is not None:
            self.calibration.reset()
        if self.foreshortening is not None:
            self.foreshortening.reset()

    # -- input ---------------------------------------------------------------------------
    def observe(
        self, frame: PerceptionFrame, not_after_s: float = math.inf, received_s: float | None = None
    ) -> bool:
        """Take one perception frame; return False if it was rejected (and counted).

        A frame stamped later than ``not_after_s`` [s] (the caller's clock plus a
        tolerance) is rejected as ``frame_from_future``.  A frame stamped before the
        newest frame already applied is rejected as ``frame_out_of_order``; frames not
        yet due wait in timestamp order, so one frame stamped in the future never moves
        the order horizon and cannot blind the estimator to the frames after it.
        With ``age_from = "arrival"`` the frame counts as observed at ``received_s``
        [s] (when it arrived) instead of its capture timestamp.
        """
        stamp = frame.timestamp_s  # checked even when ageing from arrival
        # as_real of a float in range, written out (a call a frame): itself
        t = stamp if type(stamp) is float and -MAX_ABS_TIME_S <= stamp <= MAX_ABS_TIME_S \
            else as_real(stamp)
        if t is None:
            self.rejections.add("frame_timestamp_not_finite")
            return False
        if not -MAX_ABS_TIME_S <= t <= MAX_ABS_TIME_S:
            self.rejections.add("frame_timestamp_out_of_range")
            return False
        if self._age_from_arrival and received_s is not None:
            arrival = as_time(received_s)
            if arrival is None:
                self.rejections.add("frame_arrival_time_invalid")
                return False
            t = arrival
        size = image_size(frame.image_width_px, frame.image_height_px)
        if size is None:
            self.rejections.add("frame_image_size_invalid")
            return False
        if t > not_after_s:
            self.rejections.add("frame_from_future")
            return False
        if t < self._applied_s:
            self.rejections.add("frame_out_of_order")
            return False
        w, h = size
        box_obs: object = _UNCHANGED
        pose_obs: object = _UNCHANGED
        if self.targeting is not None:  # every diver, for the tracker (when applied)
            if frame.boxes is not None:
                boxes = diver_boxes(frame.boxes, self._config, w, h, self.rejections)
                box_obs = _Output(boxes, w, h)
            if frame.shoulders is not None:
                poses = self._usable_poses(frame.shoulders, t, w, h)
                pose_obs = _Output(poses, w, h, is_empty(frame.shoulders))
        else:
            if frame.boxes is not None:
                box = self._select_box(frame.boxes, w, h)
                if box is not None:
                    box_obs = _BoxObservation(t, box, w, h, box.track_id)
                elif not self._hold_misses:
                    box_obs = None  # no diver in this output: forget the last box
            if frame.shoulders is not None:
                if not (self._hold_misses and is_empty(frame.shoulders)):
                    pose_obs = self._select_pose(frame.shoulders, t, w, h)
        pending = self._pending
        if len(pending) >= self._max_pending:
            _fold_oldest(pending)  # bounded, and nothing lost but timing between the two
        if not pending or t >= pending[-1][0]:
            pending.append((t, box_obs, pose_obs))  # the common case: in order
        else:
            pending.insert(bisect.bisect_right(pending, t, key=_stamp), (t, box_obs, pose_obs))
        self.frames_accepted += 1
        return True

    def _apply_pending(self, t: float) -> None:
        pending = self._pending
        n = 0
        for stamp, box_obs, pose_obs in pending:
            if stamp > t:
                break
            n += 1
            self._applied_s = stamp
            if isinstance(box_obs, _Output):
                self._track_boxes(stamp, box_obs)
            elif box_obs is not _UNCHANGED:
                self._box = box_obs  # type: ignore[assignment]
            if isinstance(pose_obs, _Output):
                self._track_poses(stamp, pose_obs)
            elif pose_obs is not _UNCHANGED:
                self._pose = pose_obs  # type: ignore[assignment]
        if n:
            del pending[:n]

    def _track_boxes(self, t: float, out: _Output) -> None:
        """Tracking mode: one detector output to the tracker; keep the target's box."""
        targeting = self.targeting
        assert targeting is not None
        before = targeting.target_id
        boxes: list[BoundingBox] = out.items  # type: ignore[assignment]
        box = targeting.on_boxes(t, boxes, out.image_width_px, out.image_height_px)
        target_id = targeting.target_id
        if target_id != before:
            self._box = self._pose = None  # the old target's, not this one's
        if box is not None:
            self._box = _BoxObservation(t, box, out.image_width_px, out.image_height_px,
                                        target_id)
        elif not self._hold_misses:
            self._box = None  # the target is not in this output

    def _track_poses(self, t: float, out: _Output) -> None:
        """Tracking mode: one pose output to the tracker; keep the target's shoulders."""
        targeting = self.targeting
        assert targeting is not None
        before = targeting.target_id
        poses: list[_PoseObservation] = out.items  # type: ignore[assignment]
        mids: list[tuple[float, float]] = []
        widths: list[float] = []
        for p in poses:
            mids.append((p.mid_x_px, p.mid_y_px))
            widths.append(p.width_px)
        index = targeting.on_poses(t, mids, widths)
        target_id = targeting.target_id
        if target_id != before:
            self._box = self._pose = None
        if index is not None:
            self._pose = poses[index]
            self._pose.track_id = target_id
        elif not (self._hold_misses and out.empty):
            self._pose = None  # no shoulders of the target in this output (as untracked)

    def request_target(self, track_id: int, t: float) -> bool:
        """Tracking mode: approach the confirmed track ``track_id`` from now (logged at ``t``).

        False, and nothing changes, without a tracker or without such a track.
        """
        if self.targeting is None:
            return False
        before = self.targeting.target_id
        found = self.targeting.request(track_id, t)
        if self.targeting.target_id != before:
            self._box = self._pose = None
        return found

    def box_in_use(self, t: float) -> BoundingBox | None:
        """The box an estimate at ``t`` [s] would use (the target's, when tracking), or None.

        Only frames already applied count (those up to the last estimate).
        """
        obs = self._box
        if obs is None or not is_fresh(obs.timestamp_s, t, self._timeout_s, self._inclusive):
            return None
        box = obs.box
        if box.track_id == obs.track_id:
            return box
        # tracking: the box as delivered, with its track's id (built only when asked for)
        return BoundingBox(box.x_min, box.y_min, box.x_max, box.y_max, box.confidence,
                           box.label, obs.track_id)

    def _select_box(self, boxes: object, w: int, h: int) -> BoundingBox | None:
        """The most confident valid diver box (assumption A3), or None; rejections counted."""
        return select_diver_box(boxes, self._config, w, h, self.rejections)

    def _select_pose(
        self, poses: object, t: float, w: int, h: int
    ) -> _PoseObservation | None:
        """The most confident pose whose two shoulders are both usable, or None."""
        best: _PoseObservation | None = None
        best_conf = -math.inf
        usable = usable_shoulders(poses, w, h, self._min_shoulder_confidence, self.rejections)
        for mid_x, mid_y, width, conf, track_id in usable:
            if conf > best_conf:
                best_conf = conf
                best = _PoseObservation(t, mid_x, mid_y, width, w, h, track_id)
        return best

    def _usable_poses(self, poses: object, t: float, w: int, h: int) -> list[_PoseObservation]:
        """Every pose whose two shoulders are both usable (tracking mode)."""
        usable = usable_shoulders(poses, w, h, self._min_shoulder_confidence, self.rejections)
        out: list[_PoseObservation] = []
        for mx, my, width, _, tid in usable:
            out.append(_PoseObservation(t, mx, my, width, w, h, tid))
        return out

    # -- output --------------------------------------------------------------------------
    def estimate(self, t: float) -> DRP | None:
        """The DRP at time ``t`` [s] from inputs younger than the timeout, or None."""
        if self._pending:
            self._apply_pending(t)
        box, pose = self._box, self._pose
        timeout_s, inclusive = self._timeout_s, self._inclusive
        if box is not None and not is_fresh(box.timestamp_s, t, timeout_s, inclusive):
            box = None  # too old (or from the future)
        if pose is not None and not is_fresh(pose.timestamp_s, t, timeout_s, inclusive):
            pose = None
        cfg = self._config
        box_pd: float | None = None
        calibrated = False
        if box is not None and not (self._edge_margin is not None and self._cut(box)):
            if self.calibration is not None:
                box_pd, calibrated = self._box_pd(box, pose)
            elif pose is None or self.with_components:  # else not needed: the pose's PD wins
                box_pd = pseudo_distance(box.box.width_px, box.image_width_px,
                                         cfg.box_target_ratio)  # eq. 1
        if pose is not None:
            w, h = pose.image_width_px, pose.image_height_px
            pd = pseudo_distance(pose.width_px, w, cfg.pose_target_ratio)  # eq. 1
            if self.foreshortening is not None:
                factor = self._foreshortening(box, pose)
                pd *= factor
            pose_pd: float | None = pd
            pd_source = DRPSource.POSE
            if box is not None and self._mean_target:
                b = box.box  # b.center_px, computed here (a property is a call)
                bx, by = 0.5 * (b.x_min + b.x_max), 0.5 * (b.y_min + b.y_max)
                # The two observations may come from images of different sizes only if the
                # camera changed; use normalised coordinates to stay safe.
                sx, sy = w / box.image_width_px, h / box.image_height_px
                tx = 0.5 * (pose.mid_x_px + bx * sx)
                ty = 0.5 * (pose.mid_y_px + by * sy)
                target_source = DRPSource.BOTH
            else:
                tx, ty = pose.mid_x_px, pose.mid_y_px
                target_source = DRPSource.POSE
            observed = pose.timestamp_s  # max(pose's, box's), without the call
            if box is not None and box.timestamp_s > observed:
                observed = box.timestamp_s
            track = pose.track_id
        elif box is not None and box_pd is not None:
            w, h = box.image_width_px, box.image_height_px
            pd, pose_pd = box_pd, None  # eq. 1
            pd_source = DRPSource.BOX
            tx, ty = box.box.center_px
            target_source = DRPSource.BOX
            observed = box.timestamp_s
            track = box.track_id
        else:
            return None
        if self._truncate:  # whole pixels, towards zero, as int() in the released node
            tx, ty = float(int(tx)), float(int(ty))
        if not self.with_components:
            return DRP(t, observed, tx, ty, pd, target_source, pd_source, w, h, track)
        comps = PDComponents(
            box_pd, None if box is None else box.timestamp_s,
            pose_pd, None if pose is None else pose.timestamp_s, calibrated,
            1.0 if pose is None or self.foreshortening is None else factor,
        )
        return DRP(t, observed, tx, ty, pd, target_source, pd_source, w, h, track, comps)

    def _foreshortening(self, box: _BoxObservation | None, pose: _PoseObservation) -> float:
        """The pose PD's factor for a turned diver; the box's head height offered first.

        The head height runs from the box's top edge (not at the image's top border) down
        to the shoulder line.
        """
        fs = self.foreshortening
        assert fs is not None  # called only with head_foreshortening
        if box is not None and box.box.y_min > self._top_margin * box.image_height_px:
            w, h = pose.image_width_px, pose.image_height_px
            top_px = box.box.y_min * h / box.image_height_px
            fs.offer(box.timestamp_s, (pose.mid_y_px - top_px) / w,
                     pose.timestamp_s, pose.width_px / w)
        return fs.factor(pose.timestamp_s)

    def _cut(self, box: _BoxObservation) -> bool:
        """Whether the box is cut by the image's left or right border or spans its height."""
        assert self._edge_margin is not None
        b, w, h = box.box, box.image_width_px, box.image_height_px
        mx, my = self._edge_margin * w, self._edge_margin * h
        return b.x_min <= mx or b.x_max >= w - mx or (b.y_min <= my and b.y_max >= h - my)

    def _box_pd(
        self, box: _BoxObservation, pose: _PoseObservation | None
    ) -> tuple[float, bool]:
        """Eq. 1 for the box with the ratio learned online once calibrated (and whether).

        The fresh box and pose are first offered to the calibration as a pair.
        """
        cal = self.calibration
        assert cal is not None  # called only with a calibration
        b = box.box
        width_px = b.x_max - b.x_min  # b.width_px, computed here (a property is a call)
        if pose is not None:
            cal.offer(box.timestamp_s, width_px / box.image_width_px,
                      pose.timestamp_s, pose.width_px / pose.image_width_px)
        learned = cal.box_target_ratio(self._config.pose_target_ratio)
        ratio = self._config.box_target_ratio if learned is None else learned
        return pseudo_distance(width_px, box.image_width_px, ratio), learned is not None
