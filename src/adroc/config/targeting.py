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
    gate_scale: float = 2.0
    """A box may match a track only if its size (square root of its area) is within this
    factor of the track's."""
    velocity_gain: float = 0.5
    """Gain of the constant-velocity prediction's velocity update in [0, 1] (0: no
    prediction, the track waits where it was last seen)."""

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
        check_in_range(self.rematch_shoulders_s, "targeting.rematch_shoulders_s", 0.0, 3600.0)
