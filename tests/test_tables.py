"""Tables from stored rows: seeds, outcomes, the paper's values, the ablation's input."""

import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.protocol.store import ResultStore
from fagl_bench.report.paper import TABLE_I, TABLE_III
from fagl_bench.report.tables import outcomes, summarize

from .test_cli import assert_one_line_error

runner = CliRunner()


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
            "deg_norm": "local-tol",
            "disturbance_mean_mm": [2.0] * n,
        }
    )


def test_cells_pool_seeds_and_carry_n_interval_and_disturbance():
    table = summarize(pd.concat([rows(seed=0, successes=8), rows(seed=1, successes=2)]))
    cell = table.cells[("random", "single")]
    assert cell["GSR"] == pytest.approx(0.5) and cell["n"] == 20 and cell["seeds"] == 2
    assert cell["AADG"] == pytest.approx(0.3) and cell["disturbance_mm"] == pytest.approx(2.0)
    assert cell["GSR_lo"] < 0.5 < cell["GSR_hi"]
    assert cell["success_rule"] == "strict"  # rows stored before the column (docs/design.md#success-rules)


def test_outcome_shares_sum_to_one_and_gsr_stands_beside_them():
    paper = rows(method="oracle", successes=9)
    paper.loc[[0, 1], "outcome"] = "multi_pick"  # the paper's rule: two double picks with g = 1
    shares = outcomes(pd.concat([rows(), paper]))
    assert shares.loc[("oracle", "single"), "success"] == pytest.approx(0.7)
    assert shares.loc[("oracle", "single"), "multi_pick"] == pytest.approx(0.2)
    assert shares.loc[("oracle", "single"), "GSR"] == pytest.approx(0.9)  # 9 of 10 have g = 1
    assert shares.loc[("random", "single"), "GSR"] == pytest.approx(0.5)
    assert shares.drop(columns=["n", "GSR"]).sum(axis=1).to_numpy() == pytest.approx([1.0, 1.0])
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
    s.write_rows("random__single__seen__seed0__local-tol", frame.to_dict("records"))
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
    from fagl_bench.report.labels import ablation_label, paper_label

    assert paper_label("fagl-lite-quick-d1") == "fagl" and paper_label("random") == "random"
    assert paper_label("fagl-lite-quick-d0.5") is None  # a Table III row, not Table I's FAGL
    assert ablation_label("fagl-lite-quick-d2") == "fagl-d2"


def study(successes: dict[str, list[int]], n: int = 30) -> pd.DataFrame:
    """Rows of methods at one seed per entry of their list (fagl's label as the study writes it)."""
    frames = []
    for method, per_seed in successes.items():
        for seed, k in enumerate(per_seed):
            frame = rows(method, seed, n, k)
            frame["label"] = "fagl-lite-quick-d1" if method == "fagl" else method
            frames.append(frame)
    return pd.concat(frames)


def test_versus_calls_a_finding_only_with_three_seeds_and_an_interval_clear_of_zero():
    from fagl_bench.report.versus import compare

    table = compare(study({"fagl": [27, 28, 26], "vgl": [10, 12, 9], "aspn": [27, 28, 26], "ain": [27, 28]}))
    by_peer = table.set_index("peer")
    assert list(by_peer.index) == ["vgl", "ain", "aspn"]  # the paper's order
    assert by_peer.loc["vgl", "GSR verdict"] == "better" and by_peer.loc["vgl", "P(GSR)"] == 1.0
    assert by_peer.loc["vgl", "GSR"] == pytest.approx((81 - 31) / 90)
    assert by_peer.loc["aspn", "GSR verdict"] == "within noise" and by_peer.loc["aspn", "P(GSR)"] == 0.5
    assert by_peer.loc["ain", "seeds"] == "3/2"
    worse = compare(study({"fagl": [5, 6, 4], "vgl": [25, 26, 24]})).iloc[0]
    assert worse["GSR verdict"] == "worse" and worse["P(GSR)"] == 0.0
    few = compare(study({"fagl": [27], "vgl": [5]})).iloc[0]
    assert few["GSR verdict"] == "better? (1 seed)"


def test_table_versus(tmp_path):
    s = ResultStore.open(tmp_path)
    frame = study({"fagl": [27, 28, 26], "random": [10, 12, 9]})
    for label, group in frame.groupby("label"):
        s.write_rows(f"{label}__single__seen__seedN__union", group.to_dict("records"))
    md = runner.invoke(app, ["table", "--results", str(tmp_path), "--versus", "fagl", "--format", "markdown"])
    assert md.exit_code == 0, md.output
    assert "| random | single | 3/3 | 90/90 | +0.56 [" in md.output and "(1.00) better" in md.output
    wrong = runner.invoke(app, ["table", "--results", str(tmp_path), "--versus", "vgl"])
    assert_one_line_error(wrong, "no stored run of it")


def test_component_rows_are_no_peer_and_other_normalizations_never_pool():
    from fagl_bench.report.versus import compare

    frame = study({"fagl": [27, 28, 26], "random": [10, 12, 9]})
    frame["inputs"] = ["rgbd" if m == "fagl" else "" for m in frame["method"]]
    frame["feedback_kind"] = ["adg" if m == "fagl" else "" for m in frame["method"]]
    ablated = study({"fagl": [5, 6, 4]}).assign(label="fagl-lite-quick-d1-rgb", inputs="rgb", feedback_kind="adg")
    other_norm = study({"random": [30, 30, 30]}).assign(deg_norm="union")
    frame = pd.concat([frame.assign(deg_norm="local-tol"), ablated.assign(deg_norm="local-tol"), other_norm])
    table = compare(frame)
    assert list(table["peer"]) == ["random"]  # neither the ablated FAGL nor the union rows are peers
    assert table.iloc[0]["GSR"] == pytest.approx((81 - 31) / 90)
    cells = summarize(frame).cells
    assert cells[("random", "single")]["GSR"] == pytest.approx(31 / 90)
    assert cells[("random (union)", "single")]["GSR"] == 1.0


