"""Several divers at once: identities kept by optimal assignment of boxes and shoulders.

:class:`DiverTracker` keeps one :class:`Track` per diver in view.  Each detector output
is matched to the tracks by a minimum-cost assignment (:mod:`adroc.core.assignment`):
the cost of a box for a track is ``(1 - IoU) + centre distance + |ln size ratio|`` against
the track's constant-velocity prediction, the distance in box sizes (the square root of
the mean of the two areas), the size the square root of the area.  Pairs outside the
gates (distance beyond ``gate_distance`` plus ``gate_growth_per_s`` per second unmatched,
size ratio beyond ``gate_scale``) never match.  With ``gate_age_from = "box"`` "unmatched"
counts from the track's last box, not from its last shoulders (which keep it alive but do
not move its box), and the shoulders' gate widens the same way.  With
``rematch_shoulders_s`` a confirmed track left unmatched takes an unmatched box holding
its recent shoulders (its diver's box changed beyond the gates).  Unmatched boxes of at least
``birth_confidence`` start tentative tracks; a tentative track is confirmed (and given
its id, 1, 2, ... never reused) after ``min_hits`` such matches and dropped at its first
miss, so a false positive that does not persist never becomes a diver.  A confirmed track
lives through misses (an occlusion, a crossing, a detector dropout) on its prediction
until it has gone unmatched for ``track_timeout_s``.

Each pose output is assigned the same way: a pair of shoulders may go to a track only if
its midpoint lies inside the track's predicted box, and the nearest to the box centre
wins, so each diver keeps its own shoulders.  Shoulders also keep a track alive.

Everything is driven by the frames' timestamps; nothing here reads a clock.  The design
(SORT's births and deaths, ByteTrack's low-confidence boxes) and which of its figures are
assumptions: ``docs/sources.md#multi-diver-tracking``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from adroc.config.targeting import TargetingConfig
from adroc.core.assignment import linear_sum_assignment
from adroc.types import BoundingBox

_INFEASIBLE = 1e6
"""Cost of a pair outside the gates: the assignment then maximises the feasible pairs first."""
_WITHIN_GATES = 0.0
"""What :meth:`DiverTracker._box_cost` may give a feasible pair when asked for the gates only."""

_Prediction = tuple[float, float, float, float]
"""A track's predicted box: centre x, centre y, width, height [px]."""


@dataclass(slots=True)
class Track:
    """One diver as the tracker follows it (mutable: the tracker updates it in place)."""

    serial: int
    """Order of creation, counting tentative tracks (ties between tracks are broken by it)."""
    box: BoundingBox
    """The last box matched to this track."""
    box_s: float
    """When that box was seen [s]."""
    first_seen_s: float
    last_seen_s: float
    """When the track was last matched, by a box or by shoulders [s]."""
    track_id: int | None = None
    """The public identity, given at confirmation; None while tentative."""
    hits: int = 1
    velocity_x_px_s: float = 0.0
    velocity_y_px_s: float = 0.0
    confidence_sum: float = 0.0
    boxes_matched: int = 0
    shoulder_width_px: float | None = None
    shoulders_s: float = -math.inf
    shoulder_mid_px: tuple[float, float] | None = None
    """Midpoint of the last shoulders given to this track [px] (seen at ``shoulders_s``)."""
    box_cuts: int = 0
    """The image borders that cut the last box (:func:`box_cuts`; 0 when not known)."""

    @property
    def confirmed(self) -> bool:
        """Whether the track has its id (it was matched often enough)."""
        return self.track_id is not None

    @property
    def mean_confidence(self) -> float:
        """Mean confidence of the boxes matched to this track."""
        return self.confidence_sum / self.boxes_matched if self.boxes_matched else 0.0

    def predicted(self, t: float, horizon_s: float) -> _Prediction:
        """Centre x, centre y, width, height [px] at ``t``, on constant velocity.

        The prediction runs at most ``horizon_s`` past the last box.
        """
        b = self.box
        dt = t - self.box_s
        if 0.0 > dt:  # dt = min(max(dt, 0.0), horizon_s), as the builtins compare
            dt = 0.0
        if horizon_s < dt:
            dt = horizon_s
        # b.center_px, b.width_px and b.height_px, computed here (each property is a call)
        return (0.5 * (b.x_min + b.x_max) + self.velocity_x_px_s * dt,
                0.5 * (b.y_min + b.y_max) + self.velocity_y_px_s * dt,
                b.x_max - b.x_min, b.y_max - b.y_min)

    def predicted_box(self, t: float, horizon_s: float) -> BoundingBox:
        """The predicted box at ``t`` (label, confidence and id of this track)."""
        cx, cy, w, h = self.predicted(t, horizon_s)
        b = self.box
        return BoundingBox(cx - 0.5 * w, cy - 0.5 * h, cx + 0.5 * w, cy + 0.5 * h,
                           b.confidence, b.label, self.track_id)


