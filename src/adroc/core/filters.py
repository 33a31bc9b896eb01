"""Filters between the raw DRP and its consumers (the paper's planned Bayesian filter).

A filter is called on every DRP tick with the raw DRP (None when the estimator has
nothing fresh), the tick's time and the command the vehicle was last given, and
returns the DRP the state machine and the controller see (or None).

* :class:`PassThrough` is the paper's behaviour: the raw DRP, unchanged.
* :class:`KalmanDRPFilter` (``filter.kind = "kalman"``): on each of three axes -- the
  target's x and y as fractions of the image, and the PD -- a constant-velocity Kalman
  filter (position and rate), with the last command as control input.  The axes are
  independent in the model (each measurement observes one axis, the process noise is
  per axis), so three 2-state filters are exactly the block-diagonal 6-state filter.
  It fuses the box PD and the pose PD, each with its own noise, gates each measurement
  with a chi-square test, predicts through dropouts for at most ``max_predict_s`` and
  reports its standard deviations on every DRP it emits.  With ``pose_foreshortening =
  "nearer"`` it does not fuse a pose PD that the same DRP's calibrated box PD exceeds by
  ``foreshortening_margin`` (a turned diver's foreshortened shoulders read too far).
  After ``max_rejections`` rejections of one kind in a row it restarts from the DRP that
  ended the run; with ``restart_far_margin`` set, not from a PD that reads much farther
  than the median of its source's last three; with ``max_near_rejections`` set, also after
  that many PDs of one kind in a row gated as *nearer* than its estimate.
"""

from __future__ import annotations

import math
from collections import deque
from statistics import NormalDist, median
from typing import Protocol

from adroc.config import FilterConfig
from adroc.types import DRP, Command, DRPSource, DRPUncertainty, RejectionCounter

_BOX_PD, _POSE_PD = f"{DRPSource.BOX.value}_pd", f"{DRPSource.POSE.value}_pd"
"""The kinds under which the box's and the pose's PD measurements are gated and counted."""
_RESTART_PDS = 3
"""``restart_far_margin`` compares a restart's PD with the median of this many last PDs of
its source: one outlier among three does not move the median."""


def _pd_kind(source: DRPSource) -> str:
    """The gate kind of a PD from ``source``: the pose's, else the box's (as its noise is)."""
    return _POSE_PD if source is DRPSource.POSE else _BOX_PD


class DRPFilter(Protocol):
    """Turns raw DRPs into filtered ones."""

    rejections: RejectionCounter
    """What the filter refused or restarted on, by reason (empty when it refuses nothing)."""

    def update(self, drp: DRP | None, t: float, command: Command,
               concluded: bool = False) -> DRP | None:
        """Take the raw DRP at DRP tick ``t`` [s] (None: nothing fresh), return the filtered one.

        ``command`` is the command the vehicle was last given (the control input);
        ``concluded``: the state machine has reached CONCLUDE.
        """
        ...

    def reset(self) -> None:
        """Forget the filter's state."""
        ...


class PassThrough:
    """No filtering: the paper's ADROC."""

    def __init__(self) -> None:
        self.rejections = RejectionCounter()
        """Always empty: the paper's ADROC refuses no DRP here."""

    def update(self, drp: DRP | None, t: float, command: Command,
               concluded: bool = False) -> DRP | None:
        """Return ``drp`` unchanged."""
        return drp

    def reset(self) -> None:
        """Nothing to forget."""


def chi2_quantile(probability: float, dof: int) -> float:
    """The chi-square quantile for 1 or 2 degrees of freedom (closed forms)."""
    if dof == 1:
        z = NormalDist().inv_cdf(0.5 + 0.5 * probability)
        return z * z
    if dof == 2:
        return -2.0 * math.log(1.0 - probability)
    raise ValueError(f"dof must be 1 or 2, got {dof!r}")


