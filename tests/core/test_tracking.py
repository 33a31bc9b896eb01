"""Several divers: the assignment solver, identities through a crossing, the target policy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from multi_divers import W, Walker, crossing, far_hidden_behind_near, scene

from adroc.config import AdrocConfig, DRPConfig, TargetingConfig
from adroc.core.adroc import Adroc
from adroc.core.assignment import linear_sum_assignment
from adroc.core.drp import DRPEstimator
from adroc.core.targeting import DiverTargeting
from adroc.core.tracking import CUT_HEIGHT, CUT_LEFT, CUT_RIGHT, DiverTracker, box_cuts
from adroc.errors import ConfigError
from adroc.types import BoundingBox, DRPSource, Keypoint, PerceptionFrame, Shoulders

# -- the assignment solver ----------------------------------------------------------------


@pytest.mark.parametrize("kind", ["normal", "ties", "wide_range"])
def test_the_assignment_cost_equals_scipys_optimum_on_random_matrices(kind):
    # scipy is a test dependency, not the core's: CI also runs tests/core without extras.
    scipy_assignment = pytest.importorskip("scipy.optimize").linear_sum_assignment
    rng = np.random.default_rng({"normal": 1, "ties": 2, "wide_range": 3}[kind])
    for _ in range(400):
        n, m = (int(v) for v in rng.integers(1, 9, 2))
        if kind == "ties":
            cost = rng.integers(0, 3, (n, m)).astype(float)
        elif kind == "wide_range":
            cost = rng.choice([0.0, 1e-3, 1.0, 1e6], (n, m)) + rng.random((n, m))
        else:
            cost = rng.normal(size=(n, m))
        rows, cols = scipy_assignment(cost)
        pairs = linear_sum_assignment(cost.tolist())
        assert len(pairs) == min(n, m)
        assert len({i for i, _ in pairs}) == len({j for _, j in pairs}) == len(pairs)
        ours = sum(cost[i, j] for i, j in pairs)
        assert ours == pytest.approx(cost[rows, cols].sum(), rel=1e-12, abs=1e-9)


def test_the_assignment_of_an_obvious_matrix_and_of_nothing():
    assert linear_sum_assignment([[5, 1], [1, 5]]) == [(0, 1), (1, 0)]
    assert linear_sum_assignment([[3, 1, 2]]) == [(0, 1)]
    assert linear_sum_assignment([[3], [1], [2]]) == [(1, 0)]
    assert linear_sum_assignment([]) == [] and linear_sum_assignment([[]]) == []


def test_a_single_row_or_column_goes_to_its_first_least_cost_as_the_solver_scans():
    # The one-row and one-column cases are taken directly, with the general solver's tie
    # rule (its strict scan keeps the first least cost), so a tracker's usual 1 x 1 and
    # 1 x m cases pair exactly as before.
    assert linear_sum_assignment([[2.0, 1.0, 1.0, 3.0]]) == [(0, 1)]
    assert linear_sum_assignment([[2.0], [0.5], [0.5]]) == [(1, 0)]
    assert linear_sum_assignment([[0.0, -0.0]]) == [(0, 0)]
    assert linear_sum_assignment([[7]]) == [(0, 0)]
    assert linear_sum_assignment(((1e6, 4.0, 4.0),)) == [(0, 1)]


def test_the_assignment_refuses_ragged_or_non_finite_matrices():
    with pytest.raises(ValueError, match="rectangular"):
        linear_sum_assignment([[1, 2], [3]])
    with pytest.raises(ValueError, match="finite"):
        linear_sum_assignment([[1, math.nan]])
    for one_row in ([[math.inf]], [[1.0, math.nan]], [[math.nan], [1.0]]):
        with pytest.raises(ValueError, match="finite"):
            linear_sum_assignment(one_row)


# -- identities ---------------------------------------------------------------------------


def _owners_of_tracks(tracker: DiverTracker, frames) -> dict[int, set[int]]:
    """For each confirmed track id, the walkers whose boxes it was matched to."""
    owners: dict[int, set[int]] = {}
    for frame, who in frames:
        if frame.boxes is None:
            continue
        matched = tracker.update_boxes(frame.timestamp_s, list(frame.boxes))
        tracker.prune(frame.timestamp_s)
        for tr in tracker.confirmed():
            if tr.serial in matched and tr.track_id is not None:
                owners.setdefault(tr.track_id, set()).add(who[matched[tr.serial]])
    return owners


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_identities_are_kept_through_a_crossing_with_a_full_occlusion(seed):
    walkers = crossing()
    frames = scene(walkers, 4.0, seed=seed, hidden=far_hidden_behind_near(walkers))
    owners = _owners_of_tracks(DiverTracker(TargetingConfig(policy="closest")), frames)
    assert owners == {1: {0}, 2: {1}}  # two tracks, each only ever one diver's boxes


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_the_prediction_keeps_two_divers_of_one_size_apart_where_position_alone_swaps_them(seed):
    # Near-equal boxes: size does not tell them apart, only where each is heading does.
    walkers = [Walker(100.0, 110.0, 250.0, 60.0, 120.0), Walker(540.0, -110.0, 240.0, 55.0, 110.0)]
    frames = scene(walkers, 4.0, seed=seed, hidden=far_hidden_behind_near(walkers))
    owners = _owners_of_tracks(DiverTracker(TargetingConfig(policy="closest")), frames)
    assert sorted(map(sorted, owners.values())) == [[0], [1]]
    still = TargetingConfig(policy="closest", velocity_gain=0.0, gate_growth_per_s=0.0)
    swapped = _owners_of_tracks(DiverTracker(still), frames)
    assert any(len(who) > 1 for who in swapped.values())  # the same crossing, ids swapped


# -- the target, through the estimator ----------------------------------------------------


def _run(frames, targeting: TargetingConfig, walkers: list[Walker], until_s: float = 4.0):
    """Feed the frames to an estimator; return it and the DRPs at 20 Hz with their truth."""
    est = DRPEstimator(DRPConfig(), 256, targeting)
    drps = []
    k, i = 0, 0
    while k / 20.0 <= until_s:
        t = k / 20.0
        while i < len(frames) and frames[i][0].timestamp_s <= t:
            assert est.observe(frames[i][0])
            i += 1
        drp = est.estimate(t)
        if drp is not None:
            drps.append(drp)
        k += 1
    return est, drps


def _nearest_walker(drp, walkers: list[Walker]) -> int:
    t = drp.observed_at_s
    return min(
        (i for i, wk in enumerate(walkers) if wk.visible(t)),
        key=lambda i: abs(walkers[i].centre(t)[0] - drp.target_x_px),
    )


@pytest.mark.parametrize(
    ("policy", "first", "target_id", "expected"),
    [
        # Both come into view at once, and are confirmed in the same output (no dropouts):
        ("closest", "both", None, 0),  # the near diver has the larger pseudo distance
        ("largest", "both", None, 0),
        ("most_confident", "both", None, 1),  # the far diver's boxes are more confident
        ("id", "both", 2, 1),  # ids in order of confirmation, ties in box order
        # One is seen 0.3 s before the other:
        ("first_seen", "far", None, 1),
        ("first_seen", "near", None, 0),
        ("closest", "far", None, 1),  # the far one is alone when a target is first chosen
    ],
)
def test_each_policy_chooses_the_right_diver_and_keeps_it_through_the_crossing(
    policy, first, target_id, expected
):
    walkers = crossing(first)
    frames = scene(walkers, 4.0, seed=7, dropout=0.0, hidden=far_hidden_behind_near(walkers))
    targeting = TargetingConfig(policy=policy, target_id=target_id)
    est, drps = _run(frames, targeting, walkers)
    assert est.targeting is not None
    changes = est.targeting.changes
    assert [c.reason for c in changes] == ["acquired"]
    assert est.targeting.switches == 0
    assert len(drps) > 40
    assert {d.track_id for d in drps} == {changes[0].to_id}
    # Every DRP is the chosen diver's: its target point is on that diver, never the other.
    assert {_nearest_walker(d, walkers) for d in drps if not _overlapping(d, walkers)} == {
        expected
    }


def _overlapping(drp, walkers: list[Walker]) -> bool:
    t = drp.observed_at_s
    return abs(walkers[0].centre(t)[0] - walkers[1].centre(t)[0]) < 60.0


def test_the_estimator_uses_the_targets_own_shoulders_not_the_more_confident_pair():
    near = Walker(200.0, 0.0, 250.0, 80.0, 160.0, 0.9)
    far = Walker(450.0, 0.0, 230.0, 50.0, 100.0, 0.6)
    frames = scene([near, far], 2.0, seed=3, dropout=0.0, noise_px=0.0)
    targeting = TargetingConfig(policy="first_seen")
    # Both appear at once: "first_seen" takes the older track, the near diver (its box first).
    est, drps = _run(frames, targeting, [near, far], until_s=2.0)
    pose_drps = [d for d in drps if d.pd_source is DRPSource.POSE]
    assert pose_drps
    for d in pose_drps:  # PD from the near diver's shoulders (0.7 x 80 px wide)
        assert d.pseudo_distance == pytest.approx(0.7 * 80.0 / (W * 0.2))
        assert abs(d.target_x_px - 200.0) < 1.0
    # Had the far diver been chosen, its shoulders would have been used instead.
    est2, drps2 = _run(frames, TargetingConfig(policy="id", target_id=2), [near, far], 2.0)
    assert {round(d.pseudo_distance, 6) for d in drps2 if d.pd_source is DRPSource.POSE} == {
        round(0.7 * 50.0 / (W * 0.2), 6)
    }


def test_a_lost_target_is_switched_only_after_the_timeout_and_the_switch_is_logged():
    near = Walker(200.0, 0.0, 250.0, 80.0, 160.0, 0.9, stop_s=2.0)  # leaves the view at 2 s
    far = Walker(450.0, 0.0, 230.0, 50.0, 100.0, 0.8)
    frames = scene([near, far], 5.0, seed=4, dropout=0.0)
    targeting = TargetingConfig(policy="closest", track_timeout_s=1.5)
    est, drps = _run(frames, targeting, [near, far], until_s=5.0)
    assert est.targeting is not None
    changes = est.targeting.changes
    assert [(c.from_id, c.to_id, c.reason) for c in changes] == [
        (None, 1, "acquired"), (1, 2, "target_lost"),
    ]
    # Lost at the first frame more than 1.5 s after the near diver was last seen (< 2.0 s).
    assert 3.4 < changes[1].time_s <= 3.6
    assert est.targeting.switches == 1
    # Until then no DRP of the other diver, however visible: the target does not jump.
    assert all(d.track_id == 1 for d in drps if d.timestamp_s < changes[1].time_s)
    assert any(d.track_id == 2 for d in drps)


def test_false_positives_never_become_the_target():
    diver = Walker(320.0, 20.0, 240.0, 70.0, 140.0, 0.8)

    def storm(t, rng):  # confident boxes anywhere, and one persistent but unsure one
        n = int(rng.integers(0, 4))
        xs, ys = rng.uniform(0, W - 60, n), rng.uniform(0, 400, n)
        fps = [BoundingBox(x, y, x + 60, y + 80, 0.95) for x, y in zip(xs, ys, strict=True)]
        return [*fps, BoundingBox(20, 20, 90, 160, 0.4)]

    for seed in range(5, 10):
        frames = scene([diver], 4.0, seed=seed, extra_boxes=storm)
        est, drps = _run(frames, TargetingConfig(policy="most_confident"), [diver])
        assert est.targeting is not None
        assert [c.reason for c in est.targeting.changes] == ["acquired"]
        assert {d.track_id for d in drps} == {1}
        # The diver's own track: a false positive next to the diver while the diver's box
        # is missing can stand in for it for a frame, but no more than that.
        errors = [abs(d.target_x_px - diver.centre(d.observed_at_s)[0]) for d in drps]
        assert len(drps) > 60 and sum(e > 20 for e in errors) <= 2


def test_a_requested_target_is_taken_and_logged():
    a = Walker(200.0, 0.0, 250.0, 80.0, 160.0)
    b = Walker(450.0, 0.0, 230.0, 50.0, 100.0)
    frames = scene([a, b], 2.0, seed=6, dropout=0.0)
    est, _ = _run(frames, TargetingConfig(policy="closest"), [a, b], until_s=1.0)
    assert est.targeting is not None and est.targeting.target_id == 1
    assert not est.request_target(99, 1.0)  # no such track: nothing changes
    assert est.request_target(2, 1.0)
    assert [(c.time_s, c.from_id, c.to_id, c.reason) for c in est.targeting.changes][-1] == (
        1.0, 1, 2, "requested"
    )
    assert est.targeting.switches == 1
    assert est.estimate(1.0) is None  # the old target's box and shoulders are not used


# -- the runner ---------------------------------------------------------------------------


def test_adroc_exposes_the_target_log_and_a_clock_fault_resets_it():
    walkers = crossing()
    frames = scene(walkers, 3.0, seed=8, hidden=far_hidden_behind_near(walkers))
    cfg = AdrocConfig(targeting=TargetingConfig(policy="closest"))
    adroc = Adroc(cfg)
    for frame, _ in frames:
        adroc.observe(frame)
        adroc.step(frame.timestamp_s)
    assert adroc.target_id == 1 and adroc.last_drp is not None and adroc.last_drp.track_id == 1
    assert [c.reason for c in adroc.target_changes] == ["acquired"]
    adroc.step(60.0)  # a clock jump: every observation and track forgotten, and logged
    assert adroc.target_changes[-1].reason == "reset" and adroc.target_id is None
    assert adroc.target_switches == 0


def test_by_default_no_tracker_runs_and_the_log_is_empty():
    adroc = Adroc(AdrocConfig())
    assert adroc.estimator.targeting is None
    assert adroc.target_changes == () and adroc.target_switches == 0
    assert not adroc.request_target(1)


def test_one_clean_diver_gives_the_same_drps_tracked_or_not_once_confirmed():
    diver = Walker(250.0, 30.0, 240.0, 70.0, 140.0, 0.8)
    frames = scene([diver], 3.0, seed=9)
    _, single = _run(frames, TargetingConfig(), [diver], until_s=3.0)
    _, tracked = _run(frames, TargetingConfig(policy="closest", min_hits=1), [diver], 3.0)
    # min_hits=1: confirmed on its first box, so both see the same boxes and shoulders.
    strip = [(d.timestamp_s, d.target_x_px, d.target_y_px, d.pseudo_distance) for d in tracked]
    assert strip == [(d.timestamp_s, d.target_x_px, d.target_y_px, d.pseudo_distance)
                     for d in single]
    assert {d.track_id for d in tracked} == {1} and {d.track_id for d in single} == {None}


# -- configuration ------------------------------------------------------------------------


def test_the_targeting_section_checks_its_values():
    with pytest.raises(ConfigError, match="targeting.target_id must be set"):
        TargetingConfig(policy="id")
    with pytest.raises(ConfigError, match="targeting.policy must be one of"):
        TargetingConfig(policy="nearest")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="targeting.min_hits"):
        TargetingConfig(min_hits=0)
    with pytest.raises(ConfigError, match="targeting.gate_scale"):
        TargetingConfig(gate_scale=1.0)
    with pytest.raises(ConfigError, match="targeting.gate_age_from must be one of"):
        TargetingConfig(gate_age_from="shoulders")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="targeting.rematch_shoulders_s"):
        TargetingConfig(rematch_shoulders_s=-1.0)
    cfg = AdrocConfig().replace(**{"targeting.policy": "id", "targeting.target_id": 3})
    assert cfg.targeting == TargetingConfig(policy="id", target_id=3)


# -- untrusted input ----------------------------------------------------------------------

coord = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-50, 700),
    st.sampled_from([0.0, 10.0, 10.0 + 1e-300, 5e-324, 640.0]),
)
any_box = st.builds(BoundingBox, coord, coord, coord, coord,
                    st.one_of(st.floats(0, 1), st.floats()))
any_pose = st.builds(
    Shoulders,
    st.builds(Keypoint, coord, coord, st.floats(0, 1)),
    st.builds(Keypoint, coord, coord, st.floats(0, 1)),
)
outputs = st.lists(
    st.tuples(
        st.floats(0, 0.2),
        st.one_of(st.none(), st.lists(any_box, max_size=5).map(tuple)),
        st.one_of(st.none(), st.lists(any_pose, max_size=4).map(tuple)),
    ),
    max_size=25,
)


@settings(max_examples=100, deadline=None)
@given(outputs, st.sampled_from(["closest", "largest", "most_confident", "first_seen"]))
def test_any_detector_and_pose_output_is_tracked_without_error_and_gives_finite_drps(
    steps, policy
):
    est = DRPEstimator(DRPConfig(), 256, TargetingConfig(policy=policy, min_hits=1))
    t = 0.0
    for dt, boxes, poses in steps:
        t += dt
        est.observe(PerceptionFrame(t, W, 480, boxes, poses))
        drp = est.estimate(t)
        if drp is not None:
            assert math.isfinite(drp.target_x_px) and math.isfinite(drp.pseudo_distance)
            assert drp.track_id == est.targeting.target_id  # type: ignore[union-attr]
    assert est.targeting is not None
    changes = est.targeting.changes
    assert all(c.reason in {"acquired", "target_lost"} for c in changes)
    # The log is a chain: each change starts from where the previous one ended, in time order.
    pairs = zip(changes, changes[1:], strict=False)
    assert all(a.to_id == b.from_id and a.time_s <= b.time_s for a, b in pairs)
    assert (changes[-1].to_id if changes else None) == est.targeting.target_id
    assert all(c.from_id != c.to_id for c in changes)


@pytest.mark.parametrize("tiny_h", [1e-200, 5e-324])  # an area of 0.0; a ratio that underflows
def test_a_box_whose_area_underflows_is_tracked_without_error(tiny_h):
    tiny = BoundingBox(0.0, 0.0, 1.0 if tiny_h == 5e-324 else 1e-200, tiny_h, 0.9)
    diver = BoundingBox(100.0, 100.0, 200.0, 300.0, 0.9)
    est = DRPEstimator(DRPConfig(), 256, TargetingConfig(policy="closest", min_hits=1))
    for k in range(4):
        t = k / 15.0
        assert est.observe(PerceptionFrame(t, W, 480, (diver, tiny), None))
        assert est.observe(PerceptionFrame(t + 0.01, W, 480, None, ()))
        drp = est.estimate(t + 0.01)
    assert drp is not None and drp.track_id == 1


def test_under_miss_hold_an_empty_pose_output_keeps_the_targets_shoulders_another_clears_them():
    near = BoundingBox(100.0, 100.0, 200.0, 300.0, 0.9)
    far = BoundingBox(400.0, 150.0, 450.0, 250.0, 0.9)
    near_pose = Shoulders(Keypoint(120.0, 150.0), Keypoint(180.0, 150.0))
    far_pose = Shoulders(Keypoint(410.0, 170.0), Keypoint(440.0, 170.0))
    drp_cfg = DRPConfig(miss="hold")
    est = DRPEstimator(drp_cfg, 256, TargetingConfig(policy="closest", min_hits=1))
    est.observe(PerceptionFrame(0.0, W, 480, (near, far), (near_pose, far_pose)))
    first = est.estimate(0.0)
    assert first is not None and first.pd_source is DRPSource.POSE and first.track_id == 1
    est.observe(PerceptionFrame(0.1, W, 480, None, ()))  # nothing detected: held
    held = est.estimate(0.1)
    assert held is not None and held.pd_source is DRPSource.POSE
    est.observe(PerceptionFrame(0.2, W, 480, None, (far_pose,)))  # only the other diver's
    other = est.estimate(0.2)
    assert other is not None and other.pd_source is DRPSource.BOX and other.track_id == 1


def test_a_target_switch_restarts_the_filter_and_the_controller():
    from adroc.config import FilterConfig

    near = Walker(200.0, 0.0, 250.0, 80.0, 160.0, 0.9, stop_s=2.0)  # leaves the view at 2 s
    far = Walker(450.0, 0.0, 230.0, 50.0, 100.0, 0.8)
    frames = scene([near, far], 5.0, seed=4, dropout=0.0)
    cfg = AdrocConfig(targeting=TargetingConfig(policy="closest", track_timeout_s=1.5),
                      filter=FilterConfig(kind="kalman"))
    adroc = Adroc(cfg)
    resets: list[float] = []
    real_reset = adroc.drp_filter.reset

    def counting_reset() -> None:
        resets.append(adroc.estimator.newest_frame_s)
        real_reset()

    adroc.drp_filter.reset = counting_reset  # type: ignore[method-assign]
    for frame, _ in frames:
        adroc.observe(frame)
        adroc.step(frame.timestamp_s)
    assert adroc.target_switches == 1
    switch_s = adroc.target_changes[-1].time_s
    assert len(resets) == 1 and switch_s <= resets[0] <= switch_s + 0.2
    # After the switch the filtered target is the new diver's, not a blend of the two.
    assert adroc.last_drp is not None and adroc.last_drp.track_id == 2
    assert abs(adroc.last_drp.target_x_px - far.centre(adroc.last_drp.observed_at_s)[0]) < 20


# -- a detector hold-up (lag spikes): the gates' age ---------------------------------------

_HELD_FROM_S, _HELD_TO_S = 1.0, 1.6  # detector outputs in between never reach the tracker


def _held_up_scene(gate_age_from: str) -> tuple[DiverTargeting, list[bool]]:
    """One wide diver box (240 x 120 px) that the camera's turn carries 120 px to the right
    while the detector's outputs are held up (then rejected as late); the pose outputs of
    the same diver keep arriving, inside its old box. Returns the targeting and, for each
    detector output handed in, whether the target's box came back."""
    targeting = DiverTargeting(TargetingConfig(policy="closest", gate_age_from=gate_age_from),
                               DRPConfig())

    def x(t: float) -> float:
        return 300.0 + 200.0 * min(max(t - _HELD_FROM_S, 0.0), _HELD_TO_S - _HELD_FROM_S)

    events = [(k / 15.0, "box") for k in range(68)
              if not _HELD_FROM_S < k / 15.0 < _HELD_TO_S - 1e-9]
    events += [(0.05 + k / 10.0, "pose") for k in range(45)]
    got = []
    for t, kind in sorted(events):
        if kind == "box":
            box = BoundingBox(x(t) - 120.0, 180.0, x(t) + 120.0, 300.0, 0.9, "diver")
            got.append(targeting.on_boxes(t, [box], W) is not None)
        else:
            targeting.on_poses(t, [(x(t), 210.0)], [60.0])
    return targeting, got


