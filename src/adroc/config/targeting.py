"""The ``targeting`` section of the configuration tree: several divers, one target.

Part of :class:`adroc.config.AdrocConfig` (a ``[targeting]`` table in a configuration
file); :mod:`adroc.core.tracking` and :mod:`adroc.core.targeting` read it.  With the
default ``policy = "single"`` no tracker runs and the estimator picks the most confident
box and pose of each output, as the paper does (assumption A3).  The defaults' sources
and assumptions: ``docs/sources.md#multi-diver-tracking``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from adroc._validate import check_fields, check_in_range, check_int_in_range
from adroc.errors import ConfigError

TargetPolicy = Literal["single", "closest", "largest", "most_confident", "first_seen", "id"]
GateAge = Literal["match", "box"]


@dataclass(frozen=True)
class TargetingConfig:
    """Which diver ADROC approaches when it sees several, and how they are told apart."""

    policy: TargetPolicy = "single"
    """'single': no tracker, the most confident box and pose of each output (the paper).
    Otherwise every diver is tracked and the target, once chosen, is kept until it is lost:
    'closest' (highest pseudo distance), 'largest' (largest box), 'most_confident' (highest
    mean box confidence), 'first_seen' (the oldest track), 'id' (the track ``target_id``)."""
    target_id: int | None = None
    """The track to approach under ``policy = "id"`` (ids are 1, 2, ... in order of
    confirmation)."""
    min_hits: int = 3
    """Detector outputs a new track must be matched in, each with a box of at least
    ``birth_confidence``, before it is confirmed (and may become the target)."""
    birth_confidence: float = 0.5
    """Boxes under this confidence keep existing tracks alive but neither start nor confirm one."""
    track_timeout_s: float = 2.0
    """A confirmed track matched by no box (and no shoulders) for longer than this is dropped
    [s]; when it is the target, the target is lost (a logged switch)."""
    gate_distance: float = 0.5
    """A box may match a track only if its centre is within this many box sizes (square root
    of the mean area) of the track's predicted centre."""
    gate_growth_per_s: float = 1.0
    """The distance gate widens by this many box sizes per second the track goes unmatched
    (from when, ``gate_age_from`` says)."""
    gate_age_from: GateAge = "match"
    """What the gates' age counts from. 'match': the track's last match, by a box or by
    shoulders (a pair of shoulders resets it though it does not move the track's box).
    'box': the box the track's prediction runs from, and the shoulders' gate (the predicted
    box) widens with it too, by ``gate_growth_per_s`` box sizes a second, so a track whose
    detector frames were held up, kept alive by its shoulders meanwhile, still matches its
    diver's next box and shoulders after the diver has moved in the image."""
    rematch_shoulders_s: float = 0.0
    """A confirmed track that no box matched in a detector output takes, after the
    assignment, an unmatched box holding the midpoint of the track's own shoulders when
    those were seen within this long [s] (0: never). The shoulders say where the diver
    is when its box changed beyond the gates (arms opened, the box cut by the border, a
    stall the camera turned through), so the diver keeps its track instead of starting a
    new one that takes its shoulders while the old one lives on as a ghost."""
    rematch_at_rest: bool = False
    """Off by default.  On: a confirmed track that no box matched in a detector output takes,
    after the assignment, the unmatched box of least cost against its last box (its diver
    at rest), under the same gates.  The constant-velocity prediction extrapolates a
    velocity estimated from noisy boxes, so after a gap in the detections it can miss a
    diver who has not moved; the diver's next box would start a second track while the
    first lived on as a ghost (and a target on the ghost is later lost)."""
    cut_track_gate: bool = False
    """Off by default.  On: a track whose last box was cut by two or more image borders
    (of the left border, the right border and the image's full height, as
    ``drp.edge_box_pd`` judges a cut box) matches only a box cut by at least one of the
    same borders.  Such a box belongs to a diver filling the image (a crosser passing
    close to the camera): its size and centre are only bounds, so a whole box nearby
    (the target's, coming back out from behind it) must not be taken for its next one."""
    gate_scale: float = 2.0
    """A box may match a track only if its size (square root of its area) is within this
    factor of the track's."""
    velocity_gain: float = 0.5
    """Gain of the constant-velocity prediction's velocity update in [0, 1] (0: no
    prediction, the track waits where it was last seen)."""
    rechoice_margin: float = 0.0
    """0: the target, once chosen, is kept until it is lost (the default).  Above 0 (policy
    'closest' or 'largest' only): a re-choice, logged as ``"rechoice"``, when another
    confirmed track's median score (the policy's own measure: pseudo distance, box area)
    has been more than ``1 + rechoice_margin`` times the target's for ``rechoice_dwell_s``
    without a break.  A track that lost the target so is never chosen back by a re-choice."""
    rechoice_measure: Literal["score", "shoulders"] = "score"
    """What a re-choice compares: 'score', the policy's score at each box matched (with
    'closest' the pseudo distance from the shoulders while current, else from the box);
    'shoulders' (policy 'closest' only), the pseudo distance from each pair of shoulders
    given to the track, so every track is measured alike (a box's width depends on how
    the diver lies; with ``pose.max_people = 1`` only the most prominent pair is reported,
    and a target with no shoulders in the window counts as 0)."""
    rechoice_dwell_s: float = 1.0
    """How long a challenger must stay better by the margin before it becomes the target [s]."""
    rechoice_median_s: float = 1.0
    """The scores compared are each track's median over its samples (boxes matched, or
    with 'shoulders' pairs given) in the last this many seconds [s] (one frame is noisy)."""
    rechoice_within_s: float | None = None
    """A re-choice only up to this long after the target was acquired [s] (the first choice
    may have been made before the target's own track was confirmed); None: at any time."""
    rechoice_below_score: float | None = None
    """No re-choice once the target's median score reaches this (with 'closest' a pseudo
    distance: 1 is the ideal distance, so e.g. 0.7 keeps the final, stabilising phase of
    the approach free of switches); None: no such limit."""

    def __post_init__(self) -> None:
        check_fields(self, "targeting")
        if self.target_id is not None:
            check_int_in_range(self.target_id, "targeting.target_id", 1, 2**31 - 1)
        if self.policy == "id" and self.target_id is None:
            raise ConfigError("targeting.target_id must be set when targeting.policy = 'id'")
        check_int_in_range(self.min_hits, "targeting.min_hits", 1, 1000)
        check_in_range(self.birth_confidence, "targeting.birth_confidence", 0.0, 1.0)
        check_in_range(self.track_timeout_s, "targeting.track_timeout_s", 0.0, 3600.0,
                       low_open=True)
        check_in_range(self.gate_distance, "targeting.gate_distance", 0.0, 100.0, low_open=True)
        check_in_range(self.gate_growth_per_s, "targeting.gate_growth_per_s", 0.0, 100.0)
        check_in_range(self.gate_scale, "targeting.gate_scale", 1.0, 100.0, low_open=True)
        check_in_range(self.velocity_gain, "targeting.velocity_gain", 0.0, 1.0)
        check_in_range(self.rechoice_margin, "targeting.rechoice_margin", 0.0, 100.0)
        # "single" runs no tracker, so no targeting key acts: a preset's re-choice may stay set.
        if self.rechoice_margin > 0.0 and self.policy not in ("single", "closest", "largest"):
            raise ConfigError(
                "targeting.rechoice_margin > 0 needs targeting.policy = 'closest' or 'largest' "
                f"(a re-choice compares their scores), got policy = {self.policy!r}")
        if self.rechoice_measure == "shoulders" and self.policy not in ("single", "closest"):
            raise ConfigError("targeting.rechoice_measure = 'shoulders' needs "
                              f"targeting.policy = 'closest', got {self.policy!r}")
        check_in_range(self.rechoice_dwell_s, "targeting.rechoice_dwell_s", 0.0, 3600.0)
        check_in_range(self.rechoice_median_s, "targeting.rechoice_median_s", 0.0, 3600.0,
                       low_open=True)
        if self.rechoice_within_s is not None:
            check_in_range(self.rechoice_within_s, "targeting.rechoice_within_s", 0.0, 3600.0,
                           low_open=True)
        if self.rechoice_below_score is not None:
            check_in_range(self.rechoice_below_score, "targeting.rechoice_below_score",
                           0.0, 1e9, low_open=True)
        check_in_range(self.rematch_shoulders_s, "targeting.rematch_shoulders_s", 0.0, 3600.0)