class Axis:
    """One constant-velocity Kalman filter: position ``p``, rate ``v``, covariance ``P``.

    The model over a step ``dt`` with control rate ``b`` (the command's effect on ``p``
    per second): ``p += (v + b) * dt``, ``v`` unchanged, plus white-acceleration noise
    of density ``q``: ``Q = q * [[dt^3/3, dt^2/2], [dt^2/2, dt]]``.
    """

    __slots__ = ("p", "v", "p00", "p01", "p11")

    def __init__(self, p: float, variance: float, rate_variance: float) -> None:
        self.p = p
        self.v = 0.0
        self.p00 = variance
        self.p01 = 0.0
        self.p11 = rate_variance

    def predict(self, dt: float, q: float, b: float = 0.0) -> None:
        """Advance ``dt`` [s] (>= 0) with noise density ``q`` and control rate ``b``."""
        if dt <= 0.0:
            return
        p00, p01, p11 = self.p00, self.p01, self.p11
        self.p += (self.v + b) * dt
        dt2 = dt * dt
        self.p00 = p00 + 2.0 * dt * p01 + dt2 * p11 + q * dt2 * dt / 3.0
        self.p01 = p01 + dt * p11 + q * dt2 / 2.0
        self.p11 = p11 + q * dt

    def innovation(self, z: float, r: float) -> tuple[float, float]:
        """The innovation ``z - p`` and its variance for a measurement of variance ``r``."""
        return z - self.p, self.p00 + r

    def correct(self, y: float, s: float) -> None:
        """Apply an innovation ``y`` of variance ``s`` (from :meth:`innovation`)."""
        k0, k1 = self.p00 / s, self.p01 / s
        self.p += k0 * y
        self.v += k1 * y
        p00, p01 = self.p00, self.p01
        self.p00 = p00 - k0 * p00
        self.p01 = p01 - k0 * p01
        self.p11 = self.p11 - k1 * p01

    @property
    def std(self) -> float:
        """Standard deviation of ``p``."""
        p00 = self.p00
        return math.sqrt(0.0 if 0.0 > p00 else p00)  # max(p00, 0.0), without the call


