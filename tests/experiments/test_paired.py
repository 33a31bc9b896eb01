"""McNemar's exact test and the paired bootstrap on constructed outcomes."""

from __future__ import annotations

import pytest
from scipy.stats import binomtest

from adroc.experiments.paired import mcnemar_exact_p, paired_comparison


@pytest.mark.parametrize("b, c", [(0, 0), (0, 1), (3, 0), (5, 5), (2, 9), (12, 4), (40, 21)])
def test_mcnemar_exact_p_is_the_binomial_test_on_the_discordant_pairs(b, c):
    expected = 1.0 if b + c == 0 else binomtest(b, b + c, 0.5).pvalue
    assert mcnemar_exact_p(b, c) == pytest.approx(expected, rel=1e-12)


def test_mcnemar_refuses_a_negative_or_fractional_count():
    with pytest.raises(ValueError, match="b must be a count"):
        mcnemar_exact_p(-1, 2)
    with pytest.raises(ValueError, match="c must be a count"):
        mcnemar_exact_p(1, 2.5)  # type: ignore[arg-type]


def test_paired_comparison_counts_the_discordant_pairs_and_brackets_the_difference():
    # 100 trials: both win 70, only a wins 20, only b wins 5, both lose 5.
    a = [True] * 70 + [True] * 20 + [False] * 5 + [False] * 5
    b = [True] * 70 + [False] * 20 + [True] * 5 + [False] * 5
    c = paired_comparison(a, b, seed=3)
    assert (c.a_only, c.b_only, c.n) == (20, 5, 100)
    assert c.difference == pytest.approx(0.15)
    lo, hi = c.difference_ci95
    assert 0.0 < lo < 0.15 < hi < 0.3
    assert c.p_value == pytest.approx(binomtest(5, 25, 0.5).pvalue)


def test_identical_outcomes_differ_by_nothing():
    a = [True, False, True, True]
    c = paired_comparison(a, a)
    assert c.difference == 0.0 and c.difference_ci95 == (0.0, 0.0) and c.p_value == 1.0


def test_unequal_lengths_are_refused():
    with pytest.raises(ValueError, match="equally long"):
        paired_comparison([True], [True, False])