def test_a_target_kept_alive_by_its_shoulders_through_a_detector_hold_up_keeps_its_box():
    # The shoulders keep the track alive (and, counting from its last match, its gate
    # shut at 0.5 box sizes) though its box is 0.6 s old and the diver 0.71 box sizes on.
    targeting, got = _held_up_scene("box")
    assert all(got[3:])  # every box once confirmed, the first after the hold-up too
    assert [c.reason for c in targeting.changes] == ["acquired"]
    assert targeting.target_id == 1 and targeting.switches == 0
    # Ageing the gate from the last shoulders instead: the diver's next box starts a new
    # track, the target goes without its boxes until its track times out, then switches.
    old, got_old = _held_up_scene("match")
    assert [(c.reason, c.to_id) for c in old.changes] == [("acquired", 1), ("target_lost", 2)]
    switched = sum(k / 15.0 < old.changes[1].time_s for k in range(68)) - 8  # 8 held up
    assert not any(got_old[16:switched]) and all(got_old[switched:])
    assert 1.5 < old.changes[1].time_s - _HELD_TO_S < 2.1 and old.switches == 1


def test_under_gate_age_from_box_the_shoulders_gate_widens_with_the_boxs_age():
    box = BoundingBox(260.0, 100.0, 340.0, 420.0, 0.9, "diver")  # 80 x 320 px: size 160 px
    for age_from, widened in (("box", True), ("match", False)):
        tracker = DiverTracker(TargetingConfig(policy="closest", min_hits=1,
                                               gate_age_from=age_from))  # type: ignore[arg-type]
        tracker.update_boxes(0.0, [box])
        # 10 px outside the box's side; 0.25 s on, the gate has widened by 40 px a side.
        assert tracker.update_poses(0.0, [(350.0, 150.0)], [40.0]) == {}
        assert bool(tracker.update_poses(0.25, [(350.0, 150.0)], [40.0])) is widened
        assert tracker.update_poses(0.25, [(390.0, 150.0)], [40.0]) == {}  # 50 px: outside


