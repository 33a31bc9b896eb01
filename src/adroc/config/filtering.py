"""The ADROC+ sections ``filter`` and ``calibration`` (issue 15; both off by default)."""

from __future__ import annotations

from dataclasses import dataclass

from adroc._validate import (
    check_fields,
    check_finite,
    check_in_range,
    check_int_in_range,
    check_positive,
)
from adroc.config.common import FilterKind, PoseForeshortening
from adroc.errors import ConfigError


@dataclass(frozen=True)
class FilterConfig:
    """The DRP filter between the estimator and its consumers (see :mod:`adroc.core.filters`).

    ``kalman``: per axis (target x and y as fractions of the image, PD) a
    constant-velocity Kalman filter driven by the last command.  The ``*_per_command``
    gains are model assumptions (docs/sources.md#plus-filter), not measured figures.
    """

    kind: FilterKind = "none"
    """'none': raw DRPs (the paper); 'kalman': the filter."""
    target_noise: float = 0.02
    """Std of a target-point measurement, as a fraction of the image size."""
    box_pd_noise: float = 0.08
    """Std of a box-width PD measurement."""
    pose_pd_noise: float = 0.05
    """Std of a shoulder-width PD measurement."""
    target_accel_noise: float = 0.5
    """Process noise: white-acceleration density of the target point [image/s^2/sqrt(Hz)]."""
    pd_accel_noise: float = 0.3
    """Process noise: white-acceleration density of the PD [1/s^2/sqrt(Hz)]."""
    initial_rate_std: float = 0.3
    """Std of the unknown rates when the filter (re)starts [1/s]."""
    yaw_per_command: float = 0.7
    """Image widths per second the target moves left per unit of yaw command (assumption:
    LoCO's 0.77 rad/s turn in place at full command over its 64° in-water field of view)."""
    pitch_per_command: float = 0.0
    """Image heights per second the target moves down per unit of pitch command (0: no
    effect measurable per command in simulated approaches)."""
    surge_per_command: float = 0.0
    """PD per second gained per unit of surge, at PD = 1 (scaled by PD^2: PD is 1/distance);
    0: surge acts through the vehicle's slow acceleration, which the PD rate state follows."""
    gate_probability: float = 0.999
    """Measurements outside this chi-square probability are rejected as outliers."""
    max_rejections: int = 5
    """After this many rejected measurements in a row the filter restarts from the next."""
    max_predict_s: float = 0.0
    """Without a new observation the filter predicts for at most this long [s] (0: it
    emits nothing new until the next observation, and the consumers hold the last DRP as
    in the paper).  Off by default because measured to hurt in the simulated pool: on
    development seed 2 (243 trials) 95.5 % succeed without prediction, 94.7 % with 0.15 s
    and 87.2 % with 0.5 s, most of the difference in search failures (README, ADROC+)."""
    restart_after_s: float = 1.0
    """An observation more than this long after the previous one restarts the filter
    from it [s]: after a long gap the old rates and covariance say nothing."""
    max_pd_rate_per_s: float | None = None
    """None: the PD's rate state is unbounded (the default).  Set: it is held within
    +- this x PD^2 per second after every step (a projection onto what a vehicle can do:
    PD is the ideal distance over the distance, so closing at v m/s changes it by
    PD^2 v / ideal distance per second; 1.0 is 1.4 m/s at a 1.4 m ideal distance).
    Without a bound, a rate learnt from a few noisy PDs after a restart can carry the
    prediction away faster than the gate widens, so that every true PD is gated as an
    outlier while the PD runs on (traced on a development seed: PD 0.85 to -0.07 in
    0.5 s at a diver 1.1 m away, the vehicle surging at the speed cap)."""
    restart_far_margin: float | None = None
    """None: a restart after ``max_rejections`` rejections in a row takes the PD of the DRP
    that ended the run (the default).  Set: it takes that PD unless it reads farther than
    the median of the last three PDs from the same source by more than this fraction
    (PD < (1 - margin) x median); then it takes the median.  A far outlier is the dangerous
    one: it surges the vehicle at the diver while every true PD is gated against it.  Traced
    on development seeds 4 and 5 (the pool): a run of cut boxes near the diver ended on a
    pose PD of 0.25-0.40 where the diver's shoulders read 0.9-1.8, and the vehicle surged at
    the speed cap to 0.12-0.34 m of the diver.  A near outlier is kept: a turned diver's
    pose PD that jumps back up is the truth returning."""
    max_near_rejections: int | None = None
    """None: only ``max_rejections`` restarts the filter (the default).  Set: this many PDs
    of one kind in a row gated as *nearer* than the estimate restart it too, from the DRP
    that ended the run.  The dangerous run of outliers is the one a prediction runs away
    from: the filter reads the diver far while every PD says near, and the controller
    surges.  A far-side rejection or an accepted PD of that kind ends the run.  Only before
    CONCLUDE: holding station, such a restart only backs the vehicle off.  Measured on the
    development seeds (docs/adroc-plus.md, "Restarting sooner on near PDs")."""
    near_restart_needs_near_drp: bool = False
    """With ``max_near_rejections``: restart on a near run only when the DRP restarted from
    is itself nearer than the estimate by more than the gate (False: always).  A near run of
    box PDs beside a pose PD that agrees with the estimate otherwise restarts the filter at
    that same pose PD, again and again (traced: docs/adroc-plus.md, "Restarting sooner on
    near PDs")."""
    pose_foreshortening: PoseForeshortening = "fuse"
    """'fuse': every pose PD is fused (the default).  'nearer': a diver turned by theta
    shows shoulders foreshortened by cos(theta), so the pose PD reads too far and never
    too near; a pose PD that the *calibrated* box PD of the same DRP exceeds by more than
    ``foreshortening_margin`` is not fused (counted as ``pose_pd_foreshortened``), and
    the filter follows the box."""
    foreshortening_margin: float = 0.15
    """'nearer': the pose PD is foreshortened when box PD > pose PD x (1 + this)."""

    def __post_init__(self) -> None:
        check_fields(self, "filter")
        for name in ("target_noise", "box_pd_noise", "pose_pd_noise", "target_accel_noise",
                     "pd_accel_noise", "initial_rate_std"):
            check_positive(getattr(self, name), f"filter.{name}")
        for name in ("yaw_per_command", "pitch_per_command", "surge_per_command"):
            check_in_range(getattr(self, name), f"filter.{name}", 0.0, 100.0)
        if self.restart_far_margin is not None:
            check_in_range(self.restart_far_margin, "filter.restart_far_margin", 0.0, 1.0,
                           low_open=True)
        if self.max_pd_rate_per_s is not None:
            check_in_range(self.max_pd_rate_per_s, "filter.max_pd_rate_per_s", 0.0, 100.0,
                           low_open=True)
        p = check_in_range(self.gate_probability, "filter.gate_probability", 0.5, 1.0)
        if p == 1.0:
            raise ConfigError("filter.gate_probability must be < 1, got 1.0")
        check_int_in_range(self.max_rejections, "filter.max_rejections", 1, 10_000)
        if self.max_near_rejections is not None:
            check_int_in_range(self.max_near_rejections, "filter.max_near_rejections", 1,
                               10_000)
        check_in_range(self.max_predict_s, "filter.max_predict_s", 0.0, 10.0)
        check_in_range(self.restart_after_s, "filter.restart_after_s", 0.0, 60.0, low_open=True)
        check_in_range(self.foreshortening_margin, "filter.foreshortening_margin", 0.0, 10.0)