class KalmanDRPFilter:
    """The DRP Kalman filter of ``filter.kind = "kalman"`` (see the module docstring).

    Parameters
    ----------
    config
        The ``filter`` section of the configuration.
    """

    def __init__(self, config: FilterConfig) -> None:
        self.config = config
        self._gate1 = chi2_quantile(config.gate_probability, 1)
        self._gate2 = chi2_quantile(config.gate_probability, 2)
        self._nearer = config.pose_foreshortening == "nearer"
        self._foreshortened_above = 1.0 + config.foreshortening_margin
        # The config is frozen: its variances are squared once, not on every tick.
        self._target_variance = config.target_noise**2
        self._target_accel_density = config.target_accel_noise**2
        self._pd_accel_density = config.pd_accel_noise**2
        self._max_pd_rate = config.max_pd_rate_per_s
        self._restart_far = config.restart_far_margin
        self._recent_pds: dict[str, deque[float]] = {
            _BOX_PD: deque(maxlen=_RESTART_PDS), _POSE_PD: deque(maxlen=_RESTART_PDS)}
        """The last PDs of each kind, fused or gated (kept when ``restart_far_margin`` is set)."""
        self.rejections = RejectionCounter()
        """Measurements gated as outliers, by kind, and restarts after a run of them."""
        self.x: Axis | None = None
        self.y: Axis | None = None
        self.pd: Axis | None = None
        self._t = -math.inf
        self._last_obs_s = -math.inf
        self._box_s = -math.inf
        self._pose_s = -math.inf
        self._runs = dict.fromkeys(("target", _BOX_PD, _POSE_PD), 0)  # rejections in a row
        self._max_near = config.max_near_rejections
        self._near_runs = dict.fromkeys((_BOX_PD, _POSE_PD), 0)  # ... of PDs nearer than it
        self._near_due = False  # a near run has reached max_near_rejections: restart
        self._near_needs_near_drp = config.near_restart_needs_near_drp
        self._pd_source = DRPSource.BOX
        self._last: DRP | None = None

    def reset(self) -> None:
        """Forget the state (counters are kept)."""
        self.x = self.y = self.pd = None
        self._t = self._last_obs_s = self._box_s = self._pose_s = -math.inf
        self._runs = dict.fromkeys(self._runs, 0)
        self._near_runs = dict.fromkeys(self._near_runs, 0)
        self._near_due = False
        self._forget_recent_pds()
        self._last = None

    def _forget_recent_pds(self) -> None:
        for pds in self._recent_pds.values():
            pds.clear()

    def _pd_noise(self, source: DRPSource) -> float:
        """The noise of a PD from ``source``: the pose's, else the box's (as ``_pd_kind``)."""
        c = self.config
        return c.pose_pd_noise if source is DRPSource.POSE else c.box_pd_noise

    # -- the steps ---------------------------------------------------------------------
    def _start(self, drp: DRP) -> None:
        c = self.config
        rv = c.initial_rate_std**2
        self.x = Axis(drp.target_x_px / drp.image_width_px, c.target_noise**2, rv)
        self.y = Axis(drp.target_y_px / drp.image_height_px, c.target_noise**2, rv)
        r = self._pd_noise(drp.pd_source)
        self.pd = Axis(drp.pseudo_distance, r * r, rv)
        self._pd_source = drp.pd_source
        self._runs = dict.fromkeys(self._runs, 0)
        self._near_runs = dict.fromkeys(self._near_runs, 0)
        self._near_due = False
        self._forget_recent_pds()
        comps = drp.components
        self._box_s = -math.inf if comps is None or comps.box_observed_at_s is None \
            else comps.box_observed_at_s
        self._pose_s = -math.inf if comps is None or comps.pose_observed_at_s is None \
            else comps.pose_observed_at_s

    def _predict(self, t: float, command: Command) -> None:
        assert self.x is not None and self.y is not None and self.pd is not None
        dt = t - self._t
        if dt <= 0.0:
            return
        c = self.config
        qt, qp = self._target_accel_density, self._pd_accel_density
        self.x.predict(dt, qt, -c.yaw_per_command * command.yaw)
        self.y.predict(dt, qt, c.pitch_per_command * command.pitch)
        pd = self.pd.p
        self.pd.predict(dt, qp, c.surge_per_command * command.surge * pd * pd)
        if self._max_pd_rate is not None:  # (tested here: a call that returns at once costs)
            self._bound_pd_rate()
        self._t = t

    def _bound_pd_rate(self) -> None:
        """Hold the PD's rate within ``max_pd_rate_per_s`` x PD^2 (call only when it is set)."""
        bound = self._max_pd_rate
        assert self.pd is not None and bound is not None
        pd = self.pd.p
        limit = bound * pd * pd
        v = self.pd.v
        self.pd.v = -limit if v < -limit else (limit if v > limit else v)

    def _gated_out(self, kind: str) -> None:
        """Count a measurement of ``kind`` outside its gate (an outlier), one more in a row.

        A measurement within its gate (squared Mahalanobis distance at most the gate) ends
        the run instead: ``self._runs[kind] = 0``, written at each test (a call a measurement).
        """
        self.rejections.add(f"{kind}_gated")
        self._runs[kind] += 1

    def _measure(self, drp: DRP) -> None:
        """Fuse the new parts of ``drp``: the target point, then each new PD."""
        assert self.x is not None and self.y is not None and self.pd is not None
        c = self.config
        x, y, rt = self.x, self.y, self._target_variance
        # x.innovation(...) and y.innovation(...), written out (each method is a call)
        yx, sx = drp.target_x_px / drp.image_width_px - x.p, x.p00 + rt
        yy, sy = drp.target_y_px / drp.image_height_px - y.p, y.p00 + rt
        if yx * yx / sx + yy * yy / sy <= self._gate2:
            self._runs["target"] = 0
            x.correct(yx, sx)
            y.correct(yy, sy)
        else:
            self._gated_out("target")
        comps = drp.components
        if comps is None:  # a raw DRP without components: its PD, from its source
            self._fuse_pd(drp.pseudo_distance, self._pd_noise(drp.pd_source), drp.pd_source,
                          _pd_kind(drp.pd_source))
            return
        if comps.box_pd is not None and comps.box_observed_at_s is not None \
                and comps.box_observed_at_s > self._box_s:
            self._box_s = comps.box_observed_at_s
            self._fuse_pd(comps.box_pd, c.box_pd_noise, DRPSource.BOX, _BOX_PD)
        if comps.pose_pd is not None and comps.pose_observed_at_s is not None \
                and comps.pose_observed_at_s > self._pose_s:
            self._pose_s = comps.pose_observed_at_s
            if self._nearer and comps.box_calibrated and comps.box_pd is not None \
                    and comps.box_pd > comps.pose_pd * self._foreshortened_above:
                self.rejections.add("pose_pd_foreshortened")  # a turned diver's shoulders
                return
            self._fuse_pd(comps.pose_pd, c.pose_pd_noise, DRPSource.POSE, _POSE_PD)

    def _fuse_pd(self, z: float, noise: float, source: DRPSource, kind: str) -> None:
        """Fuse the PD ``z`` from ``source`` (gated and counted as ``kind``)."""
        pd = self.pd
        assert pd is not None
        if self._restart_far is not None:
            self._recent_pds[kind].append(z)
        y, s = z - pd.p, pd.p00 + noise * noise  # pd.innovation(z, noise * noise), written out
        if not y * y / s <= self._gate1:
            self._gated_out(kind)
            if self._max_near is not None:
                if y > 0.0:  # the PD says nearer than the estimate
                    n = self._near_runs[kind] + 1
                    self._near_runs[kind] = n
                    if n >= self._max_near:
                        self._near_due = True
                else:
                    self._near_runs[kind] = 0
            return
        self._runs[kind] = 0
        if self._max_near is not None:
            self._near_runs[kind] = 0
        pd.correct(y, s)
        if self._max_pd_rate is not None:
            self._bound_pd_rate()
        self._pd_source = source

    def update(self, drp: DRP | None, t: float, command: Command,
               concluded: bool = False) -> DRP | None:
        """Predict to ``t`` with ``command``, fuse ``drp`` if it is new; the filtered DRP.

        ``concluded`` (the state machine has reached CONCLUDE) switches the restart after a
        run of near PDs (``max_near_rejections``) off: holding station, a restart at a near
        PD only backs the vehicle off the ideal distance.

        The first DRP, and one observed more than ``restart_after_s`` after the last,
        (re)starts the filter.  The PD it emits is always positive: an estimate that
        runs to PD <= 0 (a rate learnt from a few noisy PDs, predicted on) restarts from
        a new DRP, or without one the filter forgets its state and emits nothing; both
        are counted as ``pd_not_positive``.  A raw DRP made from the same observations as the last
        one adds nothing: the filter then emits its prediction (``predicted = True``),
        as it does when there is no raw DRP at all, until ``max_predict_s`` after the
        last observation; after that it emits nothing (None).
        """
        if self.x is None or (
            drp is not None and drp.observed_at_s - self._last_obs_s > self.config.restart_after_s
        ):
            if drp is None:
                return None
            self._start(drp)
            self._t = t
            self._last_obs_s = drp.observed_at_s
            self._last = drp
            return self._emit(drp, t, predicted=False)
        self._predict(t, command)
        pd = self.pd
        assert pd is not None
        new = drp is not None and drp.observed_at_s > self._last_obs_s
        if new:
            assert drp is not None
            self._measure(drp)
            if concluded:
                self._near_due = False
            elif self._near_due and self._near_needs_near_drp and not self._near_drp(drp):
                self._near_due = False  # the DRP restarted from would agree with the estimate
                self._near_runs = dict.fromkeys(self._near_runs, 0)
            if not pd.p > 0.0:  # no distance has a PD <= 0: the estimate ran away
                self.rejections.add("pd_not_positive")
                self._restart(drp)
            elif self._near_due or max(self._runs.values()) >= self.config.max_rejections:
                self._restart(drp)
            self._last_obs_s = drp.observed_at_s
            self._last = drp
            return self._emit(drp, t, predicted=False)
        if not pd.p > 0.0:  # a prediction ran past every distance: emit nothing, start afresh
            self.rejections.add("pd_not_positive")
            self.reset()
            return None
        if t - self._last_obs_s > self.config.max_predict_s or self._last is None:
            return None
        return self._emit(self._last, t, predicted=True)

    def _near_drp(self, drp: DRP) -> bool:
        """Whether ``drp``'s own PD is nearer than the estimate by more than the gate."""
        pd = self.pd
        assert pd is not None
        noise = self._pd_noise(drp.pd_source)
        y, s = pd.innovation(drp.pseudo_distance, noise * noise)
        return y > 0.0 and y * y / s > self._gate1

    def _restart(self, drp: DRP) -> None:
        """Restart from ``drp`` after a run of rejections (guarded by ``restart_far_margin``)."""
        self.rejections.add("filter_restarted")
        far, recent = self._restart_far, self._recent_pds[_pd_kind(drp.pd_source)]
        guard = median(recent) if far is not None and recent else None
        self._start(drp)  # forgets the recent PDs
        if far is not None and guard is not None and drp.pseudo_distance < (1.0 - far) * guard:
            assert self.pd is not None
            self.rejections.add("restart_pd_far")  # restarted from the median instead
            self.pd.p = guard

    def _emit(self, basis: DRP, t: float, predicted: bool) -> DRP:
        assert self.x is not None and self.y is not None and self.pd is not None
        w, h = basis.image_width_px, basis.image_height_px
        # self.x.std * w, self.y.std * h and self.pd.std, written out (each property is a call)
        x00, y00, pd00 = self.x.p00, self.y.p00, self.pd.p00
        unc = DRPUncertainty(math.sqrt(0.0 if 0.0 > x00 else x00) * w,
                             math.sqrt(0.0 if 0.0 > y00 else y00) * h,
                             math.sqrt(0.0 if 0.0 > pd00 else pd00))
        return DRP(
            t, basis.observed_at_s, self.x.p * w, self.y.p * h, self.pd.p,
            basis.target_source, self._pd_source, w, h, basis.track_id,
            basis.components, predicted, unc,
        )

    @property
    def uncertainty(self) -> DRPUncertainty | None:
        """The standard deviations of the last emitted DRP (None before the first)."""
        if self.x is None or self.y is None or self.pd is None or self._last is None:
            return None
        w, h = self._last.image_width_px, self._last.image_height_px
        return DRPUncertainty(self.x.std * w, self.y.std * h, self.pd.std)


def make_drp_filter(config: FilterConfig) -> DRPFilter:
    """Build the filter ``config.kind`` names."""
    if config.kind == "kalman":
        return KalmanDRPFilter(config)
    return PassThrough()
