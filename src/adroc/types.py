"""Value objects every room speaks.

Pixel coordinates have their origin at the top-left corner of the image, x to
the right and y down.  Perception value objects do not validate themselves:
they carry untrusted data from a detector or a network, and the DRP estimator
decides what to accept (and counts what it rejects).  :class:`Command` is the
exception: it is what reaches thrusters, so it is always finite and in range.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from adroc._validate import as_real


@dataclass(frozen=True, slots=True)
class BoundingBox:
    """A detection box in pixels, with the detector's confidence and class label."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float
    confidence: float
    label: str = "diver"
    track_id: int | None = None
    """Identity of the diver, when a tracker provides one (seam for several divers)."""

    @property
    def width_px(self) -> float:
        """Box width [px]."""
        return self.x_max - self.x_min

    @property
    def height_px(self) -> float:
        """Box height [px]."""
        return self.y_max - self.y_min

    @property
    def center_px(self) -> tuple[float, float]:
        """Box centroid (x, y) [px]."""
        return (0.5 * (self.x_min + self.x_max), 0.5 * (self.y_min + self.y_max))


@dataclass(frozen=True, slots=True)
class Keypoint:
    """One body joint in pixels with its confidence in [0, 1]."""

    x_px: float
    y_px: float
    confidence: float = 1.0


@dataclass(frozen=True, slots=True)
class Shoulders:
    """Left and right shoulder joints of one person.

    "Left" is the person's own left, as pose estimators report it; adroc uses
    only the midpoint and the distance between the two, so a left/right swap
    does not change the result.
    """

    left: Keypoint
    right: Keypoint
    track_id: int | None = None


@dataclass(frozen=True, slots=True)
class PerceptionFrame:
    """What perception saw in one camera image.

    ``boxes`` is None when no detector ran on this image (an empty tuple means
    one ran and found nothing); likewise ``shoulders`` for the pose estimator.
    Detector and pose estimator usually run at different rates, so a frame
    often carries only one of the two.
    """

    timestamp_s: float
    image_width_px: int
    image_height_px: int
    boxes: tuple[BoundingBox, ...] | None = None
    shoulders: tuple[Shoulders, ...] | None = None


class DRPSource(enum.Enum):
    """Which perception source a DRP quantity came from."""

    BOX = "box"
    """The detector's bounding box only."""
    POSE = "pose"
    """The pose estimator's shoulders only."""
    BOTH = "both"
    """The mean of the box centroid and the shoulder midpoint (target point only)."""


@dataclass(frozen=True, slots=True)
class DRP:
    """A diver-relative position: target point and pseudo distance (paper §IV-B).

    ``timestamp_s`` is when the estimate was made; ``observed_at_s`` is the
    time of the newest perception input it used.
    """

    timestamp_s: float
    observed_at_s: float
    target_x_px: float
    target_y_px: float
    pseudo_distance: float
    target_source: DRPSource
    pd_source: DRPSource
    image_width_px: int
    image_height_px: int
    track_id: int | None = None
    components: PDComponents | None = None
    """Both PDs the estimator computed, whichever one ``pseudo_distance`` is."""
    predicted: bool = False
    """A filter's prediction on a tick without a new observation (``observed_at_s`` is
    then still the last real observation's time)."""
    uncertainty: DRPUncertainty | None = None
    """A filter's standard deviations of the emitted values (None without a filter)."""

    @property
    def error_forward(self) -> float:
        """Eq. 2: 1 - PD; positive when farther than ideal."""
        return 1.0 - self.pseudo_distance

    @property
    def error_yaw(self) -> float:
        """Eq. 3: (target_x - center_x) / image_width; positive when the diver is to the right."""
        return (self.target_x_px - 0.5 * self.image_width_px) / self.image_width_px

    @property
    def error_pitch(self) -> float:
        """Eq. 4: (target_y - center_y) / image_height; positive when the diver is below centre."""
        return (self.target_y_px - 0.5 * self.image_height_px) / self.image_height_px