def _iou(p: _Prediction, b: BoundingBox, area: float, box_area: float) -> float:
    """Intersection over union of the prediction ``p`` (area ``area``) and ``b`` (``box_area``)."""
    cx, cy, w, h = p
    right, left, bottom, top = cx + 0.5 * w, cx - 0.5 * w, cy + 0.5 * h, cy - 0.5 * h
    # min(right, b.x_max) - max(left, b.x_min), and the same in y: the builtins' choices,
    # written out (each builtin is a call)
    ix = (b.x_max if b.x_max < right else right) - (b.x_min if b.x_min > left else left)
    iy = (b.y_max if b.y_max < bottom else bottom) - (b.y_min if b.y_min > top else top)
    if ix <= 0.0 or iy <= 0.0:
        return 0.0
    inter = ix * iy
    union = area + box_area - inter
    return inter / union if union > 0.0 else 0.0


CUT_LEFT, CUT_RIGHT, CUT_HEIGHT = 1, 2, 4
"""The bits of :func:`box_cuts`: the left border, the right border, the full height."""
_SEVERAL_CUTS = frozenset({CUT_LEFT | CUT_RIGHT, CUT_LEFT | CUT_HEIGHT, CUT_RIGHT | CUT_HEIGHT,
                           CUT_LEFT | CUT_RIGHT | CUT_HEIGHT})


def box_cuts(box: BoundingBox, width_px: int, height_px: int, margin_fraction: float) -> int:
    """Which image borders cut ``box`` (a sum of the ``CUT_*`` bits).

    An edge within ``margin_fraction`` of the image's size of the left or the right
    border, or of both the top and the bottom (the box spans the image's height).
    """
    mx, my = margin_fraction * width_px, margin_fraction * height_px
    return ((CUT_LEFT if box.x_min <= mx else 0) | (CUT_RIGHT if box.x_max >= width_px - mx else 0)
            | (CUT_HEIGHT if box.y_min <= my and box.y_max >= height_px - my else 0))


