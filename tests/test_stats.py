"""Stratified bootstrap intervals, differences and the probability of improvement (report/stats.py)."""

import numpy as np
import pytest

from fagl_bench.report.stats import Attempts, difference, interval, pooled, probability_of_improvement, seed_scores


def seed(successes: int, n: int = 100, adg: float = 1.0) -> Attempts:
    return Attempts(np.arange(n) < successes, np.full(n, adg))


def test_two_seeds_of_50_and_70_in_100_give_the_stratified_normal_interval():
    strata = [seed(50), seed(70)]
    assert pooled("GSR", strata) == pytest.approx(0.6)
    # resampling within seeds: var = (0.5 * 0.5 / 100 + 0.7 * 0.3 / 100) / 4, half width 1.96 sd = 0.066
    half = 1.96 * np.sqrt((0.25 + 0.21) / 100 / 4)
    lo, hi = interval("GSR", strata)
    assert lo == pytest.approx(0.6 - half, abs=0.01) and hi == pytest.approx(0.6 + half, abs=0.01)
    # pooled without strata the interval would be wider: binomial over 200 at 0.6, half width 0.068,
    # and one seed alone of 100 at 0.5 gives 0.098
    assert interval("GSR", [seed(50)])[1] - interval("GSR", [seed(50)])[0] == pytest.approx(2 * 0.098, abs=0.015)


def test_each_seeds_share_is_kept():
    strata = [seed(20, n=20), seed(0, n=20)]  # one seed always succeeds, the other never
    assert interval("GSR", strata) == (0.5, 0.5)
    assert interval("AADG|g=1", [seed(30, n=30, adg=0.8)]) == pytest.approx((0.8, 0.8))


def test_aadg_counts_failures_as_zero_and_f_weighs_them():
    strata = [Attempts(np.array([True, True, False, False]), np.array([1.0, 0.5, 0.9, 0.9]))]
    assert pooled("AADG", strata) == pytest.approx(0.375)
    assert pooled("AADG|g=1", strata) == pytest.approx(0.75)
    assert pooled("F", strata, alpha=0.5) == pytest.approx(0.5 * 0.5 + 0.5 * 0.375)


def test_the_difference_of_a_method_with_itself_straddles_zero_and_a_clear_gap_does_not():
    same = difference("GSR", [seed(50), seed(70)], [seed(50), seed(70)])
    assert same[0] == 0.0 and same[1] < 0 < same[2]
    gap = difference("GSR", [seed(90), seed(85)], [seed(40), seed(45)])
    assert gap[0] == pytest.approx(0.45) and 0.3 < gap[1] < gap[0] < gap[2] < 0.6


def test_probability_of_improvement():
    assert probability_of_improvement([0.5, 0.6, 0.7], [0.5, 0.6, 0.7]) == 0.5
    assert probability_of_improvement([0.8, 0.9, 0.85], [0.3, 0.4, 0.35]) == 1.0
    assert probability_of_improvement([0.6], [0.6, 0.4]) == 0.75  # a tie counts one half
    scores = seed_scores("GSR", [seed(50), seed(70)])
    assert list(scores) == [0.5, 0.7]


def test_learning_curve_bands_are_the_t_interval_of_the_seeds_mean():
    from fagl_bench.report.figures import curve_groups, seed_band

    mean, lo, hi = seed_band([np.zeros(6), np.full(5, 2.0)])  # cut to the shorter run
    assert len(mean) == 5 and np.allclose(mean, 1.0)
    assert np.allclose(hi - mean, 12.706 * np.sqrt(2) / np.sqrt(2), atol=0.01)  # t(0.975, 1) sd / sqrt(n)
    assert np.array_equal(*seed_band([np.arange(3.0)])[:2])  # one seed: no band
    import pandas as pd

    logs = {f"fagl__quick__lite__delta1__parts__seed{k}": pd.DataFrame({"g": [True]}) for k in range(3)}
    logs["vgl__quick__lite__delta1__parts__seed0"] = pd.DataFrame({"g": [False]})
    assert {k: len(v) for k, v in curve_groups(logs).items()} == {
        "fagl__quick__lite__delta1__parts": 3,
        "vgl__quick__lite__delta1__parts": 1,
    }


def test_a_replicate_without_successes_leaves_aadg_given_success_defined_elsewhere():
    rare = [Attempts(np.arange(30) < 1, np.full(30, 0.5)), Attempts(np.arange(30) < 2, np.full(30, 0.9))]
    lo, hi = interval("AADG|g=1", rare)  # many replicates draw no success at all
    assert 0.5 <= lo <= hi <= 0.9 and np.isfinite([lo, hi]).all()
    assert np.isnan(interval("AADG|g=1", [seed(0, n=10)])).all()  # no success anywhere: undefined
    assert probability_of_improvement([0.7, np.nan], [0.5, 0.6]) == 1.0  # the undefined seed has no say
