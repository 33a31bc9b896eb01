"""The Kalman DRP filter (issue 15, item 1) against a reference Kalman filter and on dropouts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import H, W, frame, shoulders
from hypothesis import given, settings
from hypothesis import strategies as st

from adroc import Adroc
from adroc.config import FilterConfig
from adroc.core.filters import Axis, KalmanDRPFilter, PassThrough, chi2_quantile
from adroc.errors import ConfigError
from adroc.types import DRP, Command, DRPSource, PDComponents

DT = 0.05
CFG = FilterConfig(
    kind="kalman", target_noise=0.02, pose_pd_noise=0.05, box_pd_noise=0.08,
    target_accel_noise=0.4, pd_accel_noise=0.2, initial_rate_std=0.3,
    gate_probability=1.0 - 1e-12, max_predict_s=0.5,
)


def raw(t: float, x: float, y: float, pd: float, source: DRPSource = DRPSource.POSE) -> DRP:
    """A raw DRP observed at ``t``: target (x, y) as fractions of the image, its PD."""
    return DRP(t, t, x * W, y * H, pd, source, source, W, H)


def q_matrix(q: float, dt: float) -> np.ndarray:
    return q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])


class ReferenceKF:
    """A textbook 6-state Kalman filter in numpy: (x, vx, y, vy, pd, vpd), measured x, y, pd."""

    def __init__(self, cfg: FilterConfig, z0: np.ndarray) -> None:
        rt, rp, rv = cfg.target_noise**2, cfg.pose_pd_noise**2, cfg.initial_rate_std**2
        self.s = np.array([z0[0], 0.0, z0[1], 0.0, z0[2], 0.0])
        self.P = np.diag([rt, rv, rt, rv, rp, rv])
        self.R = np.diag([rt, rt, rp])
        self.H = np.zeros((3, 6))
        self.H[0, 0] = self.H[1, 2] = self.H[2, 4] = 1.0
        self.qt, self.qp = cfg.target_accel_noise**2, cfg.pd_accel_noise**2

    def step(self, dt: float, z: np.ndarray) -> None:
        f1 = np.array([[1.0, dt], [0.0, 1.0]])
        F = np.kron(np.eye(3), f1)
        Q = np.zeros((6, 6))
        Q[0:2, 0:2] = Q[2:4, 2:4] = q_matrix(self.qt, dt)
        Q[4:6, 4:6] = q_matrix(self.qp, dt)
        self.s = F @ self.s
        self.P = F @ self.P @ F.T + Q
        S = self.H @ self.P @ self.H.T + self.R
        K = self.P @ self.H.T @ np.linalg.inv(S)
        self.s = self.s + K @ (z - self.H @ self.s)
        self.P = (np.eye(6) - K @ self.H) @ self.P


def simulate_cv(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Truth (n, 3) of a white-acceleration constant-velocity target and its noisy measurements."""
    truth = np.zeros((n, 3))
    state = np.array([[0.5, 0.1], [0.5, -0.05], [0.6, 0.05]])  # (position, rate) per axis
    chol_t = np.linalg.cholesky(q_matrix(CFG.target_accel_noise**2, DT))
    chol_p = np.linalg.cholesky(q_matrix(CFG.pd_accel_noise**2, DT))
    f1 = np.array([[1.0, DT], [0.0, 1.0]])
    for k in range(n):
        if k:
            for axis, chol in ((0, chol_t), (1, chol_t), (2, chol_p)):
                state[axis] = f1 @ state[axis] + chol @ rng.standard_normal(2)
        truth[k] = state[:, 0]
    noise = np.array([CFG.target_noise, CFG.target_noise, CFG.pose_pd_noise])
    return truth, truth + rng.standard_normal((n, 3)) * noise