def test_the_table_iii_key_of_a_label_keeps_what_follows_the_tolerance():
    from fagl_bench.report.labels import ablation_label

    assert ablation_label("fagl-lite-quick-d0.5") == "fagl-d0.5"
    assert ablation_label("fagl-lite-quick-d2-workspace") == "fagl-d2-workspace"
    assert ablation_label("fagl-lite-quick-d1-dqn.lr=0.0003") == "fagl-d1-dqn.lr=0.0003"  # not at 'dqn'


def test_a_label_whose_learned_runs_computed_in_two_precisions_is_noted_on_stderr(tmp_path):
    s = ResultStore.open(tmp_path)
    for seed, (fagl, oracle) in enumerate([("bf16", "bf16"), ("float32", "float32"), ("bf16", "float32")]):
        for method, precision, net in (("fagl", fagl, "lite"), ("oracle", oracle, ""), ("ain", "bf16", "lite")):
            run = f"{method}__single__seen__seed{seed}"
            s.write_rows(run, rows(method, seed).assign(run_id=run, net=net).to_dict("records"))
            s.write_manifest(run, {"run_id": run, "precision": precision})
    result = runner.invoke(app, ["table", "--results", str(tmp_path), "--format", "csv"])
    assert result.exit_code == 0, result.output
    notes = [line for line in result.stderr.splitlines() if line.startswith("note:")]
    # fagl: seeds 0 and 2 in bf16, seed 1 in float32; the oracle has no net, ain one precision
    assert notes == [
        "note: fagl pools runs computed in bf16 (2 runs) and float32 (1 runs): equally valid draws "
        "(docs/design.md#bf16-precision); FAGL_BENCH_BF16 keeps a study in one precision"
    ]
    assert "note:" not in result.stdout  # the CSV stays clean


def test_the_reproduction_table_sets_the_papers_cells_inside_or_outside_our_intervals():
    import numpy as np

    from fagl_bench.report.reproduction import reproduction

    def seed_rows(label, method, seed, successes, scenario="cluttered"):
        g = np.arange(30) < successes
        return pd.DataFrame({
            "label": label, "method": method, "objects": "seen", "scenario": scenario, "seed": seed,
            "scene_seed": 1000000 + 10000 * seed + np.arange(30) // 15, "g": g, "adg": np.where(g, 0.5, 0.0),
            "deg_hw": np.where(g, 0.1, np.nan), "deg_norm": "local-tol", "success_rule": "paper",
        })  # fmt: skip

    fagl = [seed_rows("fagl-lite-paper-d1-paper", "fagl", k, n) for k, n in enumerate((20, 10, 15))]
    others = [seed_rows("oracle", "oracle", 0, 30), seed_rows("fagl-lite-paper-d0.5-paper", "fagl", 0, 30)]
    table = reproduction(pd.concat([*fagl, *others], ignore_index=True))
    assert len(table) == 1  # the reference and the Table III delta are not in the paper's Tables I-II
    r = table.iloc[0]
    assert (r["seeds"], r["scenes"], r["n"], r["rule"]) == (3, 6, 90, "paper")
    t2 = 4.302653  # Student's t(0.975) on 2 df: 3 seeds
    # GSR: seeds 2/3, 1/3, 1/2, sd 1/6; the paper's 0.82 (FAGL, seen clutter) lies inside
    assert (r["GSR"], r["GSR_lo"], r["GSR_hi"]) == pytest.approx((0.5, 0.5 - t2 / 6 / 3**0.5, 0.5 + t2 / 6 / 3**0.5))
    assert r["paper GSR"] == 0.82 and r["GSR inside"]
    # AADG at ADG 0.5 a success: seeds 1/3, 1/6, 1/4, sd 1/12; the paper's 0.56 lies above
    assert (r["AADG"], r["AADG_hi"]) == pytest.approx((0.25, 0.25 + t2 / 12 / 3**0.5)) and not r["AADG inside"]
    # Eq. 1 literally: ADG 1 - 0.1 a success, seeds 0.6, 0.3, 0.45, sd 0.15; 0.56 inside
    assert (r["AADG (Eq. 1)"], r["AADG (Eq. 1)_lo"]) == pytest.approx((0.45, 0.45 - t2 * 0.15 / 3**0.5))
    assert r["AADG (Eq. 1) inside"]


def test_table_by_reproduction_reads_a_committed_study():
    import io
    from pathlib import Path

    study = Path(__file__).resolve().parents[1] / "results" / "studies" / "paper-setting"
    result = CliRunner().invoke(app, ["table", "--by", "reproduction", "--results", str(study), "--format", "csv"])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(io.StringIO(result.output))
    fcgqcnn = table[table["method"] == "fcgqcnn-lite-paper-d1-paper"]
    assert len(fcgqcnn) == 6 and set(fcgqcnn["rule"]) == {"paper"}  # seen and unseen, three scenarios
    # the paper's FC-GQ-CNN GSR, Table I then Table II (single, scattered, cluttered)
    assert list(fcgqcnn["paper GSR"]) == [0.95, 0.88, 0.81, 0.94, 0.83, 0.75]
    assert list(fcgqcnn["objects"]) == ["seen"] * 3 + ["unseen"] * 3