def _opened_arms(rematch_s: float) -> tuple[DiverTracker, dict[int, int]]:
    """A confirmed track (80 x 320 px box, shoulders at its top) whose diver's box comes
    back 4 times as wide after a 0.5 s stall: beyond the size gate of 2."""
    tracker = DiverTracker(TargetingConfig(policy="closest", rematch_shoulders_s=rematch_s))
    for k in range(4):
        t = k / 15.0
        tracker.update_boxes(t, [BoundingBox(280.0, 100.0, 360.0, 420.0, 0.9, "diver")])
        tracker.update_poses(t, [(320.0, 160.0)], [60.0])
    wide = BoundingBox(160.0, 100.0, 480.0, 420.0, 0.9, "diver")
    far = BoundingBox(500.0, 100.0, 600.0, 400.0, 0.9, "diver")  # holds no shoulders
    return tracker, tracker.update_boxes(0.7, [far, wide])


def test_a_confirmed_track_whose_box_jumped_the_gates_takes_the_box_holding_its_shoulders():
    tracker, matched = _opened_arms(1.0)
    (track,) = tracker.confirmed()
    assert matched[track.serial] == 1 and track.box.width_px == 320.0
    assert len(tracker.tracks) == 2  # the other box starts its own (tentative) track
    # Without it, the wide box starts a new track and the old one goes unmatched ...
    tracker, matched = _opened_arms(0.0)
    (track,) = tracker.confirmed()
    assert track.serial not in matched and len(tracker.tracks) == 3
    # ... as it does when its shoulders are older than rematch_shoulders_s (0.5 s here).
    tracker, matched = _opened_arms(0.4)
    assert tracker.confirmed()[0].serial not in matched