def test_filter_equals_a_reference_kalman_filter_on_a_constant_velocity_target() -> None:
    rng = np.random.default_rng(7)
    _, z = simulate_cv(rng, 80)
    kf = KalmanDRPFilter(CFG)
    ref = ReferenceKF(CFG, z[0])
    for k in range(80):
        t = k * DT
        out = kf.update(raw(t, *z[k]), t, Command.zero())
        if k:
            ref.step(DT, z[k])
        assert out is not None and not out.predicted
        assert out.target_x_px / W == pytest.approx(ref.s[0], abs=1e-9)
        assert out.target_y_px / H == pytest.approx(ref.s[2], abs=1e-9)
        assert out.pseudo_distance == pytest.approx(ref.s[4], abs=1e-9)
        assert kf.x is not None and kf.y is not None and kf.pd is not None
        for axis, i in ((kf.x, 0), (kf.y, 2), (kf.pd, 4)):
            assert axis.v == pytest.approx(ref.s[i + 1], abs=1e-9)
            assert (axis.p00, axis.p01, axis.p11) == pytest.approx(
                (ref.P[i, i], ref.P[i, i + 1], ref.P[i + 1, i + 1]), abs=1e-9)
        assert out.uncertainty is not None
        assert out.uncertainty.pd_std == pytest.approx(math.sqrt(ref.P[4, 4]), abs=1e-9)
    assert kf.rejections.total == 0


def test_filter_error_variance_matches_its_reported_covariance_over_many_seeds() -> None:
    runs, n = 300, 40
    nees = np.zeros((runs, 3))
    for seed in range(runs):
        truth, z = simulate_cv(np.random.default_rng(1000 + seed), n)
        kf = KalmanDRPFilter(CFG)
        for k in range(n):
            out = kf.update(raw(k * DT, *z[k]), k * DT, Command.zero())
        assert out is not None and out.uncertainty is not None
        u = out.uncertainty
        err = np.array([out.target_x_px / W, out.target_y_px / H, out.pseudo_distance]) - truth[-1]
        std = np.array([u.target_x_std_px / W, u.target_y_std_px / H, u.pd_std])
        nees[seed] = (err / std) ** 2
    # Each normalised squared error is chi-square(1): mean 1, std of the mean sqrt(2 / runs).
    bound = 4.0 * math.sqrt(2.0 / runs)
    assert np.all(np.abs(nees.mean(axis=0) - 1.0) < bound), nees.mean(axis=0)


def test_a_planted_pd_outlier_is_gated_and_counted() -> None:
    kf = KalmanDRPFilter(FilterConfig(kind="kalman"))
    for k in range(20):
        kf.update(raw(k * DT, 0.5, 0.5, 0.8), k * DT, Command.zero())
    out = kf.update(raw(20 * DT, 0.5, 0.5, 1.6), 20 * DT, Command.zero())
    assert kf.rejections.counts == {"pose_pd_gated": 1}
    assert out is not None and out.pseudo_distance == pytest.approx(0.8, abs=0.01)


def test_a_run_of_outliers_restarts_the_filter_from_the_new_measurement() -> None:
    cfg = FilterConfig(kind="kalman", max_rejections=3)
    kf = KalmanDRPFilter(cfg)
    for k in range(20):
        kf.update(raw(k * DT, 0.5, 0.5, 0.8), k * DT, Command.zero())
    for k in range(20, 23):
        out = kf.update(raw(k * DT, 0.1, 0.5, 0.8), k * DT, Command.zero())
    assert kf.rejections.counts == {"target_gated": 3, "filter_restarted": 1}
    assert out is not None and out.target_x_px == pytest.approx(0.1 * W)


def _both(t: float, box_pd: float, pose_pd: float) -> DRP:
    """A DRP with a box and a pose PD; its own PD is the pose's (the estimator's choice)."""
    comps = PDComponents(box_pd, t, pose_pd, t, box_calibrated=True)
    return DRP(t, t, 0.5 * W, 0.5 * H, pose_pd, DRPSource.BOTH, DRPSource.POSE, W, H,
               components=comps)


def _run_drps(cfg: FilterConfig, drps: list[DRP]) -> tuple[KalmanDRPFilter, DRP]:
    kf = KalmanDRPFilter(cfg)
    out = None
    for drp in drps:
        out = kf.update(drp, drp.timestamp_s, Command.zero())
    assert out is not None
    return kf, out


# The case traced on development seeds 4 and 5: near the diver a run of cut boxes reads
# far too near (box PD 3.0, gated five times), and the DRP that ends the run carries an
# outlying pose PD (0.3 where the diver's shoulders read 1.5).
_CUT_BOXES = [_both(k * DT, 1.5, 1.5) for k in range(20)] + [
    _both(k * DT, 3.0, 1.5) for k in range(20, 24)]
_GUARDED = FilterConfig(kind="kalman", max_rejections=5, restart_far_margin=0.25)


