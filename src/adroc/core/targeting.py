"""One target among several divers, chosen by a policy and never switched without a reason.

:class:`DiverTargeting` runs a :class:`~adroc.core.tracking.DiverTracker` on the
estimator's valid boxes and shoulders and keeps one target track.  The policy of the
``targeting`` section chooses a target only when there is none (at the start, or when
the target was lost); once chosen, the target is kept through misses, crossings and
other divers coming closer, and changes only for a reason, which is logged as a
:class:`TargetChange`:

* ``"acquired"``: there was no target and a confirmed track was chosen;
* ``"target_lost"``: the target's track went unseen for ``track_timeout_s`` (the new
  target is the policy's choice among the others, or none);
* ``"requested"``: :meth:`DiverTargeting.request` asked for another confirmed track;
* ``"rechoice"`` (only with ``rechoice_margin > 0``): another confirmed track has been
  better by the policy's own measure, its median score over ``rechoice_median_s`` above
  ``1 + rechoice_margin`` times the target's, for ``rechoice_dwell_s`` (hysteresis: a
  margin and a dwell), within ``rechoice_within_s`` of the choice and while the target's
  score is under ``rechoice_below_score``; a track deposed so is never re-chosen;
* ``"reset"``: the estimator was reset (a clock fault).
"""

from __future__ import annotations

import statistics
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

from adroc.config import DRPConfig
from adroc.config.targeting import TargetingConfig
from adroc.core.tracking import DiverTracker, Track
from adroc.types import BoundingBox


@dataclass(frozen=True, slots=True)
class TargetChange:
    """One change of target, with its time and reason (see the module docstring)."""

    time_s: float
    from_id: int | None
    to_id: int | None
    reason: str


@dataclass(frozen=True, slots=True)
class TrackView:
    """What a renderer needs of one confirmed track."""

    track_id: int
    box: BoundingBox
    """The track's predicted box at the time asked for."""
    is_target: bool


