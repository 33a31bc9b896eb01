"""Paired comparison of two configurations on the same trials.

McNemar's exact test on the discordant pairs, and a bootstrap interval of the
difference in success rate (the trials resampled in pairs); docs/sources.md#plus-exp-statistics.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

BOOTSTRAP_RESAMPLES = 10_000


def mcnemar_exact_p(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value for ``b`` and ``c`` discordant pairs.

    Under the null each discordant pair is equally likely to go either way, so
    ``b ~ Binomial(b + c, 1/2)``; the p-value is twice the smaller tail, at most 1.
    """
    for name, v in (("b", b), ("c", c)):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ValueError(f"{name} must be a count >= 0, got {v!r}")
    n = b + c
    if n == 0:
        return 1.0
    k = min(b, c)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2**n
    return float(min(1.0, 2.0 * tail))


@dataclass(frozen=True)
class PairedComparison:
    """``a`` against ``b`` on the same trials (a success is 1)."""

    n: int
    rate_a: float
    rate_b: float
    a_only: int
    """Trials ``a`` won and ``b`` lost (discordant)."""
    b_only: int
    """Trials ``b`` won and ``a`` lost (discordant)."""
    p_value: float
    """McNemar's exact two-sided p-value."""
    difference_ci95: tuple[float, float]
    """Percentile bootstrap 95 % interval of rate_a - rate_b (trials resampled in pairs)."""

    @property
    def difference(self) -> float:
        """rate_a - rate_b."""
        return self.rate_a - self.rate_b


def paired_comparison(a: Sequence[bool], b: Sequence[bool], *, seed: int = 0,
                      resamples: int = BOOTSTRAP_RESAMPLES) -> PairedComparison:
    """Compare the outcomes ``a[i]`` and ``b[i]`` of the same trials ``i``."""
    if len(a) != len(b) or not a:
        raise ValueError(f"need two equally long, non-empty outcome lists, got {len(a)} and "
                         f"{len(b)}")
    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    a_only = int(np.sum((x == 1) & (y == 0)))
    b_only = int(np.sum((x == 0) & (y == 1)))
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(x), size=(resamples, len(x)))
    diffs = (x[idx] - y[idx]).mean(axis=1)
    lo, hi = np.percentile(diffs, [2.5, 97.5])
    return PairedComparison(len(x), float(x.mean()), float(y.mean()), a_only, b_only,
                            mcnemar_exact_p(a_only, b_only), (float(lo), float(hi)))