def test_without_the_guard_a_run_restarts_at_a_far_outlier_that_ends_it() -> None:
    kf, out = _run_drps(FilterConfig(kind="kalman", max_rejections=5),
                        [*_CUT_BOXES, _both(24 * DT, 3.0, 0.3)])
    assert kf.rejections.counts["box_pd_gated"] == 5
    assert kf.rejections.counts["filter_restarted"] == 1
    assert out.pseudo_distance == pytest.approx(0.3)


def test_the_guard_restarts_from_the_median_of_the_last_three_pds_instead() -> None:
    kf, out = _run_drps(_GUARDED, [*_CUT_BOXES, _both(24 * DT, 3.0, 0.3)])
    assert kf.rejections.counts["filter_restarted"] == 1
    assert kf.rejections.counts["restart_pd_far"] == 1
    assert out.pseudo_distance == pytest.approx(1.5)  # median of 1.5, 1.5, 0.3
    assert out.pd_source is DRPSource.POSE


@pytest.mark.parametrize("newest", [1.2, 2.4])  # within the margin, and nearer (a turn undone)
def test_the_guard_keeps_a_newest_pd_that_is_not_far(newest: float) -> None:
    kf, out = _run_drps(_GUARDED, [*_CUT_BOXES, _both(24 * DT, 3.0, newest)])
    assert kf.rejections.counts["filter_restarted"] == 1
    assert "restart_pd_far" not in kf.rejections.counts
    assert out.pseudo_distance == pytest.approx(newest)


def test_the_guard_looks_only_at_pds_since_the_last_start() -> None:
    # A long gap restarts the filter; the PDs before it say nothing about the ones after:
    # the first box after it is gated and restarts the filter at once (one rejection
    # allowed), and the pose PD of 0.6 is kept though the last three before the gap read 1.5.
    cfg = FilterConfig(kind="kalman", max_rejections=1, restart_far_margin=0.25)
    before = [_both(k * DT, 1.5, 1.5) for k in range(10)]
    after = [_both(10.0 + k * DT, 1.5, 0.6) for k in range(2)]
    kf, out = _run_drps(cfg, before + after)
    assert kf.rejections.counts == {"box_pd_gated": 1, "filter_restarted": 1}
    assert out.pseudo_distance == pytest.approx(0.6)


def test_the_guard_takes_a_drp_of_another_pd_source_as_the_box_and_does_not_raise() -> None:
    # A DRP whose PD source is neither the box nor the pose (a hand-made one, without
    # components) is fused with the box's noise, and guarded with the box's recent PDs.
    cfg = FilterConfig(kind="kalman", max_rejections=1, restart_far_margin=0.25)
    drps = [DRP(k * DT, k * DT, 0.5 * W, 0.5 * H, 1.5 if k < 5 else 0.3, DRPSource.BOTH,
                DRPSource.BOTH, W, H) for k in range(6)]
    kf, out = _run_drps(cfg, drps)
    assert kf.rejections.counts == {"box_pd_gated": 1, "filter_restarted": 1,
                                    "restart_pd_far": 1}
    assert out.pseudo_distance == pytest.approx(1.5)


def test_prediction_bridges_a_dropout_and_stops_after_max_predict_s() -> None:
    kf = KalmanDRPFilter(CFG)
    for k in range(40):  # the target moves right at 0.2 image widths per second
        t = k * DT
        kf.update(raw(t, 0.3 + 0.2 * t, 0.5, 1.0), t, Command.zero())
    last_obs = 39 * DT
    stale = raw(last_obs, 0.3 + 0.2 * last_obs, 0.5, 1.0)  # re-estimated from the same frame
    for k in range(40, 60):
        t = k * DT
        out = kf.update(stale if k % 2 else None, t, Command.zero())
        if t - last_obs <= CFG.max_predict_s + 1e-12:
            assert out is not None and out.predicted
            assert out.observed_at_s == last_obs and out.timestamp_s == t
            assert out.target_x_px / W == pytest.approx(0.3 + 0.2 * t, abs=0.01)
        else:
            assert out is None
    resumed = kf.update(raw(3.0, 0.9, 0.5, 1.0), 3.0, Command.zero())
    assert resumed is not None and not resumed.predicted


