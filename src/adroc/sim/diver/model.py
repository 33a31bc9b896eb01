"""A simulated diver: a 3-D body of keypoints, a posture and a scripted motion.

Frames
------
* World: NED [m].  The diver hovers upright (assumption: the paper's divers
  face the robot in a pool, §V).  Its body frame is FRD with the origin at the
  midpoint of the shoulders: x along the chest normal, y to the diver's own
  right, z down towards the feet.  ``heading_rad`` is the yaw of the chest
  normal in NED (0 = facing north, positive turning towards east).
* ``position_ned`` is the shoulder midpoint, the point a pose estimator's
  target point measures.

The body (keypoints and silhouette of each posture, scaled with stature) is
:mod:`adroc.sim.diver.body`.  Motion is a script of timed segments
(:class:`Hover`, :class:`TurnTo`, :class:`SwimTo`) plus a slow, bounded
Ornstein-Uhlenbeck drift in position and heading (:class:`DriftParams`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence

import numpy as np
from numpy.typing import NDArray

from adroc._validate import check_finite, check_non_negative, check_positive
from adroc.errors import ConfigError, InputError
from adroc.sim.diver.body import KEYPOINT_NAMES, _body
from adroc.sim.diver.motion import (
    D_BLOCK,
    D_DRIFT,
    D_EVAL_T,
    D_FIN_AMP,
    D_FIN_HZ,
    D_LEFT,
    D_OUK,
    D_POS,
    D_POSTURE,
    D_PSI,
    D_STEP,
    D_T,
    N_DIVER_STATE,
    NORMAL_BLOCK,
    POSTURES,
    DriftParams,
    Hover,
    Leg,
    Posture,
    Segment,
    SwimTo,
    TurnTo,
    drift_normals_short,
    drift_step,
    evaluate_motion_compiled,
    leg_swing,
    plan_legs,
    wrap_angle,
)

__all__ = [
    "POSTURES", "Diver", "DriftParams", "Hover", "Posture", "Segment", "SwimTo", "TurnTo",
]

FloatArray = NDArray[np.float64]

_evaluate_motion = evaluate_motion_compiled

LEG_CHUNK = 32
"""Segments of a lazily given script planned at a time."""


def _leg_rows(legs: Sequence[Leg]) -> FloatArray:
    """Legs as kernel rows: (t0, t1, p0 (3), p1 (3), psi0, psi1, posture index)."""
    return np.array(
        [(leg.t0, leg.t1, *leg.p0, *leg.p1, leg.psi0, leg.psi1,
          float(POSTURES.index(leg.posture))) for leg in legs]
    ).reshape(len(legs), 11)


def _placement(ds: FloatArray) -> FloatArray:
    """(10, 3) map from template rows [local | A | B | 1] to NED, at the evaluated ``ds``."""
    # NED = R(psi) (local + (cos(phi) - 1) A + sin(phi) B) + position (see _leg_basis).
    psi = float(ds[D_PSI])
    c, s = math.cos(psi), math.sin(psi)
    cm, sn = leg_swing(ds)
    n, e, d = float(ds[D_POS]), float(ds[D_POS + 1]), float(ds[D_POS + 2])
    return np.array(
        [
            c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0,
            cm * c, cm * s, 0.0, -cm * s, cm * c, 0.0, 0.0, 0.0, cm,
            sn * c, sn * s, 0.0, -sn * s, sn * c, 0.0, 0.0, 0.0, sn,
            n, e, d,
        ]
    ).reshape(10, 3)


class Diver:
    """A diver with a body, a posture, scuba gear or not, and a scripted, drifting motion.

    Call :meth:`reset` with a numpy Generator, then :meth:`update` with
    non-decreasing times; read the body with :meth:`keypoints_ned` and
    :meth:`silhouette_ned`.  State is evaluated lazily, so :meth:`update` is cheap.
    """

    def __init__(
        self,
        position_ned: Sequence[float] = (0.0, 0.0, 2.0),
        heading_rad: float = 0.0,
        *,
        height_m: float = 1.75,
        shoulder_width_m: float = 0.40,
        posture: Posture = "arms_side",
        scuba: bool = False,
        drift: DriftParams | None = DriftParams(),  # noqa: B008 - frozen, immutable
        script: Sequence[Segment] | Iterator[Segment] = (),
        finning_frequency_hz: float = 0.8,
        finning_amplitude_rad: float = math.radians(20.0),
    ) -> None:
        if len(position_ned) != 3:
            raise ConfigError(f"diver.position_ned needs 3 values, got {position_ned!r}")
        n, e, d = (check_finite(v, f"diver.position_ned {position_ned!r}") for v in position_ned)
        self._p0 = (n, e, d)
        self._psi0 = check_finite(heading_rad, "diver.heading_rad")
        self.height_m = check_positive(height_m, "diver.height_m")
        self.shoulder_width_m = check_positive(shoulder_width_m, "diver.shoulder_width_m")
        if not 0.1 * height_m < shoulder_width_m < 0.5 * height_m:
            raise ConfigError(
                f"diver.shoulder_width_m implausible for height, got {shoulder_width_m!r}"
            )
        if posture not in POSTURES:
            raise ConfigError(f"diver.posture must be one of {POSTURES}, got {posture!r}")
        self.scuba = bool(scuba)
        self.drift = drift
        self._fin_hz = check_non_negative(finning_frequency_hz, "diver.finning_frequency_hz")
        self._fin_amp = check_non_negative(finning_amplitude_rad, "diver.finning_amplitude_rad")
        if isinstance(script, Iterator):  # planned as time goes on (see ensure_legs)
            self._pending: Iterator[Segment] | None = script
            self._legs = plan_legs((), self._p0, self._psi0, posture)
        else:
            self._pending = None
            self._legs = plan_legs(tuple(script), self._p0, self._psi0, posture)
        body = _body(height_m, shoulder_width_m, self.scuba)
        self._templates, _, radius, names = body
        self.kernel_columns: FloatArray = body[1]
        """(3, 10, S) template bases by posture index, for the perception kernel (read-only)."""
        self.bounding_radius_m = radius
        """No silhouette point is ever farther than this from ``position_ned`` [m]."""
        self.silhouette_names: tuple[str, ...] = names
        """Names of the rows of :meth:`silhouette_ned` (keypoints first)."""
        self._rng: np.random.Generator | None = None
        self._legs_array = _leg_rows(self._legs)
        self._planned_until()
        self.ensure_legs(0.0)
        self._init_state()

    def _init_state(self) -> None:
        ds = np.zeros(N_DIVER_STATE)
        ds[D_EVAL_T] = math.nan
        ds[D_POS : D_POS + 3] = self._p0
        ds[D_PSI] = self._psi0
        ds[D_POSTURE] = self._legs_array[0, 10]
        ds[D_BLOCK], ds[D_LEFT] = -1.0, 0.0
        ds[D_FIN_HZ], ds[D_FIN_AMP] = self._fin_hz, self._fin_amp
        d = self.drift
        if d is not None:
            a = math.exp(-d.step_s / d.time_constant_s)
            b = math.sqrt(1.0 - a * a)
            sigmas = (*d.position_sigma_m, d.heading_sigma_rad)
            ds[D_OUK : D_OUK + 13] = (a, *(k for s in sigmas for k in (b * s, -3.0 * s, 3.0 * s)))
            ds[D_DRIFT], ds[D_STEP] = 1.0, d.step_s
        self.kernel_state = ds
        """The motion's state vector (offsets in :mod:`adroc.sim.diver.motion`)."""
        self.normals = np.empty((0, NORMAL_BLOCK))
        """The drift's standard normals, in rows drawn as needed (see :meth:`ensure_normals`)."""
        self._sil_t = math.nan
        self._sil = np.empty((0, 3))
        if self.drift is not None and self._rng is not None:
            self.ensure_normals(0.0)
            drift_step(ds, self.normals)

    def reset(self, rng: np.random.Generator) -> None:
        """Return to the start of the script at t = 0; ``rng`` drives the drift."""
        # An own stream, so the drift does not depend on who else draws from ``rng``.
        self._rng = np.random.default_rng(int(rng.integers(0, 2**63 - 1)))
        self._init_state()

    def update(self, t_s: float) -> None:
        """Advance the motion to time ``t_s`` [s] (non-decreasing)."""
        ds = self.kernel_state
        if not math.isfinite(t_s):
            raise InputError(f"diver time must be finite, got t_s={t_s!r}")
        if not t_s >= ds[D_T]:
            raise InputError(f"diver time must not go backwards: t_s={t_s!r} < {ds[D_T]!r}")
        ds[D_T] = t_s

    @property
    def time_s(self) -> float:
        """Time the diver was last updated to [s]."""
        return float(self.kernel_state[D_T])

    @property
    def legs_array(self) -> FloatArray:
        """The planned legs as kernel rows (see :mod:`adroc.sim.diver.motion`).

        With a lazily given script they reach past the time of the last
        :meth:`ensure_legs`; the last row holds the end state for ever.
        """
        return self._legs_array

    def ensure_legs(self, t_s: float) -> bool:
        """Plan the script (when it is an iterator) until past ``t_s`` [s]; True if it grew.

        Segments are taken :data:`LEG_CHUNK` at a time, so the legs cost memory
        for the time simulated, not for a whole time limit.
        """
        grew = False
        while self._pending is not None and self.legs_planned_until_s <= t_s:
            chunk = tuple(itertools.islice(self._pending, LEG_CHUNK))
            if len(chunk) < LEG_CHUNK:
                self._pending = None  # the script has ended: its last leg is final
            end = self._legs[-1]  # where the script so far leaves the diver
            more = plan_legs(chunk, end.p0, end.psi0, end.posture, t0=end.t0)
            self._legs[-1:] = more
            self._legs_array = np.concatenate([self._legs_array[:-1], _leg_rows(more)])
            grew = True
            self._planned_until()
        return grew

    def _planned_until(self) -> None:
        self.legs_planned_until_s = math.inf if self._pending is None else self._legs[-1].t0
        """The legs are planned up to this time [s] (inf: the whole script)."""

    def ensure_normals(self, t_s: float) -> None:
        """Draw enough drift normals to evaluate the motion up to ``t_s`` [s]."""
        if self.drift is None:
            return
        if self._rng is None:
            raise InputError("a drifting diver needs reset(rng) before it moves")
        ds = self.kernel_state
        while drift_normals_short(ds, len(self.normals), t_s):
            # Rows before the current one are spent: drop them, so a long run keeps a
            # bounded buffer (the kernel indexes rows from ds[D_BLOCK], shifted with them).
            spent = max(0, int(ds[D_BLOCK]))
            more = [self._rng.standard_normal(NORMAL_BLOCK) for _ in range(4)]
            self.normals = np.concatenate([self.normals[spent:], np.array(more)])
            ds[D_BLOCK] -= spent

    def _evaluate(self) -> None:
        ds = self.kernel_state
        if ds[D_T] == ds[D_EVAL_T]:
            return
        self.ensure_normals(float(ds[D_T]))
        self.ensure_legs(float(ds[D_T]))
        _evaluate_motion(ds, self._legs_array, self.normals)

    @property
    def _pos(self) -> tuple[float, float, float]:
        ds = self.kernel_state
        return float(ds[D_POS]), float(ds[D_POS + 1]), float(ds[D_POS + 2])

    @property
    def _psi(self) -> float:
        return float(self.kernel_state[D_PSI])

    @property
    def _posture(self) -> Posture:
        return POSTURES[int(self.kernel_state[D_POSTURE])]

    @property
    def _t(self) -> float:
        return float(self.kernel_state[D_T])

    @property
    def position_ned(self) -> FloatArray:
        """Shoulder midpoint in NED [m]."""
        self._evaluate()
        return np.array(self._pos)

    @property
    def heading_rad(self) -> float:
        """NED yaw of the chest normal, wrapped to (-pi, pi] [rad]."""
        self._evaluate()
        return wrap_angle(self._psi)

    @property
    def posture(self) -> Posture:
        """The current posture."""
        self._evaluate()
        return self._posture

    def _matrix(self) -> FloatArray:
        """(10, 3) map from template rows [local | A | B | 1] to NED."""
        self._evaluate()
        return _placement(self.kernel_state)

    def keypoints_at(self, ds: FloatArray) -> FloatArray:
        """Keypoints (K, 3) in NED [m] of an evaluated state vector ``ds``.

        ``ds`` is a recorded copy of :attr:`kernel_state`; the keypoints are computed
        as :meth:`keypoints_ned` computes them from the diver's present state.
        """
        posture = POSTURES[int(ds[D_POSTURE])]
        kp: FloatArray = np.dot(self._templates[posture], _placement(ds))[: len(KEYPOINT_NAMES)]
        return kp

    def silhouette_ned(self) -> FloatArray:
        """Outline points (S, 3) in NED [m]: keypoints first, then limb, head and gear points.

        The projected extent of these points is the detector's box.  The array
        is read-only and shared until the next :meth:`update`.
        """
        self._evaluate()
        if self._sil_t != self._t:
            self._sil = np.dot(self._templates[self._posture], self._matrix())
            self._sil.setflags(write=False)
            self._sil_t = self._t
        return self._sil

    def state(self) -> tuple[float, float, float, float]:
        """(north, east, down, heading) of the shoulder midpoint [m, m, m, rad] as floats.

        The heading here is not wrapped (it is continuous through a script).
        """
        self._evaluate()
        n, e, d = self._pos
        return n, e, d, self._psi

    @property
    def script_duration_s(self) -> float:
        """Time at which the script ends and the diver hovers for good [s]."""
        self.ensure_legs(math.inf)
        return self._legs[-1].t0

    def keypoints_ned(self) -> FloatArray:
        """Body keypoints (K, 3) in NED [m], rows in :data:`KEYPOINT_NAMES` order (read-only)."""
        kp: FloatArray = self.silhouette_ned()[: len(KEYPOINT_NAMES)]
        return kp