class DiverTargeting:
    """The tracker and the target choice, fed frame by frame in timestamp order.

    Parameters
    ----------
    config
        The ``targeting`` section (its policy is not ``"single"``).
    drp
        The ``drp`` section: its target ratios give the pseudo distance of ``"closest"``,
        its observation timeout says whether a track's shoulders are still current.
    """

    def __init__(self, config: TargetingConfig, drp: DRPConfig) -> None:
        self._config = config
        self._drp = drp
        self.tracker = DiverTracker(config, drp.edge_margin_fraction)
        self._target: Track | None = None
        self.target_id: int | None = None
        """The target track's id, or None when there is no target (set with the target, in
        :meth:`_change`: a target is a confirmed track, whose id never changes; an attribute,
        not a property, since the estimator reads it around every output)."""
        self.changes: list[TargetChange] = []
        """Every change of target, oldest first."""
        self.switches = 0
        """Times the target became a diver other than the one last targeted (a gap with no
        target in between does not hide a switch; the first acquisition is not one)."""
        self._last_id: int | None = None
        self._image_width_px = 1
        self._scores: dict[int, deque[tuple[float, float]]] = {}
        """Per track serial, (time, score) at each box matched (only with a re-choice)."""
        self._better_since_s: dict[int, float] = {}
        self._deposed: set[int] = set()
        self._chosen_s = 0.0
        # The config is frozen: which re-choice runs is read once, not on every output.
        rechoice = config.rechoice_margin > 0.0
        self._rechoice_on_boxes = rechoice
        self._scores_on_boxes = rechoice and config.rechoice_measure == "score"
        self._shoulders_on_poses = rechoice and config.rechoice_measure == "shoulders"

    def reset(self, t: float) -> None:
        """Forget every track and the target (logged as ``"reset"`` at ``t`` when there was one)."""
        self.tracker.reset()
        self._scores.clear()
        self._better_since_s.clear()
        self._change(t, None, "reset")

    def request(self, track_id: int, t: float) -> bool:
        """Make the confirmed track ``track_id`` the target at ``t``; False if there is none."""
        track = self.tracker.find(track_id)
        if track is None:
            return False
        if track is not self._target:
            self._change(t, track, "requested")
        return True

    def on_boxes(
        self, t: float, boxes: Sequence[BoundingBox], image_width_px: int,
        image_height_px: int | None = None,
    ) -> BoundingBox | None:
        """Take one detector output at ``t``; the target's box in it, or None.

        The box is returned as delivered; its track is :attr:`target_id`.

        The image's height, when given, tells which boxes its borders cut
        (``targeting.cut_track_gate``).
        """
        self._image_width_px = image_width_px
        size = None if image_height_px is None else (image_width_px, image_height_px)
        matched = self.tracker.update_boxes(t, boxes, size)
        self._settle(t)
        if self._rechoice_on_boxes:
            # (neither call below adds or drops a track, so one confirmed track, the usual case,
            # is the confirmed list as it stands: no copy is built)
            tracks = self.tracker.tracks
            confirmed = (tracks if len(tracks) == 1 and tracks[0].track_id is not None
                         else self.tracker.confirmed())
            self._record_scores(t, confirmed, matched if self._scores_on_boxes else {})
            self._maybe_rechoose(t, confirmed)
        target = self._target
        if target is None or target.serial not in matched:
            return None
        return boxes[matched[target.serial]]

    def on_poses(
        self, t: float, midpoints: Sequence[tuple[float, float]], widths_px: Sequence[float]
    ) -> int | None:
        """Take one pose output at ``t``; the index of the target's shoulders in it, or None."""
        given = self.tracker.update_poses(t, midpoints, widths_px)
        self._settle(t)
        if self._shoulders_on_poses:
            scale = self._image_width_px * self._drp.pose_target_ratio
            for tr in self.tracker.tracks:
                if tr.track_id is not None and tr.serial in given:  # confirmed, given a pair
                    pd = widths_px[given[tr.serial]] / scale
                    history = self._scores.get(tr.serial)  # self._history(...), written out
                    if history is None:
                        history = self._scores[tr.serial] = deque()
                    history.append((t, pd))
        target = self._target
        return None if target is None else given.get(target.serial)

    def views(self, t: float) -> tuple[TrackView, ...]:
        """The confirmed tracks' predicted boxes at ``t``, the target marked."""
        horizon = self._config.track_timeout_s
        return tuple(
            TrackView(tr.track_id, tr.predicted_box(t, horizon), tr is self._target)
            for tr in self.tracker.confirmed()
            if tr.track_id is not None
        )

    # -- the choice ------------------------------------------------------------------------
    def _settle(self, t: float) -> None:
        self.tracker.prune(t)
        target = self._target
        if target is not None and target in self.tracker.tracks:
            return  # kept: a target is never given up while its track lives
        choice = self._choose(t)
        if target is not None:
            self._change(t, choice, "target_lost")
        elif choice is not None:
            self._change(t, choice, "acquired")

    def _choose(self, t: float) -> Track | None:
        candidates = self.tracker.confirmed()
        policy = self._config.policy
        if policy == "id":
            wanted = self._config.target_id
            return next((tr for tr in candidates if tr.track_id == wanted), None)
        best: Track | None = None
        best_score = 0.0
        for tr in candidates:  # in creation order: the older track wins a tie
            score = self._score(tr, t, policy)
            if best is None or score > best_score:
                best, best_score = tr, score
        return best

    def _score(self, track: Track, t: float, policy: str) -> float:
        if policy == "largest":
            return track.box.width_px * track.box.height_px
        if policy == "most_confident":
            return track.mean_confidence
        if policy == "first_seen":
            return -track.first_seen_s
        # "closest": the pseudo distance (eq. 1), from the shoulders while they are current.
        drp, w = self._drp, self._image_width_px
        width = track.shoulder_width_px
        if width is not None and t - track.shoulders_s <= drp.observation_timeout_s:
            return width / (w * drp.pose_target_ratio)
        return track.box.width_px / (w * drp.box_target_ratio)

    # -- the re-choice ---------------------------------------------------------------------
    def _record_scores(self, t: float, confirmed: list[Track], matched: dict[int, int]) -> None:
        """Add the score of each ``confirmed`` track in ``matched``; drop what is too old."""
        policy, horizon = self._config.policy, self._config.rechoice_median_s
        for tr in confirmed:
            history = self._history(tr.serial)
            if tr.serial in matched:
                history.append((t, self._score(tr, t, policy)))
            while history and t - history[0][0] > horizon:
                history.popleft()
        if len(self._scores) > len(confirmed):  # (each confirmed track has its history now)
            live = {tr.serial for tr in confirmed}
            for serial in [s for s in self._scores if s not in live]:  # a dropped track's
                del self._scores[serial]
                self._better_since_s.pop(serial, None)

    def _history(self, serial: int) -> deque[tuple[float, float]]:
        """The (time, score) samples of the track ``serial`` (started empty if there are none)."""
        history = self._scores.get(serial)
        if history is None:
            history = self._scores[serial] = deque()
        return history

    def _median_score(self, track: Track) -> float | None:
        history = self._scores.get(track.serial)
        return statistics.median([s for _, s in history]) if history else None

    def _maybe_rechoose(self, t: float, confirmed: list[Track]) -> None:
        cfg, target = self._config, self._target
        if target is None:
            return
        if not self._better_since_s and len(confirmed) == 1 and confirmed[0] is target:
            return  # the target alone, the usual case: as below, without building the list
        challengers = [tr for tr in confirmed
                       if tr is not target and tr.serial not in self._deposed]
        if not challengers and not self._better_since_s:
            return  # no one to compare with and no dwell to forget: nothing would change
        own = self._median_score(target)
        if own is None and cfg.rechoice_measure == "shoulders":
            own = 0.0  # none of the target's shoulders reported: any pair is more prominent
        within = cfg.rechoice_within_s is None or t - self._chosen_s <= cfg.rechoice_within_s
        below = (own is not None and
                 (cfg.rechoice_below_score is None or own < cfg.rechoice_below_score))
        if own is None or not (within and below):
            self._better_since_s.clear()
            return
        best: Track | None = None
        best_held_s = -1.0
        for tr in challengers:
            score = self._median_score(tr)
            if score is None:
                continue
            if score <= own * (1.0 + cfg.rechoice_margin):
                self._better_since_s.pop(tr.serial, None)
                continue
            held_s = t - self._better_since_s.setdefault(tr.serial, t)
            if held_s >= cfg.rechoice_dwell_s and held_s > best_held_s:
                best, best_held_s = tr, held_s
        if best is not None:
            self._deposed.add(target.serial)
            self._change(t, best, "rechoice")

    def _change(self, t: float, to: Track | None, reason: str) -> None:
        before = self.target_id
        self._target = to
        after = self.target_id = None if to is None else to.track_id
        if before == after:
            return
        self._chosen_s = t
        self._better_since_s.clear()
        self.changes.append(TargetChange(t, before, after, reason))
        if after is not None:
            if self._last_id is not None and after != self._last_id:
                self.switches += 1
            self._last_id = after