@dataclass(frozen=True)
class CalibrationConfig:
    """Online box calibration: learn this diver's box/shoulder width ratio (core/calibration)."""

    online: bool = False
    """Learn the ratio while box and shoulders are both seen, and use it for the box PD."""
    min_pairs: int = 15
    """Paired frames needed before the learned ratio is used."""
    window: int = 60
    """The ratio is the median (see ``quantile``) of the last this many accepted pairs."""
    max_pair_dt_s: float = 0.05
    """A box and a pose pair up when stamped at most this far apart [s]."""
    min_ratio: float = 0.8
    """Box/shoulder width ratios outside [min_ratio, max_ratio] are rejected."""
    max_ratio: float = 4.0
    gate: float = 0.25
    """Once calibrated, a pair further than this fraction from the median is rejected."""
    quantile: float = 0.5
    """The ratio is this quantile of the window's pairs (0.5: the median, the default;
    linear between order statistics otherwise).  A diver turned by theta shows shoulders
    foreshortened by cos(theta) and a box that shrinks less, so turned pairs only ever
    raise the box/shoulder ratio: a low quantile (e.g. 0.2) estimates the frontal ratio."""
    one_sided_gate: bool = False
    """Once calibrated, reject only pairs *above* the estimate by more than ``gate`` (a
    turned diver's), and accept any lower one (a more frontal view); with the symmetric
    gate a ratio first learned on a turned diver rejects the frontal pairs for good."""
    head_foreshortening: bool = False
    """Correct the pose PD of a turned diver (needs ``online``).  A turn about the vertical
    axis foreshortens the shoulders by cos(theta) but leaves vertical lengths alone, so the
    *head height* (the box's top edge to the shoulder line, an upright diver assumed) over
    the shoulder width rises by 1/cos(theta).  Its frontal value is learned online (the
    ``head_quantile`` of the pairs, gated one-sidedly: a turn only raises it); when a pair
    shows it more than ``foreshortening_margin`` above that, the pose PD is multiplied by
    the excess, i.e. taken from the head height instead of the shoulders.  A box whose top
    edge is at the image border gives no head height."""
    head_min_pairs: int = 15
    """Paired frames before the frontal head/shoulder ratio is used (with
    ``head_foreshortening``, at most ``window``)."""
    head_quantile: float = 0.5
    """The frontal head/shoulder ratio is this quantile of the window's pairs (the turned
    pairs are mostly gated out, so the median; a low quantile follows the head height's
    noise, which is largest at range: measured 0.72 there against 0.83 at 1.6 m)."""
    head_min_ratio: float = 0.2
    """Head/shoulder ratios outside [head_min_ratio, head_max_ratio] are rejected
    (Drillis & Contini: head height 0.182 of stature, about 0.8 of the shoulder width)."""
    head_max_ratio: float = 3.0
    head_frontal_prior: float | None = None
    """An upper bound on any diver's frontal head/shoulder ratio (unset: none).  Until this
    diver's own ratio is learnt (``head_min_pairs``) the correction judges pairs against
    it, and a learnt ratio above it is taken to come from a diver not yet seen facing the
    camera, so the bound is used instead.  A bound, not an estimate: a wider diver (a lower
    frontal ratio) seen turned is corrected only in part, so their PD reads nearer than
    uncorrected but still too far.  A frontal diver is never corrected while their ratio
    is under ``head_frontal_prior * (1 + foreshortening_margin)``.  0.95 (the example file
    for ArduSub): the head height, 0.182 of stature, over the paper's narrowest shoulders,
    33 cm, for a 1.72 m diver (docs/sources.md#plus-turn)."""
    head_min_shoulder_fraction: float = 0.0
    """The frontal head/shoulder ratio is learnt only from pairs whose shoulders span at
    least this fraction of the image width (0: every pair).  Far off, the box's corner
    noise (a fraction of the whole diver's height) swamps the head height: its 20 %
    quantile measured 0.74 at 4 m against 0.83 at 1.6 m.  Yet on the development seeds
    learning from every pair, judged on the median of 5 pairs, did best (0.1: turn 1.8
    points lower on both seeds; docs/adroc-plus.md)."""
    foreshortening_margin: float = 0.15
    """The pose PD is corrected only when a pair's head/shoulder ratio exceeds the frontal
    one by more than this fraction (the ratio's noise: a frontal diver stays uncorrected)."""
    foreshortening_pairs: int = 5
    """The correction judges the median of the last this many pairs' ratios."""
    foreshortening_hold_s: float = 0.5
    """A pair's correction applies to poses stamped up to this long after it [s]."""
    reset_on_lost: bool = True
    """Forget the learned ratio when the diver is lost (SEARCH entered): the next diver
    found may be another one.  A clock fault always forgets it."""

    def __post_init__(self) -> None:
        check_fields(self, "calibration")
        check_int_in_range(self.min_pairs, "calibration.min_pairs", 1, 100_000)
        check_int_in_range(self.window, "calibration.window", 1, 100_000)
        if self.window < self.min_pairs:
            raise ConfigError(
                f"calibration.window must be >= min_pairs ({self.min_pairs}), got {self.window}"
            )
        check_in_range(self.max_pair_dt_s, "calibration.max_pair_dt_s", 0.0, 10.0)
        check_positive(self.min_ratio, "calibration.min_ratio")
        if not check_finite(self.max_ratio, "calibration.max_ratio") > self.min_ratio:
            raise ConfigError(
                f"calibration.max_ratio must be > min_ratio ({self.min_ratio}), "
                f"got {self.max_ratio!r}"
            )
        check_positive(self.gate, "calibration.gate")
        check_in_range(self.quantile, "calibration.quantile", 0.0, 1.0)
        check_int_in_range(self.head_min_pairs, "calibration.head_min_pairs", 1, 100_000)
        if self.head_foreshortening and self.head_min_pairs > self.window:
            raise ConfigError(f"calibration.head_min_pairs must be <= window ({self.window}), "
                              f"got {self.head_min_pairs}")
        check_in_range(self.head_quantile, "calibration.head_quantile", 0.0, 1.0)
        check_positive(self.head_min_ratio, "calibration.head_min_ratio")
        if not check_finite(self.head_max_ratio, "calibration.head_max_ratio") \
                > self.head_min_ratio:
            raise ConfigError(
                f"calibration.head_max_ratio must be > head_min_ratio ({self.head_min_ratio}), "
                f"got {self.head_max_ratio!r}"
            )
        if self.head_frontal_prior is not None:
            prior = check_finite(self.head_frontal_prior, "calibration.head_frontal_prior")
            if not self.head_min_ratio <= prior <= self.head_max_ratio:
                raise ConfigError(
                    f"calibration.head_frontal_prior must be within [head_min_ratio, "
                    f"head_max_ratio] ([{self.head_min_ratio}, {self.head_max_ratio}]), "
                    f"got {self.head_frontal_prior!r}"
                )
        check_in_range(self.foreshortening_margin, "calibration.foreshortening_margin",
                       0.0, 10.0)
        check_in_range(self.head_min_shoulder_fraction,
                       "calibration.head_min_shoulder_fraction", 0.0, 1.0)
        check_int_in_range(self.foreshortening_pairs, "calibration.foreshortening_pairs",
                           1, 1000)
        check_in_range(self.foreshortening_hold_s, "calibration.foreshortening_hold_s",
                       0.0, 10.0)
        if self.head_foreshortening and not self.online:
            raise ConfigError("calibration.head_foreshortening needs calibration.online = true, "
                              "got online = false")
# --- /plus-filter ---