def test_an_observation_after_a_long_gap_restarts_the_filter() -> None:
    kf = KalmanDRPFilter(FilterConfig(kind="kalman", restart_after_s=1.0))
    for k in range(20):  # moving right at 0.5 image widths per second
        kf.update(raw(k * DT, 0.2 + 0.5 * k * DT, 0.5, 1.0), k * DT, Command.zero())
    assert kf.x is not None and kf.x.v > 0.3
    out = kf.update(raw(3.0, 0.4, 0.5, 0.7), 3.0, Command.zero())  # 2 s later: a fresh start
    assert out is not None and out.target_x_px == pytest.approx(0.4 * W)
    assert kf.x.v == 0.0 and out.pseudo_distance == pytest.approx(0.7)


def test_the_command_is_the_filters_control_input() -> None:
    kf = KalmanDRPFilter(FilterConfig(kind="kalman", yaw_per_command=0.5, surge_per_command=0.4,
                                      max_predict_s=0.5))
    first = raw(0.0, 0.5, 0.5, 0.5)
    kf.update(first, 0.0, Command.zero())
    out = kf.update(first, 0.2, Command(surge=0.5, yaw=0.4))
    assert out is not None and out.predicted
    assert out.target_x_px / W == pytest.approx(0.5 - 0.5 * 0.4 * 0.2)  # yaw right: diver left
    assert out.pseudo_distance == pytest.approx(0.5 + 0.4 * 0.5 * 0.25 * 0.2)  # PD^2 scaled


def test_box_and_pose_pds_are_fused_each_with_its_own_noise() -> None:
    cfg = FilterConfig(kind="kalman", box_pd_noise=0.1, pose_pd_noise=0.05,
                       gate_probability=1.0 - 1e-12, max_predict_s=0.5)
    kf = KalmanDRPFilter(cfg)
    kf.update(raw(0.0, 0.5, 0.5, 1.0), 0.0, Command.zero())
    comps = PDComponents(0.9, 0.05, 1.1, 0.05)
    drp = DRP(0.05, 0.05, 0.5 * W, 0.5 * H, 1.1, DRPSource.BOTH, DRPSource.POSE, W, H,
              components=comps)
    out = kf.update(drp, 0.05, Command.zero())
    # The box PD with the box's noise, then the pose PD with the pose's.
    ax = Axis(1.0, 0.05**2, 0.3**2)
    ax.predict(0.05, cfg.pd_accel_noise**2)
    for z, r in ((0.9, 0.1), (1.1, 0.05)):
        ax.correct(*ax.innovation(z, r * r))
    assert out is not None and out.pseudo_distance == pytest.approx(ax.p, abs=1e-12)
    assert out.pseudo_distance > 1.0  # pulled harder by the less noisy pose
    assert kf.pd is not None and kf.pd.p00 == pytest.approx(ax.p00, abs=1e-15)
    assert kf.rejections.total == 0
    again = kf.update(drp, 0.1, Command.zero())  # the same observations: nothing fused again
    assert again is not None and again.predicted


@given(p=st.floats(0.5, 0.999999))
@settings(max_examples=30, deadline=None)
def test_chi_square_quantiles_invert_the_distribution(p: float) -> None:
    assert math.erf(math.sqrt(chi2_quantile(p, 1) / 2.0)) == pytest.approx(p, rel=1e-9)
    assert 1.0 - math.exp(-chi2_quantile(p, 2) / 2.0) == pytest.approx(p, rel=1e-9)


def test_adroc_builds_the_filter_from_the_config_and_exposes_its_uncertainty(paper) -> None:
    plain = Adroc(paper)
    assert isinstance(plain.drp_filter, PassThrough)
    adroc = Adroc(paper.replace(**{"filter.kind": "kalman"}))
    assert isinstance(adroc.drp_filter, KalmanDRPFilter)
    for k in range(10):
        t = 0.1 * k
        adroc.observe(frame(t, poses=[shoulders(260, 200, 380, 200)]), t)
        adroc.step(t)
    u = adroc.drp_uncertainty
    assert u is not None and 0.0 < u.pd_std < FilterConfig().pose_pd_noise
    assert plain.drp_uncertainty is None


