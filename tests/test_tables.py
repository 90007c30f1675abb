"""Tables from stored rows: bootstrap intervals, seeds, outcomes, the paper's values, the ablation's input."""

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.bench.paper import TABLE_I, TABLE_III
from fagl_bench.bench.store import ResultStore
from fagl_bench.bench.tables import bootstrap_ci, outcomes, summarize
from fagl_bench.cli import app

from .test_cli import assert_one_line_error

runner = CliRunner()


def test_bootstrap_interval_of_a_known_sample():
    g = np.array([True] * 50 + [False] * 50)  # GSR 0.5 over 100: the binomial interval is 0.5 +- 0.098
    a = np.ones(100)
    ci = bootstrap_ci(g, a, np.zeros(100), replicates=4000)
    lo, hi = ci["GSR"]
    assert lo == pytest.approx(0.40, abs=0.015) and hi == pytest.approx(0.60, abs=0.015)
    assert ci["AADG"] == ci["GSR"]  # ADG 1 on every success
    assert ci["F"][0] == pytest.approx(lo, abs=1e-9)
    sure = bootstrap_ci(np.ones(30, bool), np.full(30, 0.8), np.zeros(30))
    assert sure["GSR"] == (1.0, 1.0) and sure["AADG"] == pytest.approx((0.8, 0.8))


def test_the_interval_keeps_each_seeds_share():
    # seed 0 always succeeds, seed 1 never: resampling within seeds keeps GSR at exactly 0.5
    g = np.array([True] * 20 + [False] * 20)
    ci = bootstrap_ci(g, np.ones(40), np.array([0] * 20 + [1] * 20))
    assert ci["GSR"] == (0.5, 0.5)


def rows(method="random", seed=0, n=10, successes=5, scenario="single"):
    return pd.DataFrame(
        {
            "label": method,
            "method": method,
            "scenario": scenario,
            "objects": "seen",
            "seed": seed,
            "g": [True] * successes + [False] * (n - successes),
            "adg": [0.6] * n,
            "outcome": ["success"] * successes + ["collision"] * (n - successes),
            "deg_norm": "union",
            "disturbance_mean_mm": [2.0] * n,
        }
    )


def test_cells_pool_seeds_and_carry_n_interval_and_disturbance():
    table = summarize(pd.concat([rows(seed=0, successes=8), rows(seed=1, successes=2)]))
    cell = table.cells[("random", "single")]
    assert cell["GSR"] == pytest.approx(0.5) and cell["n"] == 20 and cell["seeds"] == 2
    assert cell["AADG"] == pytest.approx(0.3) and cell["disturbance_mm"] == pytest.approx(2.0)
    assert cell["GSR_lo"] < 0.5 < cell["GSR_hi"]


def test_outcome_shares_sum_to_one():
    shares = outcomes(pd.concat([rows(), rows(method="oracle", successes=9)]))
    assert shares.loc[("oracle", "single"), "success"] == pytest.approx(0.9)
    assert shares.drop(columns="n").sum(axis=1).to_numpy() == pytest.approx([1.0, 1.0])
    assert list(shares.index.get_level_values(0)) == ["random", "oracle"]  # the paper's order, references last


def test_paper_tables_are_the_printed_values():
    assert TABLE_I[("fagl", "cluttered")] == {"GSR": 0.82, "AADG": 0.56, "F": 0.69}
    assert TABLE_III[("fagl-d0.5", "single")] == {"GSR": 0.93, "AADG": 0.66, "F": 0.80}
    for cell in TABLE_I.values():  # F = 0.5 GSR + 0.5 AADG, to the printed rounding
        assert cell["F"] == pytest.approx((cell["GSR"] + cell["AADG"]) / 2, abs=0.011)


@pytest.fixture
def store(tmp_path):
    s = ResultStore.open(tmp_path)
    frame = pd.concat([rows(seed=0), rows(seed=1, successes=9)])
    s.write_rows("random__single__seen__seed0__union", frame.to_dict("records"))
    return tmp_path


def test_table_options(store):
    md = runner.invoke(app, ["table", "--results", str(store), "--format", "markdown", "--paper"])
    assert md.exit_code == 0 and "0.70 [" in md.output  # 14 of 20 with its interval
    one = runner.invoke(app, ["table", "--results", str(store), "--format", "csv", "--seeds", "1"])
    frame = pd.read_csv(__import__("io").StringIO(one.output))
    assert frame.loc[0, "GSR"] == pytest.approx(0.5) and frame.loc[0, "n"] == 10
    by = runner.invoke(app, ["table", "--results", str(store), "--by", "outcome", "--format", "csv"])
    assert by.exit_code == 0 and "collision" in by.output
    assert_one_line_error(runner.invoke(app, ["table", "--results", str(store), "--by", "part"]), "unknown --by")


@pytest.mark.parametrize("value,fragment", [("-1", "got -1"), ("0", "got 0"), ("x", "got 'x'"), ("nan", "got nan")])
def test_ablate_refuses_bad_deltas_before_anything_runs(tmp_path, value, fragment):
    result = runner.invoke(app, ["ablate", "--delta", value, "--results", str(tmp_path / "r")])
    assert_one_line_error(result, fragment)
    assert not (tmp_path / "r").exists()


def test_paper_rows_belong_to_their_table():
    from fagl_bench.bench.tables import ablation_label, paper_label

    assert paper_label("fagl-lite-quick-d1") == "fagl" and paper_label("random") == "random"
    assert paper_label("fagl-lite-quick-d0.5") is None  # a Table III row, not Table I's FAGL
    assert ablation_label("fagl-lite-quick-d2") == "fagl-d2"