class DiverTracker:
    """Tracks every diver in the detector's boxes, and gives each its shoulders.

    Parameters
    ----------
    config
        The ``targeting`` section of the configuration.
    edge_margin_fraction
        How near an image border a box's edge counts as cut by it (``cut_track_gate``).
    """

    def __init__(self, config: TargetingConfig, edge_margin_fraction: float = 0.01) -> None:
        self._config = config
        self._cut_gate = config.cut_track_gate
        self._edge_margin = edge_margin_fraction
        self._horizon_s = config.track_timeout_s
        self._age_from_box = config.gate_age_from == "box"
        self._log_gate_scale = math.log(config.gate_scale)
        self._gate_distance = config.gate_distance
        self._gate_growth_per_s = config.gate_growth_per_s
        self._velocity_gain = config.velocity_gain
        self._birth_confidence = config.birth_confidence
        self._min_hits = config.min_hits
        self.tracks: list[Track] = []
        """Live tracks, tentative and confirmed, in order of creation."""
        self._serials = 0
        self._ids = 0

    def reset(self) -> None:
        """Forget every track (ids are not reused afterwards)."""
        self.tracks.clear()

    def box_cost(self, track: Track, box: BoundingBox, t: float) -> float:
        """The cost of matching ``box`` to ``track`` at ``t``; ``_INFEASIBLE`` outside the gates."""
        return self._box_cost(track, track.predicted(t, self._horizon_s), box, t)

    def _box_cost(
        self, track: Track, p: _Prediction, box: BoundingBox, t: float, cuts: int = 0,
        gates_only: bool = False,
    ) -> float:
        """:meth:`box_cost` given the track's prediction ``p`` at ``t`` (and the box's ``cuts``).

        With ``gates_only`` a pair within the gates may cost :data:`_WITHIN_GATES` instead
        (below ``_INFEASIBLE`` as its cost is): where only feasibility counts, as for one
        track and one box, the IoU is then not computed.
        """
        if self._cut_gate and track.box_cuts in _SEVERAL_CUTS and not track.box_cuts & cuts:
            return _INFEASIBLE  # an image-filling diver's track: only a box cut the same way
        cx, cy, w, h = p
        x_min, y_min, x_max, y_max = box.x_min, box.y_min, box.x_max, box.y_max
        area, box_area = w * h, (x_max - x_min) * (y_max - y_min)
        if not (area > 0.0 and box_area > 0.0):
            return _INFEASIBLE  # a degenerate box (its area underflows): nothing to compare
        size = math.sqrt(0.5 * (area + box_area))
        bx, by = 0.5 * (x_min + x_max), 0.5 * (y_min + y_max)  # box.center_px
        distance = math.hypot(bx - cx, by - cy) / size
        gate = self._gate_distance + self._gate_growth_per_s * self._gate_age_s(track, t)
        scale = 0.5 * (math.log(box_area) - math.log(area))  # the ratio itself may underflow
        if not distance <= gate or not abs(scale) <= self._log_gate_scale:
            return _INFEASIBLE
        if gates_only and 1.0 + distance + abs(scale) < _INFEASIBLE:
            return _WITHIN_GATES  # 1 - IoU is at most 1: the cost is below _INFEASIBLE
        return (1.0 - _iou(p, box, area, box_area)) + distance + abs(scale)

    def _gate_age_s(self, track: Track, t: float) -> float:
        """How long the track's gates have been widening at ``t`` (``gate_age_from``) [s]."""
        age_s = t - (track.box_s if self._age_from_box else track.last_seen_s)
        return 0.0 if 0.0 > age_s else age_s  # max(age_s, 0.0)

    def update_boxes(
        self, t: float, boxes: Sequence[BoundingBox], image_size: tuple[int, int] | None = None
    ) -> dict[int, int]:
        """Match one detector output (valid diver boxes) taken at ``t`` [s].

        Returns, for each track matched, its serial -> the index of its box.  Unmatched
        confident boxes start tentative tracks; unmatched tentative tracks are dropped.
        ``image_size`` (width, height [px]) tells which boxes the image's borders cut
        (``cut_track_gate``); without it none counts as cut.
        """
        tracks = self.tracks
        n_tracks, n_boxes = len(tracks), len(boxes)
        matched: dict[int, int] = {}
        cuts = [0] * n_boxes
        if self._cut_gate and image_size is not None:
            cuts = [box_cuts(b, image_size[0], image_size[1], self._edge_margin) for b in boxes]
        if n_tracks == 1 and n_boxes == 1:
            # One track, one box: their pair is the whole assignment, if within the gates (the
            # usual case, taken without a cost matrix and the solver's checks)
            tr, b = tracks[0], boxes[0]
            p = tr.predicted(t, self._horizon_s)
            if self._box_cost(tr, p, b, t, cuts[0], gates_only=True) < _INFEASIBLE:
                matched[tr.serial] = 0
                self._match(tr, p, b, t, cuts[0])
        elif tracks and boxes:
            horizon_s = self._horizon_s
            predictions: list[_Prediction] = []
            cost: list[list[float]] = []
            for tr in tracks:
                p = tr.predicted(t, horizon_s)
                predictions.append(p)
                cost.append([self._box_cost(tr, p, b, t, c)
                             for b, c in zip(boxes, cuts, strict=True)])
            for i, j in linear_sum_assignment(cost):
                if cost[i][j] < _INFEASIBLE:
                    matched[tracks[i].serial] = j
                    self._match(tracks[i], predictions[i], boxes[j], t, cuts[j])
        if len(matched) == n_tracks == n_boxes:
            return matched  # every track matched, every box taken: nothing to drop or start
        if self._config.rematch_at_rest and len(matched) < len(tracks):
            self._rematch_at_rest(t, boxes, matched, cuts)
        if self._config.rematch_shoulders_s > 0.0 and len(matched) < len(tracks):
            self._rematch_by_shoulders(t, boxes, matched, cuts)
        taken = set(matched.values())
        self.tracks = [tr for tr in tracks if tr.track_id is not None or tr.serial in matched]
        for j, b in enumerate(boxes):
            if j not in taken and b.confidence >= self._birth_confidence:
                self._serials += 1
                self.tracks.append(Track(self._serials, b, t, t, t, None, 1, 0.0, 0.0,
                                         b.confidence, 1, box_cuts=cuts[j]))
                matched[self._serials] = j
                self._confirm_if_due(self.tracks[-1])
        return matched

    def _rematch_at_rest(
        self, t: float, boxes: Sequence[BoundingBox], matched: dict[int, int], cuts: list[int]
    ) -> None:
        """Unmatched confirmed tracks take unmatched boxes that their diver at rest would give.

        The constant-velocity prediction extrapolates a velocity estimated from noisy boxes;
        over a gap in the detections it can leave the gates while the diver has not moved
        (``rematch_at_rest``).  Oldest track first, each takes the unmatched box of least
        cost against its last box, under the same gates, widened by the time since it.
        """
        taken = set(matched.values())
        for tr in self.tracks:
            if not tr.confirmed or tr.serial in matched:
                continue
            at_rest = tr.predicted(t, 0.0)  # no horizon: the last box where it was
            best, best_cost = -1, _INFEASIBLE
            for j, box in enumerate(boxes):
                if j in taken:
                    continue
                cost = self._box_cost(tr, at_rest, box, t, cuts[j])
                if cost < best_cost:
                    best, best_cost = j, cost
            if best >= 0:
                self._rematch(tr, best, boxes, matched, taken, t, cuts)

    def _rematch_by_shoulders(
        self, t: float, boxes: Sequence[BoundingBox], matched: dict[int, int], cuts: list[int]
    ) -> None:
        """Unmatched confirmed tracks take unmatched boxes that hold their recent shoulders.

        Oldest track first; of several such boxes, the one whose centre is nearest the
        shoulders' midpoint (``rematch_shoulders_s``).
        """
        taken = set(matched.values())
        for tr in self.tracks:
            mid = tr.shoulder_mid_px
            if (not tr.confirmed or tr.serial in matched or mid is None
                    or t - tr.shoulders_s > self._config.rematch_shoulders_s):
                continue
            best, best_d = -1, math.inf
            for j, b in enumerate(boxes):
                holds = b.x_min <= mid[0] <= b.x_max and b.y_min <= mid[1] <= b.y_max
                if j in taken or not holds:
                    continue
                bx, by = b.center_px
                d = math.hypot(bx - mid[0], by - mid[1])
                if d < best_d:
                    best, best_d = j, d
            if best >= 0:
                self._rematch(tr, best, boxes, matched, taken, t, cuts)

    def _rematch(self, track: Track, j: int, boxes: Sequence[BoundingBox],
                 matched: dict[int, int], taken: set[int], t: float, cuts: list[int]) -> None:
        """Give the box ``j`` to ``track``, left unmatched by the assignment.

        Its velocity is corrected against the prediction that missed.
        """
        matched[track.serial] = j
        taken.add(j)
        self._match(track, track.predicted(t, self._horizon_s), boxes[j], t, cuts[j])

    def _match(
        self, track: Track, p: _Prediction, box: BoundingBox, t: float, cuts: int = 0
    ) -> None:
        """Update ``track`` (whose prediction at ``t`` is ``p``) with ``box`` (its ``cuts``)."""
        dt = t - track.box_s
        if dt > 1e-6:  # the velocity update of an alpha-beta filter with alpha = 1
            px, py, _, _ = p
            bx, by = 0.5 * (box.x_min + box.x_max), 0.5 * (box.y_min + box.y_max)  # center_px
            gain = self._velocity_gain
            track.velocity_x_px_s += gain * (bx - px) / dt
            track.velocity_y_px_s += gain * (by - py) / dt
        track.box, track.box_s, track.last_seen_s = box, t, t
        track.box_cuts = cuts
        track.confidence_sum += box.confidence
        track.boxes_matched += 1
        if box.confidence >= self._birth_confidence:
            track.hits += 1
        if track.track_id is None:
            self._confirm_if_due(track)

    def _confirm_if_due(self, track: Track) -> None:
        if track.track_id is None and track.hits >= self._min_hits:
            self._ids += 1
            track.track_id = self._ids

    def update_poses(
        self, t: float, midpoints: Sequence[tuple[float, float]], widths_px: Sequence[float]
    ) -> dict[int, int]:
        """Give one pose output's shoulders (midpoints [px], widths [px]) to the tracks.

        A pair may go to a track whose predicted box at ``t`` holds its midpoint; the
        assignment minimises the midpoints' normalised distances to the box centres.
        Returns, for each track given shoulders, its serial -> the index of the pair.
        """
        tracks = self.tracks
        if not tracks or not midpoints:
            return {}
        horizon_s = self._horizon_s
        given: dict[int, int] = {}
        if len(tracks) == 1 and len(midpoints) == 1:  # one track, one pair: as for the boxes
            tr = tracks[0]
            if self._pose_cost(tr, tr.predicted(t, horizon_s), midpoints[0], t) < _INFEASIBLE:
                given[tr.serial] = 0
                self._give_shoulders(tr, t, midpoints[0], widths_px[0])
            return given
        cost: list[list[float]] = []
        for tr in tracks:
            p = tr.predicted(t, horizon_s)
            cost.append([self._pose_cost(tr, p, m, t) for m in midpoints])
        for i, j in linear_sum_assignment(cost):
            if cost[i][j] < _INFEASIBLE:
                tr = tracks[i]
                given[tr.serial] = j
                self._give_shoulders(tr, t, midpoints[j], widths_px[j])
        return given

    def _give_shoulders(
        self, track: Track, t: float, midpoint: tuple[float, float], width_px: float
    ) -> None:
        """Give ``track`` the shoulders (``midpoint``, ``width_px`` [px]) seen at ``t`` [s]."""
        if t > track.last_seen_s:  # track.last_seen_s = max(track.last_seen_s, t)
            track.last_seen_s = t
        track.shoulder_width_px, track.shoulders_s = width_px, t
        track.shoulder_mid_px = midpoint

    def _pose_cost(
        self, track: Track, p: _Prediction, midpoint: tuple[float, float], t: float
    ) -> float:
        cx, cy, w, h = p
        if not (w > 0.0 and h > 0.0):
            return _INFEASIBLE
        dx, dy = (midpoint[0] - cx) / w, (midpoint[1] - cy) / h
        half_w = half_h = 0.5  # inside the predicted box ...
        if self._age_from_box:  # ... widened on each side by the distance gate's growth
            grow_px = self._gate_growth_per_s * self._gate_age_s(track, t) * math.sqrt(w * h)
            half_w, half_h = 0.5 + grow_px / w, 0.5 + grow_px / h
        if not (abs(dx) <= half_w and abs(dy) <= half_h):
            return _INFEASIBLE  # the midpoint is outside the box
        return dx * dx + dy * dy

    def prune(self, t: float) -> None:
        """Drop the confirmed tracks unmatched for longer than ``track_timeout_s`` at ``t``."""
        timeout_s = self._config.track_timeout_s
        for tr in self.tracks:
            if not t - tr.last_seen_s <= timeout_s:  # one to drop: filter the list
                self.tracks = [tr for tr in self.tracks if t - tr.last_seen_s <= timeout_s]
                return

    def confirmed(self) -> list[Track]:
        """The confirmed tracks, in order of creation."""
        return [tr for tr in self.tracks if tr.track_id is not None]

    def find(self, track_id: int) -> Track | None:
        """The live confirmed track with this id, or None."""
        for tr in self.tracks:
            if tr.track_id == track_id:
                return tr
        return None