def test_filter_config_rejects_bad_values() -> None:
    with pytest.raises(ConfigError, match="filter.kind"):
        FilterConfig(kind="particle")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="filter.gate_probability"):
        FilterConfig(gate_probability=1.0)
    with pytest.raises(ConfigError, match="filter.target_noise"):
        FilterConfig(target_noise=0.0)
    with pytest.raises(ConfigError, match="filter.max_pd_rate_per_s"):
        FilterConfig(max_pd_rate_per_s=0.0)
    with pytest.raises(ConfigError, match="filter.max_pd_rate_per_s"):
        FilterConfig(max_pd_rate_per_s=math.nan)
    for margin in (0.0, 1.5, math.inf):
        with pytest.raises(ConfigError, match="filter.restart_far_margin"):
            FilterConfig(restart_far_margin=margin)
    for runs in (0, -1, 1.5):
        with pytest.raises(ConfigError, match="filter.max_near_rejections"):
            FilterConfig(max_near_rejections=runs)  # type: ignore[arg-type]


# -- the PD's rate bound (max_pd_rate_per_s) ----------------------------------------------

# The mechanism traced on a development seed: a few PDs falling fast (a restart, then
# noisy pose PDs) teach the rate state -1 PD/s; a 0.4 s gap lets the prediction run on
# that rate; the true PDs (1.15 throughout) are then gated as outliers while it runs on.
_FALL_THEN_GAP = [(0.0, 1.6), (0.08, 1.45), (0.16, 1.3), (0.24, 1.15), (0.32, 1.15),
                  (0.40, 1.15), (0.80, 1.15), (0.88, 1.15), (0.96, 1.15), (1.04, 1.15)]
_PLUS_LIKE = FilterConfig(kind="kalman", gate_probability=0.999, max_rejections=5)


def _run(cfg: FilterConfig, observations: list[tuple[float, float]]) -> list[DRP]:
    f = KalmanDRPFilter(cfg)
    out = []
    for t, pd in observations:
        drp = f.update(raw(t, 0.5, 0.5, pd), t, Command(0.0, 0.0, 0.0))
        assert drp is not None
        out.append(drp)
    return out


def test_without_a_rate_bound_the_prediction_runs_away_and_the_true_pds_are_gated() -> None:
    out = _run(_PLUS_LIKE, _FALL_THEN_GAP)
    assert [round(d.pseudo_distance, 2) for d in out[-4:]] == [0.72, 0.65, 0.57, 0.5]


def test_the_rate_bound_lets_the_filter_take_the_true_pds_back_at_once() -> None:
    cfg = FilterConfig(kind="kalman", gate_probability=0.999, max_rejections=5,
                       max_pd_rate_per_s=1.0)
    out = _run(cfg, _FALL_THEN_GAP)
    assert out[-2].pseudo_distance == pytest.approx(1.15, abs=0.06)
    assert out[-1].pseudo_distance == pytest.approx(1.15, abs=0.03)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(0.01, 0.5), st.floats(0.05, 5.0)), min_size=2, max_size=30),
       st.floats(0.1, 3.0))
def test_the_rate_state_never_leaves_its_bound(steps: list[tuple[float, float]],
                                               bound: float) -> None:
    f = KalmanDRPFilter(FilterConfig(kind="kalman", max_pd_rate_per_s=bound))
    t = 0.0
    for dt, pd in steps:
        t += dt
        f.update(raw(t, 0.5, 0.5, pd), t, Command(0.0, 0.0, 0.0))
        assert f.pd is not None
        assert abs(f.pd.v) <= bound * f.pd.p * f.pd.p * (1.0 + 1e-12)


# -- the PD it emits is always positive ------------------------------------------------------

# The same mechanism with a longer gap: the rate learnt from the fall (about -1.6 PD/s here)
# carries the prediction past PD = 0, which no distance has (PD = ideal distance / distance).
_FALL_THEN_LONG_GAP = [(0.0, 1.6), (0.08, 1.45), (0.16, 1.3), (0.24, 1.15), (0.32, 1.0),
                       (0.40, 0.85)]
_LONG_PREDICT = FilterConfig(kind="kalman", gate_probability=0.999, max_rejections=5,
                             max_predict_s=2.0)


def _runaway(cfg: FilterConfig) -> tuple[KalmanDRPFilter, float]:
    """The filter after the fall, and the time of its last observation."""
    f = KalmanDRPFilter(cfg)
    for t, pd in _FALL_THEN_LONG_GAP:
        assert f.update(raw(t, 0.5, 0.5, pd), t, Command(0.0, 0.0, 0.0)) is not None
    assert f.pd is not None and f.pd.v < -1.0  # it has learnt the fall
    return f, _FALL_THEN_LONG_GAP[-1][0]


