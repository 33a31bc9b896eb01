"""Several divers in the simulator: the crowd env, occlusion, the others' outputs, ownership."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from adroc.errors import ConfigError
from adroc.sim.crowd_env import CrowdEnv, make_env, other_start
from adroc.sim.env import DiverApproachEnv
from adroc.sim.perception.crowd import MIN_VISIBLE_FRACTION, visible_part
from adroc.sim.scenario import DiverSpec, Scenario
from adroc.types import Command, PerceptionFrame


def _crosser() -> DiverSpec:
    """Swims east to west 3 m from the vehicle's start, across the line to the target."""
    return DiverSpec(bearing_deg=math.degrees(math.atan2(1.5, 3.0)), range_m=math.hypot(3.0, 1.5),
                     motion="cross", heading_deg=-90.0, speed_m_s=0.5, cross_m=3.0)


def _frames(env: DiverApproachEnv, until_s: float, seed: int = 3) -> list[PerceptionFrame]:
    obs, _ = env.reset(seed=seed)
    frames = list(obs.frames)
    t = 0.0
    while t < until_s:
        t, arrived = env.advance(Command.zero())
        frames += arrived
    return frames


def test_visible_part_of_a_half_covered_box() -> None:
    frac, vis = visible_part((0.0, 0.0, 100.0, 100.0), [(50.0, -10.0, 200.0, 200.0)])
    assert frac == pytest.approx(0.5)
    assert vis == pytest.approx((0.0, 0.0, 50.0, 100.0))
    assert visible_part((0.0, 0.0, 10.0, 10.0), [(20.0, 0.0, 30.0, 10.0)]) == (
        1.0, (0.0, 0.0, 10.0, 10.0))
    assert visible_part((0.0, 0.0, 10.0, 10.0), [(-1.0, -1.0, 11.0, 11.0)]) == (0.0, None)


def test_two_divers_crossing_boxes_occlusion_and_owners() -> None:
    scenario = Scenario(distance_m=6.0, diver_motion="static", others=(_crosser(),))
    env = make_env(scenario, truth_in_info=False)
    assert isinstance(env, CrowdEnv)
    frames = _frames(env, 6.5)
    det = [f for f in frames if f.boxes is not None]
    assert len(det) > 60  # 15 Hz for 6.5 s, less drops
    both = hidden = clipped = 0
    for f in det:
        assert f.boxes is not None
        owners = [env.owners.box_owner(f.timestamp_s, b) for b in f.boxes]
        assert None not in owners  # every delivered box has a recorded owner
        target, other = env.scene_at(f.timestamp_s)
        assert other.depth_m < target.depth_m  # the crosser is the nearer one
        assert target.box is not None
        frac, vis = visible_part(target.box, [] if other.box is None else [other.box])
        mine = [b for b, o in zip(f.boxes, owners, strict=True) if o == 0]
        if frac < MIN_VISIBLE_FRACTION:
            assert not mine  # hidden behind the nearer diver: dropped
            hidden += 1
        elif mine and frac < 0.9:
            assert vis is not None
            centre = 0.5 * (mine[0].x_min + mine[0].x_max)
            assert vis[0] - 5.0 <= centre <= vis[2] + 5.0  # the visible part's box
            assert mine[0].x_max - mine[0].x_min < 0.95 * (target.box[2] - target.box[0])
            clipped += 1
        both += 0 in owners and 1 in owners
    assert both > 10 and hidden > 0 and clipped > 0
    assert isinstance(env, CrowdEnv) and 0 < env.hidden_target_boxes <= hidden
    assert env.clipped_target_boxes >= clipped


def test_the_target_is_seen_as_alone_when_nobody_hides_it() -> None:
    side = DiverSpec(bearing_deg=20.0, range_m=8.0, motion="static")
    crowd = CrowdEnv(Scenario(distance_m=6.0, others=(side,)), truth_in_info=False)
    alone = DiverApproachEnv(Scenario(distance_m=6.0), truth_in_info=False)
    with_others = [f for f in _frames(crowd, 3.0) if f.boxes is not None]
    by_time = {f.timestamp_s: f for f in _frames(alone, 3.0) if f.boxes is not None}
    assert len(with_others) == len(by_time) > 20
    seen_other = 0
    for f in with_others:
        assert f.boxes is not None
        ref = by_time[f.timestamp_s].boxes
        mine = [b for b in f.boxes if crowd.owners.box_owner(f.timestamp_s, b) != 1]
        seen_other += len(f.boxes) - len(mine)
        assert tuple(mine) == ref  # the target's boxes and false positives, bit for bit
    assert seen_other > 20


