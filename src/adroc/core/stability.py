"""Policies for "the DRP is stable at the ideal position" (paper §III-B).

Both policies judge the errors of eqs. 2-4 (forward = 1 - PD, yaw, pitch) of
the DRPs seen while in APPROACH.

* ``mean_error`` (the authors' released code): the absolute value of the *mean
  of the signed errors* over the last N DRPs under tolerance.  An oscillation
  symmetric about the setpoint averages to ~0 and passes as stable.
* ``window``: *every* error over the last ``window_s`` seconds under
  tolerance, with at least N DRPs in the window; an oscillation does not pass.
* ``filtered`` (needs ``filter.kind = "kalman"``): the *filtered* errors inside the
  band for a whole ``window_s`` of time, with hysteresis (entered inside the
  tolerances, left only outside ``exit_scale`` times them), and the filter's standard
  deviations under ``max_std_*``; with ``require_calibrated_box`` a PD from an
  uncalibrated box restarts the window.

Every policy can also require the PD to be *still* (``max_pd_rate_per_s``, ADROC+): the
released test's mean passes a PD sweeping through 1 as it passes an oscillation, and a
sweep at CONCLUDE is the vehicle still closing, often on a diver whose PD reads low (a
turned diver's foreshortened shoulders), so it comes to rest nearer than ideal.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from typing import Protocol

from adroc.config import StabilityConfig
from adroc.types import DRP, DRPSource


class StabilityPolicy(Protocol):
    """Decides whether the recent DRPs are stable at the ideal position."""

    def add(self, drp: DRP) -> None:
        """Record one DRP."""
        ...

    def clear(self) -> None:
        """Forget the history."""
        ...

    def is_stable(self, t: float) -> bool:
        """Whether the history up to time ``t`` [s] is stable."""
        ...


def _errors(drp: DRP) -> tuple[float, float, float]:
    return (drp.error_yaw, drp.error_pitch, drp.error_forward)


def pd_slope_per_s(times_s: Sequence[float], pds: Sequence[float]) -> float:
    """The least-squares slope of PD over time [1/s]; 0 with fewer than two distinct times."""
    n = len(times_s)
    if n < 2:
        return 0.0
    mean_t, mean_pd = sum(times_s) / n, sum(pds) / n
    var = sum((t - mean_t) ** 2 for t in times_s)
    if var <= 0.0:
        return 0.0
    return sum((t - mean_t) * (p - mean_pd) for t, p in zip(times_s, pds, strict=True)) / var


def turned_diver(drp: DRP, config: StabilityConfig) -> bool:
    """Whether ``require_frontal`` forbids judging ``drp``: a turned diver's corrected PD.

    (:class:`Refusals` lets ``frontal_wait_s`` shorten that.)
    """
    comps = drp.components
    return config.require_frontal and comps is not None and comps.pose_foreshortening > 1.0


def uncalibrated_box(drp: DRP, config: StabilityConfig) -> bool:
    """Whether ``require_calibrated_box`` forbids judging ``drp``: a PD from an uncalibrated box."""
    if not config.require_calibrated_box:
        return False
    comps = drp.components
    if comps is not None and comps.box_calibrated:
        return False  # (tested before the source: DRPSource.BOX is a lookup through the metaclass)
    return drp.pd_source is DRPSource.BOX


class Refusals:
    """Which DRPs a policy may not judge, with ``frontal_wait_s``'s budget per approach.

    With ``require_frontal`` and ``frontal_wait_s`` set, corrected (turned) DRPs are refused
    only until ``frontal_wait_s`` [s] after the first one refused; :meth:`reset` (a state
    change) starts a new budget.
    """

    def __init__(self, config: StabilityConfig) -> None:
        self.config = config
        self._wait_s = config.frontal_wait_s
        self._first_turned_s: float | None = None
        self._frontal = config.require_frontal  # (read once: a test that is off costs no call)

    def refuses(self, drp: DRP) -> bool:
        """Whether ``drp`` may not be judged."""
        c = self.config
        if self._frontal and turned_diver(drp, c):
            if self._wait_s is None:
                return True
            if self._first_turned_s is None:
                self._first_turned_s = drp.timestamp_s
            if drp.timestamp_s - self._first_turned_s < self._wait_s:
                return True
        return uncalibrated_box(drp, c)

    def reset(self) -> None:
        """A new approach: a new ``frontal_wait_s`` budget."""
        self._first_turned_s = None


class MeanErrorPolicy:
    """|mean of signed errors| over the last ``samples`` DRPs under tolerance."""

    def __init__(self, config: StabilityConfig) -> None:
        self.config = config
        # One bounded buffer per axis, so each mean is a plain sum() over floats.
        self._x: deque[float] = deque(maxlen=config.samples)
        self._y: deque[float] = deque(maxlen=config.samples)
        self._pd: deque[float] = deque(maxlen=config.samples)
        self._t: deque[float] = deque(maxlen=config.samples)
        self._min_samples = config.samples if config.min_samples is None else config.min_samples
        self._refuse_box = config.require_calibrated_box or config.require_frontal
        self._refusals = Refusals(config)
        self._max_rate = config.max_pd_rate_per_s

    def add(self, drp: DRP) -> None:
        """Record one DRP's errors (an uncalibrated box's, when refused, clears the history)."""
        if self._refuse_box and self._refusals.refuses(drp):
            self._forget()
            return
        self._x.append(drp.error_yaw)
        self._y.append(drp.error_pitch)
        self._pd.append(drp.error_forward)
        if self._max_rate:
            self._t.append(drp.timestamp_s)

    def clear(self) -> None:
        """Forget the history (and the ``frontal_wait_s`` budget)."""
        self._forget()
        self._refusals.reset()

    def _forget(self) -> None:
        self._x.clear()
        self._y.clear()
        self._pd.clear()
        self._t.clear()

    def is_stable(self, t: float) -> bool:
        """True when the buffer holds ``min_samples`` DRPs and each axis' mean is in tolerance."""
        n = len(self._x)
        c = self.config
        if n < self._min_samples:
            return False
        return (
            abs(sum(self._x) / n) < c.tolerance_x
            and abs(sum(self._y) / n) < c.tolerance_y
            and abs(sum(self._pd) / n) < c.tolerance_pd
            and (not self._max_rate  # error_forward = 1 - PD: the same slope, negated
                 or abs(pd_slope_per_s(self._t, self._pd)) <= self._max_rate)
        )


