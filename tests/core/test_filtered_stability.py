"""The 'filtered' stability policy (issue 15, item 3): a window of time, hysteresis, confidence."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from conftest import H, W, drp_at, frame, shoulders

from adroc import Adroc
from adroc.config import StabilityConfig, load_preset
from adroc.core.stability import FilteredPolicy, MeanErrorPolicy, WindowPolicy
from adroc.errors import ConfigError
from adroc.types import DRP, DRPSource, DRPUncertainty, PDComponents, State

CONFIDENT = DRPUncertainty(1.0, 1.0, 0.005)
CFG = StabilityConfig(policy="filtered", window_s=1.0, samples=5, exit_scale=1.5)


def filtered(t: float, pd: float, unc: DRPUncertainty = CONFIDENT) -> DRP:
    return replace(drp_at(t, pd=pd), uncertainty=unc)


def stable_ever(policy: FilteredPolicy, pds: list[tuple[float, float]]) -> float | None:
    for t, pd in pds:
        policy.add(filtered(t, pd))
        if policy.is_stable(t):
            return t
    return None


def test_an_oscillating_pd_never_concludes_under_the_filtered_policy() -> None:
    pds = [(0.1 * k, 1.0 + 0.3 * math.sin(math.pi * 0.1 * k)) for k in range(300)]  # 0.5 Hz
    assert stable_ever(FilteredPolicy(CFG), pds) is None
    mean = MeanErrorPolicy(StabilityConfig(policy="mean_error", samples=5))
    assert any(mean.add(drp_at(t, pd=pd)) or mean.is_stable(t) for t, pd in pds)  # it passes


def test_a_settled_pd_concludes_after_a_whole_window_of_time() -> None:
    pds = [(0.1 * k, 1.0 + 0.02 * (-1) ** k) for k in range(30)]
    assert stable_ever(FilteredPolicy(CFG), pds) == pytest.approx(1.0)


def test_hysteresis_enters_narrow_and_leaves_wide() -> None:
    policy = FilteredPolicy(CFG)
    # 0.12 is outside the entry band (0.1): never enters
    assert stable_ever(policy, [(0.1 * k, 1.12) for k in range(30)]) is None
    # inside, then 0.13 (inside the exit band 0.15): stays in; stable a window after entry
    seq = [(0.1 * k, 1.05 if k < 33 else 1.13) for k in range(30, 60)]
    assert stable_ever(policy, seq) == pytest.approx(4.0, abs=0.11)
    policy.clear()
    seq = [(0.1 * k, 1.05 if k % 4 else 1.16) for k in range(60, 120)]  # leaves every 0.4 s
    assert stable_ever(policy, seq) is None


def test_no_conclusion_while_the_filter_is_unsure() -> None:
    policy = FilteredPolicy(CFG)
    unsure = DRPUncertainty(1.0, 1.0, 0.2)
    for k in range(30):
        policy.add(filtered(0.1 * k, 1.0, unsure))
        assert not policy.is_stable(0.1 * k)
    policy.add(replace(drp_at(3.0), uncertainty=None))
    assert not policy.is_stable(3.0)


def test_an_uncalibrated_box_pd_restarts_the_window_when_required() -> None:
    cfg = replace(CFG, require_calibrated_box=True)
    box_pd = PDComponents(1.0, 0.0, None, None, box_calibrated=False)
    for make in (FilteredPolicy, WindowPolicy, MeanErrorPolicy):
        policy = make(replace(cfg, policy="window"))
        for k in range(30):
            t = 0.1 * k
            d = replace(filtered(t, 1.0), pd_source=DRPSource.BOX, components=box_pd)
            policy.add(d)
            assert not policy.is_stable(t), make
        cal = replace(box_pd, box_calibrated=True)
        hit = None
        for k in range(30, 60):
            t = 0.1 * k
            policy.add(replace(filtered(t, 1.0), pd_source=DRPSource.BOX, components=cal))
            hit = hit if hit is not None or not policy.is_stable(t) else t
        assert hit is not None, make


def test_the_whole_chain_with_the_filter_never_concludes_on_an_oscillating_diver() -> None:
    base = load_preset("paper").replace(**{
        "filter.kind": "kalman", "state_machine.stability.policy": "filtered"})
    ratio = base.drp.pose_target_ratio
    for amplitude, concludes in ((0.3, False), (0.0, True)):
        adroc = Adroc(base)
        for k in range(300):  # 30 s of 10 Hz pose frames, the diver centred
            t = 0.1 * k
            pd = 1.0 + amplitude * math.sin(math.pi * t)
            half = 0.5 * pd * ratio * W
            adroc.observe(frame(t, poses=[shoulders(W / 2 - half, H / 2, W / 2 + half, H / 2)]), t)
            adroc.step(t)
            if adroc.state is State.CONCLUDE:
                break
        assert (adroc.state is State.CONCLUDE) is concludes


def test_the_filtered_policy_needs_a_filter() -> None:
    with pytest.raises(ConfigError, match='filter.kind = "kalman"'):
        load_preset("paper").replace(**{"state_machine.stability.policy": "filtered"})
    with pytest.raises(ConfigError, match="exit_scale"):
        StabilityConfig(exit_scale=0.5)
