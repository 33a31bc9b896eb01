"""The simulated diver: body proportions, postures, gear, scripted motion and drift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from adroc.errors import ConfigError, InputError
from adroc.sim.camera import Camera, camera_to_ned
from adroc.sim.diver.body import KEYPOINT_INDEX, KEYPOINT_NAMES, LEFT_SHOULDER, RIGHT_SHOULDER
from adroc.sim.diver.model import POSTURES, Diver, DriftParams, Hover, Posture, SwimTo, TurnTo

LOOK_NORTH = camera_to_ned(np.eye(3))


def shoulder_gap_m(diver: Diver) -> float:
    kp = diver.keypoints_ned()
    return float(np.linalg.norm(kp[LEFT_SHOULDER] - kp[RIGHT_SHOULDER]))


def projected_width_px(points_ned: np.ndarray, camera: Camera) -> float:
    uv, _ = camera.project(points_ned, np.zeros(3), LOOK_NORTH)
    return float(uv[:, 0].max() - uv[:, 0].min())


def test_keypoints_follow_the_fixed_index_map() -> None:
    diver = Diver(drift=None)
    assert len(KEYPOINT_NAMES) == 16 and len(set(KEYPOINT_NAMES)) == 16
    assert diver.keypoints_ned().shape == (16, 3)
    assert KEYPOINT_NAMES[LEFT_SHOULDER] == "left_shoulder"
    assert KEYPOINT_NAMES[RIGHT_SHOULDER] == "right_shoulder"
    sil = diver.silhouette_ned()
    assert sil.shape[0] > 16 and np.array_equal(sil[:16], diver.keypoints_ned())
    assert diver.silhouette_names[:16] == KEYPOINT_NAMES


@pytest.mark.parametrize("posture", POSTURES)
@pytest.mark.parametrize("scuba", [False, True])
@pytest.mark.parametrize("width_m", [0.33, 0.40, 0.48])
def test_shoulders_sit_at_the_biacromial_breadth_in_every_posture(
    posture: Posture, scuba: bool, width_m: float
) -> None:
    diver = Diver((3.0, -1.0, 4.0), 0.7, shoulder_width_m=width_m, posture=posture, scuba=scuba)
    diver.reset(np.random.default_rng(3))
    for t in (0.0, 0.4, 1.3, 7.9):
        diver.update(t)
        assert shoulder_gap_m(diver) == pytest.approx(width_m)
        mid = diver.keypoints_ned()[[LEFT_SHOULDER, RIGHT_SHOULDER]].mean(axis=0)
        assert mid == pytest.approx(diver.position_ned)


def test_the_left_shoulder_is_on_the_divers_own_left() -> None:
    diver = Diver((0.0, 0.0, 0.0), 0.0, drift=None)  # facing north: own left is west
    kp = diver.keypoints_ned()
    assert kp[LEFT_SHOULDER, 1] < 0.0 < kp[RIGHT_SHOULDER, 1]
    assert diver.heading_rad == 0.0


def test_the_body_is_stacked_head_to_fins_and_scales_with_height() -> None:
    kp = Diver(drift=None, height_m=1.75).keypoints_ned()
    down = [kp[KEYPOINT_INDEX[n], 2] for n in ("head", "neck", "left_shoulder", "left_hip")]
    down += [kp[KEYPOINT_INDEX[n], 2] for n in ("left_knee", "left_ankle", "left_fin_tip")]
    assert down == sorted(down)
    tall = Diver(drift=None, height_m=2.0).keypoints_ned()
    ankle, head = KEYPOINT_INDEX["left_ankle"], KEYPOINT_INDEX["head"]
    assert tall[ankle, 2] - tall[head, 2] == pytest.approx(
        (kp[ankle, 2] - kp[head, 2]) * 2.0 / 1.75
    )


def test_open_arms_span_the_stature() -> None:
    diver = Diver(drift=None, posture="arms_open", height_m=1.8)
    names = diver.silhouette_names
    sil = diver.silhouette_ned()
    tips = sil[names.index("left_fingertip")], sil[names.index("right_fingertip")]
    assert float(np.linalg.norm(tips[0] - tips[1])) == pytest.approx(1.8)


def test_turning_shrinks_the_projected_shoulder_width_by_the_cosine() -> None:
    cam = Camera.from_hfov()
    frontal = Diver((6.0, 0.0, 0.0), math.pi, drift=None)
    w0 = projected_width_px(frontal.keypoints_ned()[[LEFT_SHOULDER, RIGHT_SHOULDER]], cam)
    assert w0 == pytest.approx(cam.focal_length_px * 0.40 / 6.0, rel=1e-3)
    for angle_deg in (20.0, 45.0, 70.0):
        a = math.radians(angle_deg)
        turned = Diver((6.0, 0.0, 0.0), math.pi + a, drift=None)
        w = projected_width_px(turned.keypoints_ned()[[LEFT_SHOULDER, RIGHT_SHOULDER]], cam)
        assert w / w0 == pytest.approx(math.cos(a), rel=0.005)


def test_open_arms_widen_and_a_side_view_narrows_the_silhouette() -> None:
    cam = Camera.from_hfov()
    side = projected_width_px(Diver((5.0, 0.0, 0.0), math.pi, drift=None).silhouette_ned(), cam)
    arms_open = Diver((5.0, 0.0, 0.0), math.pi, drift=None, posture="arms_open")
    side_on = Diver((5.0, 0.0, 0.0), math.pi / 2, drift=None)
    assert projected_width_px(arms_open.silhouette_ned(), cam) > 2.5 * side
    assert projected_width_px(side_on.silhouette_ned(), cam) < 0.7 * side


def test_scuba_gear_widens_the_silhouette_but_not_the_shoulders() -> None:
    cam = Camera.from_hfov()
    plain = Diver((5.0, 0.0, 0.0), math.pi, drift=None)
    gear = Diver((5.0, 0.0, 0.0), math.pi, drift=None, scuba=True)
    assert (
        projected_width_px(gear.silhouette_ned(), cam)
        > projected_width_px(plain.silhouette_ned(), cam) + cam.focal_length_px * 0.1 / 5.0
    )
    assert shoulder_gap_m(gear) == pytest.approx(shoulder_gap_m(plain))
    assert np.array_equal(gear.keypoints_ned(), plain.keypoints_ned())


def test_finning_moves_the_legs_but_nothing_above_the_hips() -> None:
    diver = Diver(drift=None, posture="finning")
    upper = [KEYPOINT_INDEX[n] for n in KEYPOINT_NAMES[:10]]
    ankle = KEYPOINT_INDEX["left_ankle"]
    diver.update(0.0)
    first = diver.keypoints_ned().copy()
    diver.update(0.3)
    later = diver.keypoints_ned()
    assert np.array_equal(first[upper], later[upper])
    assert abs(later[ankle, 0] - first[ankle, 0]) > 0.1
    hip = KEYPOINT_INDEX["left_hip"]  # legs swing rigidly about the hip
    assert np.linalg.norm(later[ankle] - later[hip]) == pytest.approx(
        np.linalg.norm(first[ankle] - first[hip])
    )
    still = Diver(drift=None)
    still.update(0.3)
    assert np.array_equal(still.keypoints_ned(), Diver(drift=None).keypoints_ned())


def test_a_script_hovers_turns_and_swims_on_schedule() -> None:
    script = (
        Hover(2.0),
        TurnTo(math.pi / 2, rate_rad_s=math.radians(30.0)),
        SwimTo(((0.0, 3.0, 2.0),), speed_m_s=0.5),
        Hover(posture="arms_open"),
    )
    diver = Diver((0.0, 0.0, 2.0), 0.0, drift=None, script=script)
    diver.update(1.0)
    assert diver.position_ned == pytest.approx([0.0, 0.0, 2.0]) and diver.heading_rad == 0.0
    diver.update(3.5)  # halfway through a 3 s turn
    assert diver.heading_rad == pytest.approx(math.pi / 4)
    diver.update(5.0 + 3.0)  # 3 s into a 6 s swim (the turn already faces east)
    assert diver.position_ned == pytest.approx([0.0, 1.5, 2.0])
    assert str(diver.posture) == "finning"
    assert diver.script_duration_s == math.inf  # the last Hover never ends
    assert Diver(drift=None, script=script[:3]).script_duration_s == pytest.approx(11.0)
    diver.update(20.0)
    assert diver.position_ned == pytest.approx([0.0, 3.0, 2.0])
    assert str(diver.posture) == "arms_open"
    assert diver.heading_rad == pytest.approx(math.pi / 2)


def test_swimming_turns_to_face_each_leg_first() -> None:
    diver = Diver((0.0, 0.0, 1.0), 0.0, drift=None, script=(SwimTo(((-2.0, 0.0, 1.0),)),))
    # A 180 degree turn at 30 deg/s (6 s), then 2 m at 0.3 m/s.
    diver.update(6.0)
    assert abs(diver.heading_rad) == pytest.approx(math.pi)
    assert diver.position_ned == pytest.approx([0.0, 0.0, 1.0])
    assert diver.script_duration_s == pytest.approx(6.0 + 2.0 / 0.3)


def test_drift_is_small_bounded_and_reproducible() -> None:
    drift = DriftParams(step_s=0.5)  # a coarse internal step keeps this long run quick
    runs = []
    for seed in (5, 5, 6):
        diver = Diver((0.0, 0.0, 2.0), 0.0, drift=drift)
        diver.reset(np.random.default_rng(seed))
        track = []
        for k in range(3000):
            diver.update(k * 1.0)
            track.append([*diver.position_ned, diver.heading_rad])
        runs.append(np.array(track))
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], runs[2])
    offsets = runs[0] - [0.0, 0.0, 2.0, 0.0]
    sigmas = np.array([*drift.position_sigma_m, drift.heading_sigma_rad])
    assert (np.abs(offsets) <= 3.0 * sigmas + 1e-12).all()
    # Stationary spread ~ sigma (about 375 correlation times: a loose statistical band).
    assert offsets.std(axis=0) == pytest.approx(sigmas, rel=0.3)


def test_drift_is_smooth_between_its_steps() -> None:
    diver = Diver(drift=DriftParams())
    diver.reset(np.random.default_rng(0))
    steps = []
    last = diver.position_ned
    for k in range(1, 400):
        diver.update(k * 0.01)
        now = diver.position_ned
        steps.append(float(np.linalg.norm(now - last)))
        last = now
    assert max(steps) < 0.01  # no jumps: under 1 m/s


def test_time_going_backwards_is_an_input_error() -> None:
    diver = Diver(drift=None)
    diver.update(2.0)
    with pytest.raises(InputError, match="backwards"):
        diver.update(1.0)


def test_a_drifting_diver_needs_a_generator_before_it_moves() -> None:
    diver = Diver()
    diver.update(1.0)
    with pytest.raises(InputError, match="reset"):
        _ = diver.position_ned


def test_bad_diver_figures_raise_config_errors_naming_them() -> None:
    with pytest.raises(ConfigError, match="shoulder_width_m"):
        Diver(shoulder_width_m=-0.4)
    with pytest.raises(ConfigError, match="posture"):
        Diver(posture="sitting")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="speed_m_s"):
        Diver(script=(SwimTo(((1.0, 0.0, 0.0),), speed_m_s=0.0),))
    with pytest.raises(ConfigError, match="position_ned"):
        Diver((0.0, math.nan, 0.0))