class WindowPolicy:
    """Every |error| in the last ``window_s`` seconds under tolerance."""

    def __init__(self, config: StabilityConfig) -> None:
        self.config = config
        self._history: deque[tuple[float, tuple[float, float, float]]] = deque()
        self._first_t: float | None = None
        self._refusals = Refusals(config)

    def add(self, drp: DRP) -> None:
        """Record one DRP's errors with its time (an uncalibrated box's, when refused, clears)."""
        if self._refusals.refuses(drp):
            self._forget()
            return
        if self._first_t is None:
            self._first_t = drp.timestamp_s
        self._history.append((drp.timestamp_s, _errors(drp)))

    def clear(self) -> None:
        """Forget the history (and the ``frontal_wait_s`` budget)."""
        self._forget()
        self._refusals.reset()

    def _forget(self) -> None:
        self._history.clear()
        self._first_t = None

    def is_stable(self, t: float) -> bool:
        """True when the window is covered and every error in it is within tolerance."""
        c = self.config
        start = t - c.window_s
        while self._history and self._history[0][0] < start:
            self._history.popleft()
        if self._first_t is None or self._first_t > start:
            return False  # history does not yet cover a whole window
        if len(self._history) < c.samples:
            return False
        if not all(
            abs(ex) < c.tolerance_x and abs(ey) < c.tolerance_y and abs(epd) < c.tolerance_pd
            for _, (ex, ey, epd) in self._history
        ):
            return False
        if not c.max_pd_rate_per_s:
            return True
        times = [t for t, _ in self._history]
        slope = pd_slope_per_s(times, [e[2] for _, e in self._history])
        return abs(slope) <= c.max_pd_rate_per_s


class FilteredPolicy:
    """A whole window of time in the band (with hysteresis), and a confident filter."""

    def __init__(self, config: StabilityConfig) -> None:
        self.config = config
        c = config
        self._enter = (c.tolerance_x, c.tolerance_y, c.tolerance_pd)
        self._exit = tuple(tol * c.exit_scale for tol in self._enter)
        self._since: float | None = None  # when the band was entered (None: outside)
        self._count = 0
        self._confident = False
        self._recent: deque[tuple[float, float]] = deque(maxlen=c.samples)  # (t, PD) in band
        self._refusals = Refusals(config)

    def add(self, drp: DRP) -> None:
        """Judge one filtered DRP: it enters, keeps or leaves the band."""
        c = self.config
        ex, ey, epd = abs(drp.error_yaw), abs(drp.error_pitch), abs(drp.error_forward)
        u = drp.uncertainty
        self._confident = (
            u is not None
            and u.target_x_std_px < c.max_std_x * drp.image_width_px
            and u.target_y_std_px < c.max_std_y * drp.image_height_px
            and u.pd_std < c.max_std_pd
        )
        band = self._exit if self._since is not None else self._enter
        if self._refusals.refuses(drp) or not (ex < band[0] and ey < band[1] and epd < band[2]):
            self._since, self._count = None, 0
            self._recent.clear()
            return
        if self._since is None:
            self._since = drp.timestamp_s
        self._count += 1
        if c.max_pd_rate_per_s:
            self._recent.append((drp.timestamp_s, drp.pseudo_distance))

    def clear(self) -> None:
        """Forget the history: outside the band (and a new ``frontal_wait_s`` budget)."""
        self._since, self._count, self._confident = None, 0, False
        self._recent.clear()
        self._refusals.reset()

    def is_stable(self, t: float) -> bool:
        """In the band for ``window_s`` with ``samples`` DRPs, and the filter confident."""
        c = self.config
        return (
            self._since is not None
            and t - self._since >= c.window_s
            and self._count >= c.samples
            and self._confident
            and (not c.max_pd_rate_per_s or abs(pd_slope_per_s(
                [t for t, _ in self._recent], [p for _, p in self._recent]))
                <= c.max_pd_rate_per_s)
        )


STABILITY_POLICIES: dict[str, Callable[[StabilityConfig], StabilityPolicy]] = {
    "mean_error": MeanErrorPolicy,
    "window": WindowPolicy,
    "filtered": FilteredPolicy,
}


def make_stability_policy(config: StabilityConfig) -> StabilityPolicy:
    """Build the policy ``config.policy`` names."""
    return STABILITY_POLICIES[config.policy](config)