def test_a_prediction_that_runs_past_pd_zero_is_not_emitted_and_the_filter_starts_afresh():
    f, t0 = _runaway(_LONG_PREDICT)
    emitted, t = [], t0
    while t < t0 + 1.5:
        t += 0.05
        drp = f.update(None, t, Command(0.0, 0.0, 0.0))
        if drp is None:
            break
        emitted.append(drp.pseudo_distance)
    assert emitted and all(pd > 0.0 for pd in emitted)  # it predicted, down towards zero...
    assert t < t0 + 1.0 and f.pd is None  # ... then stopped, well before max_predict_s
    assert f.rejections.counts["pd_not_positive"] == 1
    nxt = f.update(raw(t + 0.05, 0.5, 0.5, 1.15), t + 0.05, Command(0.0, 0.0, 0.0))
    assert nxt is not None and nxt.pseudo_distance == pytest.approx(1.15)  # a fresh start


def test_a_measurement_on_the_tick_the_estimate_runs_past_zero_restarts_the_filter_from_it():
    f, t0 = _runaway(FilterConfig(kind="kalman", gate_probability=0.999, max_rejections=50,
                                  max_predict_s=0.1))
    # Past max_predict_s the filter emits nothing but still predicts when a DRP comes.
    t = t0 + 0.8  # the prediction at t: about 0.91 - 0.8 x 1.6 < 0
    drp = f.update(raw(t, 0.5, 0.5, 1.15), t, Command(0.0, 0.0, 0.0))
    assert drp is not None and drp.pseudo_distance == pytest.approx(1.15)
    counts = f.rejections.counts
    assert counts["pd_not_positive"] == 1 and counts["filter_restarted"] == 1


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.floats(0.01, 0.6), st.floats(0.05, 5.0), st.booleans()),
                min_size=2, max_size=40))
def test_no_emitted_pd_is_ever_zero_or_negative(steps: list[tuple[float, float, bool]]) -> None:
    f = KalmanDRPFilter(_LONG_PREDICT)
    t = 0.0
    for dt, pd, seen in steps:
        t += dt
        drp = f.update(raw(t, 0.5, 0.5, pd) if seen else None, t, Command(0.3, 0.0, 0.0))
        assert drp is None or drp.pseudo_distance > 0.0


# -- restarting sooner on near PDs (max_near_rejections) ------------------------------------

def test_a_run_of_near_pds_restarts_the_filter_before_max_rejections() -> None:
    # The runaway above: after the gap every true PD (1.15) reads nearer than the falling
    # prediction and is gated.  Two in a row restart the filter, at the second.
    cfg = FilterConfig(kind="kalman", gate_probability=0.999, max_rejections=5,
                       max_near_rejections=2)
    f = KalmanDRPFilter(cfg)
    out = []
    for t, pd in _FALL_THEN_GAP:
        drp = f.update(raw(t, 0.5, 0.5, pd), t, Command.zero())
        assert drp is not None
        out.append(drp)
    assert f.rejections.counts["filter_restarted"] == 1
    assert f.rejections.counts["pose_pd_gated"] == 2
    assert [d.pseudo_distance for d in out[-3:]] == pytest.approx([1.15] * 3, abs=0.01)
    assert all(d.pseudo_distance < 0.8 for d in _run(_PLUS_LIKE, _FALL_THEN_GAP)[-3:])


def test_far_pds_gated_in_a_row_restart_only_after_max_rejections() -> None:
    cfg = FilterConfig(kind="kalman", max_rejections=5, max_near_rejections=2)
    drps = [raw(k * DT, 0.5, 0.5, 1.5) for k in range(20)]
    drps += [raw(k * DT, 0.5, 0.5, 0.5) for k in range(20, 24)]  # far outliers
    kf, out = _run_drps(cfg, drps)
    assert kf.rejections.counts == {"pose_pd_gated": 4}
    assert out.pseudo_distance == pytest.approx(1.5, abs=0.01)
    kf, out = _run_drps(cfg, [*drps, raw(24 * DT, 0.5, 0.5, 0.5)])
    assert kf.rejections.counts["filter_restarted"] == 1  # the fifth