# -- an image-filling crosser (cut_track_gate) --------------------------------------------

_IMAGE = (640, 480)
_CROSSER_CUT = BoundingBox(0.0, 0.0, 150.0, 480.0, 0.9)  # at the left border, full height
_TARGET = BoundingBox(200.0, 60.0, 320.0, 400.0, 0.9)
_TARGET_WHOLE_AGAIN = BoundingBox(60.0, 60.0, 300.0, 420.0, 0.9)  # grown back, near both


def _after_crossing(gate: bool, second: BoundingBox) -> tuple[dict[int, int], int, int]:
    tracker = DiverTracker(TargetingConfig(policy="closest", min_hits=1, cut_track_gate=gate))
    born = tracker.update_boxes(0.0, [_CROSSER_CUT, _TARGET], _IMAGE)
    by_box = {j: serial for serial, j in born.items()}
    return tracker.update_boxes(0.1, [second], _IMAGE), by_box[0], by_box[1]


def test_box_cuts_names_the_borders_that_cut_a_box():
    assert box_cuts(_CROSSER_CUT, 640, 480, 0.01) == CUT_LEFT | CUT_HEIGHT
    assert box_cuts(_TARGET, 640, 480, 0.01) == 0
    assert box_cuts(BoundingBox(600.0, 3.0, 640.0, 478.0, 0.9), 640, 480, 0.01) == (
        CUT_RIGHT | CUT_HEIGHT)
    assert box_cuts(BoundingBox(10.0, 0.0, 100.0, 400.0, 0.9), 640, 480, 0.01) == 0  # top only


