"""``stability.max_pd_rate_per_s`` (issue 15, moving divers): a PD still sweeping is not stable.

On constructed DRPs: a PD ramping through 1 at 0.8/s (the vehicle still closing) has a
mean error near 0 over the released test's last samples, and every error of a short window inside
the band, so each policy calls it stable; with the rate test it is not, and a PD that has
come to rest at 1 still is.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from conftest import drp_at

from adroc.config import StabilityConfig, load_preset
from adroc.core.stability import make_stability_policy, pd_slope_per_s
from adroc.errors import ConfigError
from adroc.types import DRP, DRPUncertainty

CONFIDENT = DRPUncertainty(1.0, 1.0, 0.005)
POLICIES = ("mean_error", "window", "filtered")


def _drp(t: float, pd: float) -> DRP:
    return replace(drp_at(t, pd=pd), uncertainty=CONFIDENT)


def _first_stable(policy_name: str, max_rate: float, pds: list[tuple[float, float]]
                  ) -> float | None:
    cfg = StabilityConfig(policy=policy_name, samples=4, window_s=0.16,  # type: ignore[arg-type]
                          max_pd_rate_per_s=max_rate)
    policy = make_stability_policy(cfg)
    for t, pd in pds:
        policy.add(_drp(t, pd))
        if policy.is_stable(t):
            return t
    return None


SWEEP = [(0.05 * k, 0.71 + 0.04 * k) for k in range(16)]  # PD 0.71 -> 1.31 at 0.8/s


@pytest.mark.parametrize("policy", POLICIES)
def test_a_pd_sweeping_through_one_passes_without_the_rate_test(policy: str) -> None:
    assert _first_stable(policy, 0.0, SWEEP) is not None


@pytest.mark.parametrize("policy", POLICIES)
def test_a_pd_sweeping_through_one_at_0_8_per_s_is_not_stable_under_max_rate_0_6(
        policy: str) -> None:
    assert _first_stable(policy, 0.6, SWEEP) is None


@pytest.mark.parametrize("policy", POLICIES)
def test_a_pd_at_rest_at_one_is_still_stable_under_max_rate_0_6(policy: str) -> None:
    settled = [(0.05 * k, 1.0 + 0.01 * (-1) ** k) for k in range(20)]  # noise, no trend
    assert _first_stable(policy, 0.6, settled) is not None


def test_a_sweep_that_comes_to_rest_concludes_once_the_judged_samples_are_still() -> None:
    t_rest = SWEEP[7][0]  # PD 0.99 reached at 0.35 s, then held
    pds = SWEEP[:8] + [(t_rest + 0.05 * k, 0.99) for k in range(1, 10)]
    t = _first_stable("mean_error", 0.6, pds)
    # without the test it concludes on the sweep itself; with it, once the last 4
    # samples' slope has fallen under 0.6/s
    assert _first_stable("mean_error", 0.0, pds) == pytest.approx(t_rest)
    assert t is not None and t_rest < t <= t_rest + 0.15 + 1e-9


def test_pd_slope_is_the_least_squares_slope() -> None:
    assert pd_slope_per_s([0.0, 0.1, 0.2, 0.3], [1.0, 1.1, 1.2, 1.3]) == pytest.approx(1.0)
    assert pd_slope_per_s([0.0, 0.1, 0.2], [1.0, 0.9, 0.8]) == pytest.approx(-1.0)
    assert pd_slope_per_s([0.0, 0.1, 0.2], [1.0, 1.3, 1.0]) == pytest.approx(0.0)
    assert pd_slope_per_s([0.5], [1.0]) == 0.0
    assert pd_slope_per_s([0.5, 0.5], [1.0, 2.0]) == 0.0  # no time between them


@pytest.mark.parametrize("value", [-0.1, float("nan"), float("inf")])
def test_a_bad_max_pd_rate_is_refused(value: float) -> None:
    with pytest.raises(ConfigError, match="state_machine.stability.max_pd_rate_per_s"):
        StabilityConfig(max_pd_rate_per_s=value)


def test_the_rate_test_is_off_in_paper_and_released_code() -> None:
    for name in ("paper", "released-code"):
        assert load_preset(name).state_machine.stability.max_pd_rate_per_s == 0.0