def test_an_accepted_pd_or_a_far_one_ends_a_run_of_near_pds() -> None:
    cfg = FilterConfig(kind="kalman", max_rejections=5, max_near_rejections=2)
    steady = [raw(k * DT, 0.5, 0.5, 1.0) for k in range(20)]
    for middle in (1.0, 0.4):  # within the gate, and a far outlier
        pds = [2.0, middle, 2.0, middle]  # four: fewer than max_rejections
        drps = [raw((20 + k) * DT, 0.5, 0.5, pd) for k, pd in enumerate(pds)]
        kf, out = _run_drps(cfg, [*steady, *drps])
        assert "filter_restarted" not in kf.rejections.counts
        assert out.pseudo_distance == pytest.approx(1.0, abs=0.05)
    kf, out = _run_drps(cfg, [*steady, raw(20 * DT, 0.5, 0.5, 2.0), raw(21 * DT, 0.5, 0.5, 2.0)])
    assert kf.rejections.counts["filter_restarted"] == 1
    assert out.pseudo_distance == pytest.approx(2.0)


def test_near_runs_are_counted_per_kind() -> None:
    # Every other box PD reads near, the pose PDs agree with the estimate: the box's run of
    # near PDs is broken each time.  Two near pose PDs in a row restart the filter.
    cfg = FilterConfig(kind="kalman", max_rejections=5, max_near_rejections=2)
    steady = [_both(k * DT, 1.0, 1.0) for k in range(20)]
    near_box = [_both((20 + k) * DT, 2.5 if k % 2 == 0 else 1.0, 1.0) for k in range(6)]
    kf, _ = _run_drps(cfg, [*steady, *near_box])
    assert "filter_restarted" not in kf.rejections.counts  # the box's run is broken each time
    kf, out = _run_drps(cfg, [*steady, _both(20 * DT, 1.0, 2.5), _both(21 * DT, 1.0, 2.5)])
    assert kf.rejections.counts["filter_restarted"] == 1  # two near pose PDs in a row
    assert out.pseudo_distance == pytest.approx(2.5)


def test_at_conclude_a_run_of_near_pds_does_not_restart_the_filter() -> None:
    # Holding station, a restart at a near PD only backs the vehicle off: the filter then
    # waits for max_rejections, as without the key.
    cfg = FilterConfig(kind="kalman", max_rejections=5, max_near_rejections=2)
    steady = [raw(k * DT, 0.5, 0.5, 1.0) for k in range(20)]
    near = [raw((20 + k) * DT, 0.5, 0.5, 2.0) for k in range(4)]
    f = KalmanDRPFilter(cfg)
    for drp in [*steady, *near]:
        out = f.update(drp, drp.timestamp_s, Command.zero(), concluded=True)
    assert "filter_restarted" not in f.rejections.counts
    assert out is not None and out.pseudo_distance == pytest.approx(1.0, abs=0.05)
    f.update(raw(24 * DT, 0.5, 0.5, 2.0), 24 * DT, Command.zero(), concluded=True)
    assert f.rejections.counts["filter_restarted"] == 1  # the fifth, as max_rejections says


def test_needs_near_drp_no_restart_on_a_near_box_run_beside_an_agreeing_pose() -> None:
    # The traced case: box PDs read near in runs, the pose PD (the DRP's own) agrees with the
    # estimate.  Without the key the filter restarts at that same pose PD; with it, not.
    steady = [_both(k * DT, 1.0, 1.0) for k in range(20)]
    run = [_both((20 + k) * DT, 2.2, 1.0) for k in range(2)]
    plain = FilterConfig(kind="kalman", max_rejections=5, max_near_rejections=2)
    kf, _ = _run_drps(plain, [*steady, *run])
    assert kf.rejections.counts["filter_restarted"] == 1
    needs = FilterConfig(kind="kalman", max_rejections=5, max_near_rejections=2,
                         near_restart_needs_near_drp=True)
    kf, out = _run_drps(needs, [*steady, *run])
    assert "filter_restarted" not in kf.rejections.counts
    assert out.pseudo_distance == pytest.approx(1.0, abs=0.02)
    # A DRP whose own PD reads near as well still restarts it.
    kf, out = _run_drps(needs, [*steady, _both(20 * DT, 2.2, 2.2), _both(21 * DT, 2.2, 2.2)])
    assert kf.rejections.counts["filter_restarted"] == 1
    assert out.pseudo_distance == pytest.approx(2.2)
