"""The 95 % interval covers (report/stats.py): synthetic cells with known seed, scene and attempt
variance (tests/helpers.synthetic_cell), drawn many times. Run with -s to see both coverages."""

import numpy as np
import pytest

from fagl_bench.report.stats import difference, interval, pooled
from tests.helpers import synthetic_cell

DRAWS = 1000  # Monte Carlo standard error of a coverage near 0.95: 0.007
# (mean GSR, seed concentration, scene concentration, scenes a seed): seeds whose rates spread by
# sd 0.09 to 0.19 (AIN's seen clutter at the paper's budget read 0.47, 0.20, 0.67), clutter's 1-3
# scenes a seed and scattered's 8-16, and one cell with almost no variance above the attempts
SETTINGS = [
    (0.5, 8, 4, (1, 2, 3)),
    (0.5, 8, 4, (8, 12, 16)),
    (0.7, 20, 10, (1, 2, 3)),
    (0.3, 5, 4, (1, 2, 3)),
    (0.9, 20, 10, (8, 16)),
    (0.5, 1000, 1000, (1, 2, 3)),
]


def attempts_within_seeds(strata):
    """The interval stats.py gave before issue 39, in its normal form: attempts resampled within
    each seed, so var = sum over seeds of (n_s / N)^2 p_s (1 - p_s) / n_s."""
    n = sum(len(s) for s in strata)
    var = sum((len(s) / n) ** 2 * s.g.mean() * (1 - s.g.mean()) / len(s) for s in strata)
    value = pooled("GSR", strata)
    return value - 1.96 * np.sqrt(var), value + 1.96 * np.sqrt(var)


def coverages(setting, seeds=3):
    mean, seed_k, scene_k, scenes = setting
    rng = np.random.default_rng(39)
    new = old = 0
    for _ in range(DRAWS):
        strata, _ = synthetic_cell(rng, seeds, mean, seed_k, scene_k, scenes)
        lo, hi = interval("GSR", strata)
        new += lo <= mean <= hi
        lo, hi = attempts_within_seeds(strata)
        old += lo <= mean <= hi
    return new / DRAWS, old / DRAWS


@pytest.fixture(scope="module")
def measured():
    return {setting: coverages(setting) for setting in SETTINGS}


def test_the_methods_interval_at_three_seeds_covers_and_the_earlier_one_did_not(measured):
    for setting, (new, old) in measured.items():
        print(f"3 seeds, {setting}: coverage {new:.3f} (attempts within seeds: {old:.3f})")
    new = np.array([v[0] for v in measured.values()])
    old = np.array([v[1] for v in measured.values()])
    # stated tolerance: every setting within [0.88, 0.99] (t on 2 df is exact only for normal seed
    # rates; the skewed 0.3 setting reads about 0.91, the one without seed variance about 0.98,
    # where the attempts' floor governs), the mean over settings within 0.02 of 0.95
    assert ((new >= 0.88) & (new <= 0.99)).all() and abs(new.mean() - 0.95) <= 0.02
    # the earlier interval held the seeds fixed: it under-covers wherever the trainings differ
    assert (old[:-1] < 0.80).all() and old[-1] > 0.90


def test_a_difference_of_two_alike_methods_covers_zero():
    rng = np.random.default_rng(40)
    covered = 0
    for _ in range(DRAWS):
        x, _ = synthetic_cell(rng, 3, 0.5, 8, 4, (1, 2, 3))
        y, _ = synthetic_cell(rng, 3, 0.5, 8, 4, (1, 2, 3))
        _, lo, hi = difference("GSR", x, y)
        covered += lo <= 0 <= hi
    print(f"difference of alike methods, 3 seeds a side: coverage of 0 {covered / DRAWS:.3f}")
    assert 0.93 <= covered / DRAWS <= 0.97


def test_one_seeds_interval_covers_its_own_network_when_it_has_scenes_enough():
    rng = np.random.default_rng(41)
    covered = {(8, 12, 16): 0, (1, 2, 3): 0}
    for scenes in covered:
        for _ in range(DRAWS):
            strata, thetas = synthetic_cell(rng, 1, 0.5, 8, 4, scenes)
            lo, hi = interval("GSR", strata)
            covered[scenes] += lo <= thetas[0] <= hi
    print(f"one seed, its own network's rate: coverage {covered[(8, 12, 16)] / DRAWS:.3f} over 8-16 scenes,")
    print(f"  {covered[(1, 2, 3)] / DRAWS:.3f} over 1-3 scenes (a pile or three cannot show the scenes' spread)")
    assert 0.90 <= covered[(8, 12, 16)] / DRAWS <= 0.97
    assert covered[(1, 2, 3)] / DRAWS < 0.85


def test_the_variance_components_come_back_from_cells_that_have_them():
    from fagl_bench.report.stats import components

    # seed rate ~ Beta(4, 4): variance 0.25 / 9; scene rate ~ Beta with mean theta and
    # concentration 4: variance E[theta (1 - theta)] / 5; the attempts' Bernoulli variance the rest
    rng = np.random.default_rng(42)
    estimates = np.mean(
        [
            (c.seed, c.scene, c.attempt)
            for c in (components(synthetic_cell(rng, 3, 0.5, 8, 4, (8, 12, 16))[0]) for _ in range(DRAWS))
        ],
        axis=0,
    )
    seed = 0.25 / 9
    scene = (0.25 - seed) / 5
    assert estimates == pytest.approx((seed, scene, 0.25 - seed - scene), rel=0.12)