def test_an_image_filling_crossers_track_gives_up_the_targets_whole_box_under_the_cut_gate():
    # Without the gate the crosser's track (its box cut by two borders, only a bound on
    # where and how big the diver is) is the cheaper match for the target's box grown back:
    # the identity swap.  With it, the box goes to the target's own track.
    swapped, crosser, target = _after_crossing(False, _TARGET_WHOLE_AGAIN)
    assert swapped == {crosser: 0}
    kept, crosser, target = _after_crossing(True, _TARGET_WHOLE_AGAIN)
    assert kept == {target: 0}


def test_under_the_cut_gate_a_crosser_still_takes_its_own_next_cut_box():
    got, crosser, _ = _after_crossing(True, BoundingBox(0.0, 0.0, 120.0, 480.0, 0.9))
    assert got == {crosser: 0}


def test_the_cut_gate_is_off_by_default_and_checked():
    assert TargetingConfig().cut_track_gate is False
    with pytest.raises(ConfigError, match="cut_track_gate"):
        TargetingConfig(cut_track_gate="yes")  # type: ignore[arg-type]


# -- a diver at rest after a gap (rematch_at_rest) -----------------------------------------

def _bobbing_then_gap(at_rest: bool) -> tuple[DiverTracker, dict[int, int]]:
    """A diver at rest whose box centre bobs +-8 px in y, 16 frames a second, then 0.4 s
    of no detections (the case traced on a development seed: a tall, narrow box, 32 x 145 px).

    The bobbing gives the constant-velocity prediction a y velocity of some 200 px/s, so
    after the gap it predicts the diver about 80 px from where it still is, outside the
    distance gate (0.5 + 2 box sizes a second), and the diver's next box starts a new track.
    """
    tracker = DiverTracker(TargetingConfig(policy="closest", gate_age_from="box",
                                           gate_growth_per_s=2.0, rematch_at_rest=at_rest))
    t = 0.0
    for k in range(12):
        dy = 8.0 if k % 2 else -8.0
        tracker.update_boxes(t, [BoundingBox(304.0, 140.0 + dy, 336.0, 285.0 + dy, 0.9)])
        t += 1.0 / 16.0
    # the last two boxes went up by 16 px in 1/16 s: the prediction runs away upwards
    tracker.update_boxes(t, [BoundingBox(304.0, 120.0, 336.0, 265.0, 0.9)])
    t += 0.4
    return tracker, tracker.update_boxes(t, [BoundingBox(302.0, 146.0, 334.0, 291.0, 0.9)])


def test_a_diver_at_rest_keeps_its_track_after_a_gap_that_its_velocity_overshot():
    tracker, matched = _bobbing_then_gap(at_rest=True)
    (track,) = tracker.confirmed()
    assert matched == {track.serial: 0} and len(tracker.tracks) == 1
    # Without it, the same box starts a second (tentative) track, a ghost in the making.
    tracker, matched = _bobbing_then_gap(at_rest=False)
    (track,) = tracker.confirmed()
    assert track.serial not in matched and len(tracker.tracks) == 2


def test_at_rest_a_track_still_takes_no_box_outside_the_gates():
    tracker, _ = _bobbing_then_gap(at_rest=True)
    (track,) = tracker.confirmed()
    far = BoundingBox(500.0, 146.0, 532.0, 291.0, 0.9)  # 190 px away: 2.8 box sizes
    assert track.serial not in tracker.update_boxes(track.box_s + 0.1, [far])


def test_rematch_at_rest_is_off_by_default_and_checked():
    assert TargetingConfig().rematch_at_rest is False
    with pytest.raises(ConfigError, match="rematch_at_rest"):
        TargetingConfig(rematch_at_rest=1)  # type: ignore[arg-type]