@dataclass(frozen=True, slots=True)
class PDComponents:
    """The box-width and shoulder-width PDs behind one DRP, each with its observation time.

    A PD is None when that source had no fresh observation.
    """

    box_pd: float | None
    box_observed_at_s: float | None
    pose_pd: float | None
    pose_observed_at_s: float | None
    box_calibrated: bool = False
    """Whether ``box_pd`` used a box/shoulder ratio learned online for this diver."""
    pose_foreshortening: float = 1.0
    """The factor ``pose_pd`` was multiplied by for a turned diver's foreshortened shoulders
    (``calibration.head_foreshortening``; 1: not corrected)."""


@dataclass(frozen=True, slots=True)
class DRPUncertainty:
    """Standard deviations of a filtered DRP's target point [px] and pseudo distance."""

    target_x_std_px: float
    target_y_std_px: float
    pd_std: float


def _unit(value: object) -> float:
    if type(value) is float and -1.0 <= value <= 1.0:
        return value  # already a finite float in range (the common case)
    v = as_real(value)  # None for NaN, inf, huge integers and non-numbers
    if v is None:
        return 0.0
    return max(-1.0, min(1.0, v))


@dataclass(frozen=True, slots=True)
class Command:
    """A normalised motion command, each axis in [-1, 1], body frame.

    surge: positive forward.  yaw: positive turns to starboard (right).
    pitch: positive raises the bow (nose up).  Values that are not finite numbers
    (NaN, inf, integers too large for a float, non-numbers) become 0, values outside
    [-1, 1] are clipped, and numpy scalars become Python floats, all on construction,
    so a Command is always safe to send.
    """

    surge: float = 0.0
    yaw: float = 0.0
    pitch: float = 0.0

    def __post_init__(self) -> None:
        surge, yaw, pitch = self.surge, self.yaw, self.pitch
        if (type(surge) is float and -1.0 <= surge <= 1.0 and type(yaw) is float
                and -1.0 <= yaw <= 1.0 and type(pitch) is float and -1.0 <= pitch <= 1.0):
            return  # finite floats in range already (the common case): _unit keeps each as it is
        object.__setattr__(self, "surge", _unit(surge))
        object.__setattr__(self, "yaw", _unit(yaw))
        object.__setattr__(self, "pitch", _unit(pitch))

    @classmethod
    def zero(cls) -> Command:
        """The neutral command."""
        return _ZERO

    def capped(self, cap: float) -> Command:
        """Return this command with every axis clamped to [-cap, cap] (itself if already)."""
        if -cap <= self.surge <= cap and -cap <= self.yaw <= cap and -cap <= self.pitch <= cap:
            return self
        return Command(
            max(-cap, min(cap, self.surge)),
            max(-cap, min(cap, self.yaw)),
            max(-cap, min(cap, self.pitch)),
        )

    def is_zero(self) -> bool:
        """True when every axis is exactly 0."""
        return self.surge == 0.0 and self.yaw == 0.0 and self.pitch == 0.0


_ZERO = Command()


class State(enum.Enum):
    """The four states of the ADROC state machine (paper §III-B)."""

    INIT = "INIT"
    """Starting up: decide between SEARCH and APPROACH."""
    SEARCH = "SEARCH"
    """No diver visible: run the search behaviour."""
    APPROACH = "APPROACH"
    """Diver visible: the approach controller drives the vehicle."""
    CONCLUDE = "CONCLUDE"
    """Stable at the ideal position: stop (terminal)."""


@dataclass(frozen=True, slots=True)
class Transition:
    """One state-machine transition, with its time and reason."""

    time_s: float
    from_state: State
    to_state: State
    reason: str


@dataclass(slots=True)
class RejectionCounter:
    """Counts rejected inputs by reason (mutable, owned by the component that rejects)."""

    counts: dict[str, int] = field(default_factory=dict)

    def add(self, reason: str) -> None:
        """Count one rejection for ``reason``."""
        self.counts[reason] = self.counts.get(reason, 0) + 1

    @property
    def total(self) -> int:
        """Total rejections."""
        return sum(self.counts.values())

    def by_reason(self) -> dict[str, int]:
        """A copy of the counts, sorted by reason (for summaries and JSON)."""
        return dict(sorted(self.counts.items()))
