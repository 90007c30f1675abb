"""Intervals over seeds and scenes, differences and the probability of improvement (report/stats.py)."""

import numpy as np
import pytest

from fagl_bench.report.stats import (
    Attempts,
    difference,
    interval,
    pooled,
    probability_of_improvement,
    scenes,
    seed_scores,
)


def seed(successes: int, n: int = 100, adg: float = 1.0, scenes: int | None = None, number: int = 0) -> Attempts:
    """A seed's attempts, successes first; `scenes` splits them into that many equal scenes."""
    scene = None if scenes is None else np.repeat(np.arange(scenes), n // scenes)
    return Attempts(np.arange(n) < successes, np.full(n, adg), scene, number)


def seeds(*successes: int, n: int = 30, first: int = 0) -> list[Attempts]:
    return [seed(k, n=n, scenes=3, number=first + i) for i, k in enumerate(successes)]


T2, T3, T4, Z = 4.302653, 3.182446, 2.776445, 1.959964  # Student's t(0.975) at 2, 3, 4 df; the normal's


def test_three_seeds_are_the_clusters_with_t_on_two_degrees_of_freedom():
    # seeds at 20, 10 and 15 of 30: mean 0.5, seeds' sd 1/6, standard error (1/6) / sqrt(3)
    lo, hi = interval("GSR", seeds(20, 10, 15))
    half = T2 * (1 / 6) / np.sqrt(3)
    assert (lo, hi) == pytest.approx((0.5 - half, 0.5 + half), abs=1e-6)  # [0.086, 0.914]
    # the same 90 attempts taken as independent would be about 0.5 +- 0.10: the seeds' spread counts
    assert hi - lo > 0.8


def test_seeds_that_all_read_one_keep_the_attempts_agresti_coull_width():
    # 90 of 90: no spread between seeds; two pseudo-failures and two pseudo-successes give
    # p = 92 / 94 and a normal half width 1.96 sqrt(p (1 - p) / 94)
    p = 92 / 94
    assert interval("GSR", seeds(30, 30, 30)) == pytest.approx((1 - Z * np.sqrt(p * (1 - p) / 94), 1.0), abs=1e-6)


def test_one_seed_counts_its_scenes_not_its_attempts():
    # 4 scenes of 5 attempts with 4, 3, 2, 3 successes: GSR 0.6; the scenes' deviations from 0.6 x 5
    # are +1, 0, -1, 0, so var = 4/3 x 2 / 20^2 and t on 3 df
    one = Attempts(np.array([1, 1, 1, 1, 0] + [1, 1, 1, 0, 0] + [1, 1, 0, 0, 0] + [1, 1, 1, 0, 0], bool),
                   np.ones(20), np.repeat(np.arange(4), 5))  # fmt: skip
    half = T3 * np.sqrt(4 / 3 * 2 / 400)
    assert interval("GSR", [one]) == pytest.approx((0.6 - half, 0.6 + half), abs=1e-6)
    # two seeds of 100 attempts, each its own scene: the seed strata leave the scenes' variance
    # (100/99 x (25 + 21) / 200^2) just under the attempts' Agresti-Coull one, p = 122 / 204
    lo, hi = interval("GSR", [seed(50), seed(70, number=1)])
    assert 1.972017 * np.sqrt(100 / 99 * 46) / 200 < Z * np.sqrt(122 / 204 * 82 / 204 / 204)
    half = Z * np.sqrt(122 / 204 * 82 / 204 / 204)
    assert (lo, hi) == pytest.approx((0.6 - half, 0.6 + half), abs=1e-6)
    assert scenes([one]) == 4 and scenes(seeds(1, 2, 3)) == 9


def test_aadg_given_success_is_a_ratio_over_the_seeds_successes():
    # 10 successes a seed, ADG 1.0, 0.5 and 0.75: R = 22.5 / 30; per seed, held ADG minus R x successes
    # is +2.5, -2.5, 0, so var = 3/2 x 12.5 / 30^2
    strata = [seed(10, n=10, adg=v, number=k) for k, v in enumerate((1.0, 0.5, 0.75))]
    lo, hi = interval("AADG|g=1", strata)
    assert lo == pytest.approx(0.75 - T2 * np.sqrt(1.5 * 12.5) / 30, abs=1e-6) and hi == 1.0


def test_aadg_counts_failures_as_zero_and_f_weighs_them():
    strata = [Attempts(np.array([True, True, False, False]), np.array([1.0, 0.5, 0.9, 0.9]))]
    assert pooled("AADG", strata) == pytest.approx(0.375)
    assert pooled("AADG|g=1", strata) == pytest.approx(0.75)
    assert pooled("F", strata, alpha=0.5) == pytest.approx(0.5 * 0.5 + 0.5 * 0.375)


def test_a_difference_pairs_the_seeds_both_sides_hold_and_is_welchs_otherwise():
    x, y = seeds(20, 10, 15), seeds(10, 20, 15)
    # paired: seed differences +1/3, -1/3, 0, sd 1/3, so half width t(2) (1/3) / sqrt(3)
    delta, lo, hi = difference("GSR", x, y)
    assert delta == 0 and (lo, hi) == pytest.approx((-T2 / 3 / np.sqrt(3), T2 / 3 / np.sqrt(3)), abs=1e-6)
    # other seeds on the other side: each side's variance (1/6)^2 / 3, df (2v)^2 / (2 v^2 / 2) = 4
    delta, lo, hi = difference("GSR", x, seeds(10, 20, 15, first=3))
    half = T4 * np.sqrt(2 * (1 / 6) ** 2 / 3)
    assert (lo, hi) == pytest.approx((-half, half), abs=1e-6)


def test_a_steady_gap_between_paired_seeds_keeps_the_attempts_width():
    # every seed 0.1 apart: no spread in the seed differences, so the attempts' Agresti-Coull
    # variances of both sides, added: p = 47 / 94 and 38 / 94
    delta, lo, hi = difference("GSR", seeds(20, 10, 15), seeds(17, 7, 12))
    px, py = 47 / 94, 38 / 94
    half = Z * np.sqrt(px * (1 - px) / 94 + py * (1 - py) / 94)
    assert delta == pytest.approx(0.1) and (lo, hi) == pytest.approx((0.1 - half, 0.1 + half), abs=1e-6)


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


def test_aadg_given_success_without_any_success_is_undefined():
    assert np.isnan(interval("AADG|g=1", [seed(0, n=10)])).all()  # no success anywhere: undefined
    assert probability_of_improvement([0.7, np.nan], [0.5, 0.6]) == 1.0  # the undefined seed has no say


def test_variance_components_split_seeds_scenes_and_attempts():
    from fagl_bench.report.stats import components

    def cell(*scenes_of_seeds):  # each seed a list of scenes, each scene its attempts' g
        return [
            Attempts(np.array([g for scene in seed for g in scene], bool), np.ones(sum(map(len, seed))),
                     np.repeat(np.arange(len(seed)), [len(scene) for scene in seed]), k)
            for k, seed in enumerate(scenes_of_seeds)
        ]  # fmt: skip

    # seeds alike (0.5 each), one seed's scenes all-or-nothing: attempts' within-scene variance
    # (0 + 0 + 0.5 + 0.5) / (8 - 4) = 0.25, scenes' mean square (0.5 + 0.5) / (4 - 2) = 0.5 over an
    # effective size of (8 - 4) / 2 = 2, so the scenes' component (0.5 - 0.25) / 2; no seed spread
    c = components(cell([[1, 1], [0, 0]], [[1, 0], [1, 0]]))
    assert (c.seed, c.scene, c.attempt) == pytest.approx((0.0, 0.125, 0.25))
    assert (c.scenes_per_seed, c.attempts_per_scene) == (2.0, 2.0)
    # one seed always succeeds, the other never: all of it is the seeds' (var of 1 and 0 = 0.5)
    c = components(cell([[1, 1], [1, 1]], [[0, 0], [0, 0]]))
    assert (c.seed, c.scene, c.attempt) == pytest.approx((0.5, 0.0, 0.0))
    # 3 seeds, 1 scene of 30 each: half width t(2) sqrt(0.5 / 3) from the seeds alone
    assert c.half_width(3, 1, 30) == pytest.approx(T2 * np.sqrt(0.5 / 3))
