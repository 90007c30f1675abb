import numpy as np
import pytest

from fagl_bench.metrics import aadg, aadg_success, f_score, gsr


def test_metrics_on_a_hand_computed_case():
    g = [True, True, False, True]
    a = [0.8, 0.6, 0.9, 1.0]  # the failure's ADG does not count
    assert gsr(g) == 0.75
    assert aadg(g, a) == pytest.approx((0.8 + 0.6 + 0 + 1.0) / 4)
    assert aadg_success(g, a) == pytest.approx(0.8)
    assert f_score(0.75, 0.6, alpha=0.5) == pytest.approx(0.675)
    assert f_score(0.75, 0.6, alpha=1.0) == 0.75


def test_aadg_never_exceeds_gsr():
    rng = np.random.default_rng(1)
    for _ in range(50):
        g = rng.random(30) < rng.random()
        a = rng.random(30)
        assert aadg(g, a) <= gsr(g) + 1e-12


def test_empty_and_all_failed():
    assert np.isnan(gsr([]))
    assert aadg_success([False, False], [0.5, 0.5]) != aadg_success([False, False], [0.5, 0.5])  # nan
    with pytest.raises(ValueError):
        f_score(0.5, 0.5, alpha=1.5)
