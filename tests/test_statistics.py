"""Paired statistics against independent oracles (exact sign-flip enumeration, hand counts)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from visiwalk.statistics import judge, paired_comparison, saturated, summarise, wilcoxon_p


def test_as_many_wins_as_losses_is_no_improvement_even_when_significant():
    """15 large wins (ranks 16..30) against 15 small losses (ranks 1..15): W = 120, exact p < 0.05."""
    before = [0.0] * 30
    after = [-float(size) for size in range(16, 31)] + [float(size) for size in range(1, 16)]
    comparison = paired_comparison("x", before, after)
    assert (comparison.wins, comparison.losses) == (15, 15) and comparison.p_value < 0.05
    assert not comparison.improves
    assert judge("claim", [comparison])["verdict"] == "does not hold"


def test_the_median_difference_is_after_minus_before():
    comparison = paired_comparison("x", [0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 3.0, 10.0, 20.0])
    assert comparison.median_difference == 3.0  # the mean would be 7.2, before - after -3
    assert paired_comparison("x", [5.0, 1.0, 2.0], [4.0, 1.0, 0.0]).median_difference == -1.0


def test_unpaired_samples_are_rejected():
    for before, after in (([1, 2, 3], [1, 2]), ([[1, 2]], [[1, 2]]), ([], [])):
        with pytest.raises(ValueError, match="paired samples need equal non-empty lengths"):
            paired_comparison("x", before, after)


def test_saturation_is_relative_to_the_cap_and_needs_a_finite_cap():
    # 0.2255 is 5e-4 from the cap 0.225: more than 1e-3 relative (2.25e-4), less than 1e-3 absolute
    assert not saturated([0.2255] * 3, 0.225)
    assert saturated([0.22502] * 3, 0.225)
    assert saturated([225.1] * 3, 225.0)  # 0.1 is within 1e-3 of 225
    assert not saturated([1.0, 2.0, 3.0], float("inf")) and not saturated([], 1.0)


def test_describe_prints_negative_means_like_positive_ones():
    from visiwalk.statistics import describe

    comparison = paired_comparison("drift", [-0.5, -0.6, -0.7], [-0.25, -0.3, -0.35])
    assert describe(comparison, "m") == "drift -0.60 → -0.30 m (better in 0/3, worse in 3, Wilcoxon p = 0.25)"
    small = paired_comparison("rate", [-0.05, -0.06, -0.04], [0.05, 0.04, 0.06])
    assert describe(small) == "rate -0.050 → 0.050 (better in 0/3, worse in 3, Wilcoxon p = 0.25)"


def test_a_worsening_that_is_not_significant_still_lets_the_claim_partly_hold():
    good = paired_comparison("a", [3] * 10, [1] * 10)
    slightly_worse = paired_comparison("c", [1.0, 1.0, 1.0], [1.1, 1.2, 1.3])
    assert slightly_worse.losses == 3 and slightly_worse.p_value == pytest.approx(0.25)
    assert judge("claim", [good, slightly_worse])["verdict"] == "partly holds"


def test_a_claim_without_any_primary_metric_does_not_hold():
    assert judge("claim", [])["verdict"] == "does not hold"


def exact_wilcoxon_two_sided(differences) -> float:
    """Oracle: enumerate every sign assignment of the ranks of |d| (no ties, no zeros)."""
    d = np.asarray(differences, dtype=float)
    ranks = np.argsort(np.argsort(np.abs(d))) + 1
    observed = np.sum(ranks[d > 0])
    total = ranks.sum()
    statistic = min(observed, total - observed)
    extreme = 0
    count = 0
    for signs in itertools.product((0, 1), repeat=len(d)):
        positive = np.sum(ranks[np.array(signs, dtype=bool)])
        extreme += min(positive, total - positive) <= statistic
        count += 1
    return extreme / count


@settings(deadline=None, max_examples=40)
@given(st.lists(st.integers(1, 10_000), min_size=3, max_size=10, unique=True), st.integers(0, 2**16))
def test_wilcoxon_matches_the_exact_enumeration(magnitudes, seed):
    rng = np.random.default_rng(seed)
    differences = np.array(magnitudes, dtype=float) * rng.choice([-1.0, 1.0], len(magnitudes))
    before = rng.normal(size=len(differences))
    assert wilcoxon_p(before, before + differences) == pytest.approx(exact_wilcoxon_two_sided(differences))


def test_all_ties_give_p_one_and_no_winner():
    comparison = paired_comparison("x", [1, 2, 3], [1, 2, 3])
    assert comparison.p_value == 1.0 and comparison.ties == 3
    assert comparison.wins == comparison.losses == 0 and not comparison.improves


def test_wins_losses_ties_and_direction():
    before = [3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3]
    after = [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 4, 3]
    lower = paired_comparison("rotations", before, after)
    assert (lower.wins, lower.losses, lower.ties) == (10, 1, 1)
    assert lower.improves and lower.p_value < 0.01
    assert lower.mean_before == 3.0 and lower.sd_before == 0.0
    assert lower.mean_after == pytest.approx(np.mean(after))
    assert lower.sd_after == pytest.approx(np.std(after, ddof=1))
    higher = paired_comparison("fov", before, after, lower_is_better=False)
    assert (higher.wins, higher.losses) == (1, 10) and not higher.improves


def test_saturation_flag_both_sides():
    assert saturated([0.225] * 11 + [0.2] * 9, 0.225)
    assert not saturated([0.225] * 10 + [0.2] * 10, 0.225)


def test_summarise_ignores_none():
    assert summarise([1.0, None, 3.0]) == {"mean": 2.0, "std": pytest.approx(2 ** 0.5), "min": 1.0,
                                           "max": 3.0, "count": 2}


def test_judge_states_holds_partly_and_not():
    good = paired_comparison("a", [3] * 10, [1] * 10)
    flat = paired_comparison("b", [1] * 10, [1] * 10)
    bad = paired_comparison("c", [1] * 10, [3] * 10)
    assert judge("claim", [good, good])["verdict"] == "holds"
    assert judge("claim", [good, flat])["verdict"] == "partly holds"
    assert judge("claim", [good, bad])["verdict"] == "does not hold"
    sentence = judge("claim", [good])["sentence"]
    assert "3.00 → 1.00" in sentence and "10/10" in sentence and "p = " in sentence