def test_pose_reports_the_most_prominent_pairs(tmp_path: Path) -> None:
    near = DiverSpec(bearing_deg=-15.0, range_m=3.5, motion="static")

    def pairs(pool: str) -> list[int]:
        env = CrowdEnv(Scenario(distance_m=3.0, pool=pool, diver_motion="static",
                                others=(near,)), truth_in_info=False)
        frames = _frames(env, 2.0)
        return [len(f.shoulders) for f in frames if f.shoulders is not None]

    one = pairs("clear")
    assert one and max(one) == 1
    (tmp_path / "p.toml").write_text('base = "clear"\n[pose]\nmax_people = 3\n')
    (tmp_path / "w.toml").write_text(f'base = "clear"\nperception = "{tmp_path / "p.toml"}"\n')
    many = pairs(str(tmp_path / "w.toml"))
    assert max(many) == 2


def test_placement_and_validation() -> None:
    s = Scenario(distance_m=6.0)
    assert other_start(s, DiverSpec(bearing_deg=0.0, range_m=4.0)) == pytest.approx(
        (-2.0, 0.0, s.depth_m))
    assert other_start(s, DiverSpec(bearing_deg=90.0, range_m=2.0))[1] == pytest.approx(2.0)
    assert type(make_env(s)) is DiverApproachEnv  # one diver: the one-diver env itself
    with pytest.raises(ConfigError, match="others.motion"):
        DiverSpec(motion="dance")
    with pytest.raises(ConfigError, match="others.range_m"):
        DiverSpec(range_m=0.0)
    with pytest.raises(ConfigError, match="scenario.others"):
        Scenario(others=("diver",))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="pose.max_people"):
        from adroc.sim.perception.profile import load_perception_profile

        prof = load_perception_profile("clear")
        type(prof.pose)(**{**prof.pose.__dict__, "max_people": 0})


def test_closest_approach_to_every_diver() -> None:
    beside = DiverSpec(bearing_deg=0.0, range_m=3.0, motion="static")  # in front of the target
    env = CrowdEnv(Scenario(distance_m=6.0, diver_motion="static", others=(beside,)),
                   truth_in_info=False)
    env.reset(seed=1)
    env.track_closest_approach(every_steps=5)
    for _ in range(20):
        env.advance(Command(surge=0.5, yaw=0.0, pitch=0.0))
    target_m, other_m = env.closest_approach_each_m
    assert other_m == pytest.approx(env.other_distance_m(0), abs=0.05)
    assert target_m > other_m + 2.5


def test_a_conclusion_on_another_diver_is_a_wrong_target() -> None:
    from adroc.sim.trial_rule import WRONG_TARGET, TrialOutcome, on_target

    good = TrialOutcome(True, None, 7.0, 0)
    assert on_target(good, 0) is good and on_target(good, None) is good
    assert on_target(good, 2) == TrialOutcome(False, WRONG_TARGET, 7.0, 0)
    early = TrialOutcome(False, "early_conclusion", 5.0, 1)
    assert on_target(early, -1).failure == WRONG_TARGET  # a false positive is no target


def test_the_gym_env_has_the_scenarios_other_divers() -> None:
    pytest.importorskip("gymnasium")
    from adroc.sim.gym import DiverApproachGymEnv

    side = DiverSpec(bearing_deg=15.0, range_m=8.0)
    env = DiverApproachGymEnv(Scenario(distance_m=6.0, others=(side,)))
    env.reset(seed=2)
    assert isinstance(env.world, CrowdEnv) and len(env.world.others) == 1
    assert type(DiverApproachGymEnv(Scenario()).world) is DiverApproachEnv
