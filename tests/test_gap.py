"""`table --by gap` (report/gap.py): what explains a cluttered GSR below the paper's, each candidate
one comparison of two settings; expected values worked by hand from the attempts."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fagl_bench.protocol.store import ResultStore


def seed_rows(label, successes, rule, profile="paper", method="fagl", scenario="cluttered", seeds=None, **columns):
    """One seed per entry of `successes` (seeds 0, 1, ... unless given): 30 attempts on two scenes,
    the first `n` succeeding."""
    out = []
    for k, n in enumerate(successes) if seeds is None else zip(seeds, successes):
        g = np.arange(30) < n
        out.append(pd.DataFrame({
            "run_id": f"{label}__{scenario}__seen__seed{k}", "label": label, "method": method,
            "profile": profile, "objects": "seen", "scenario": scenario, "seed": k,
            "scene_seed": 1000000 + 10000 * k + np.arange(30) // 15, "g": g, "adg": np.where(g, 0.5, 0.0),
            "deg_norm": "local-tol", "success_rule": rule, **columns,
        }))  # fmt: skip
    return pd.concat(out, ignore_index=True)


def settings() -> pd.DataFrame:
    return pd.concat([
        seed_rows("fagl-lite-paper-d1-paper", (20, 10, 15), "paper"),  # the paper's setting: 0.5 < 0.82
        seed_rows("fagl-lite-paper-d1-paper^strict", (14, 4, 9), "strict"),  # its networks scored strict: 0.3
        seed_rows("fagl-lite-paper-d1", (6, 6, 6), "strict"),  # trained and scored strict: 0.2
        seed_rows("fagl-lite-quick-d1-paper", (0,), "paper", profile="quick"),  # the quick budget, one seed: 0.0
        seed_rows("oracle-paper", (27,), "paper", profile="", method="oracle"),  # the oracle: 0.9
        seed_rows("ain-lite-paper-d1-paper", (30, 30, 30), "paper", method="ain"),  # above the paper's 0.79
        # none of these is the setting they resemble: another tolerance, a noisy camera (on a
        # rescoring too), another net, the whole workspace, another DEG normalization, another scenario
        seed_rows("fagl-lite-paper-d0.5-paper", (0, 0, 0), "paper"),
        seed_rows("fagl-lite-paper-d1-paper@dex", (0, 0, 0), "paper"),
        seed_rows("fagl-lite-paper-d1-paper^strict@dex", (30, 30, 30), "strict"),
        seed_rows("fagl-paper-paper-d1-paper", (0, 0, 0), "paper", net="paper"),
        seed_rows("fagl-lite-paper-d1-workspace-paper", (0, 0, 0), "paper"),
        seed_rows("fagl-lite-paper-d1-paper", (0, 0, 0), "paper").assign(deg_norm="union"),
        seed_rows("fagl-lite-paper-d1-paper", (0, 0, 0), "paper", scenario="single"),
    ], ignore_index=True)  # fmt: skip


def test_each_candidate_compares_the_two_settings_that_differ_in_it():
    from fagl_bench.report.gap import explain

    table = explain(settings()).set_index("candidate")
    assert set(table["method"]) == {"fagl"}  # AIN reaches the paper's number: nothing to explain
    assert list(table.index) == [
        "at the paper's setting", "the rule at evaluation", "the rule in training", "the budget", "the simulator",
    ]  # fmt: skip
    at = table.loc["at the paper's setting"]
    assert (at["value"], at["seeds"], at["scenes"], at["paper"]) == (pytest.approx(0.5), "3", "6", 0.82)
    # seeds 2/3, 1/3, 1/2 about 0.5: sd 1/6, half width t(2) sd / sqrt(3) = 0.414, so [0.086, 0.914]
    assert (at["lo"], at["hi"]) == pytest.approx((0.5 - 4.302653 / 6 / 3**0.5, 0.5 + 4.302653 / 6 / 3**0.5))
    assert at["reading"] == "the paper's number inside"


def test_the_rule_at_evaluation_pairs_the_same_networks_seed_by_seed():
    from fagl_bench.report.gap import explain

    r = explain(settings()).set_index("candidate").loc["the rule at evaluation"]
    # 0.5 - 0.3; each seed's difference is 6/30 = 0.2, so the paired seed variance is 0 and the
    # interval is the attempts' floor: Agresti-Coull on both sides, 47/94 and 29/94 over 94
    floor = 0.25 / 94 + (29 / 94) * (65 / 94) / 94
    half = 1.959964 * floor**0.5  # 0.1376
    assert (r["value"], r["lo"], r["hi"]) == pytest.approx((0.2, 0.2 - half, 0.2 + half), abs=1e-5)
    assert (r["seeds"], r["scenes"], r["reading"]) == ("3/3", "6/6", "raises GSR")


def test_the_rule_in_training_the_budget_and_the_ceiling():
    from fagl_bench.report.gap import explain

    table = explain(settings()).set_index("candidate")
    training = table.loc["the rule in training"]
    assert training["value"] == pytest.approx(0.1) and training["seeds"] == "3/3"  # 0.3 - 0.2, not 0.2 - 0.3
    budget = table.loc["the budget"]
    assert (budget["value"], budget["seeds"], budget["scenes"]) == (pytest.approx(0.5), "3/1", "6/2")
    # the quick side, one seed reading 0 on both its scenes, has no spread: Welch's df is the paper
    # side's 2, and 0.5 - 0.414 > 0; on one seed of a side that is a direction, not a finding
    assert budget["lo"] == pytest.approx(0.5 - 4.302653 / 6 / 3**0.5)
    assert budget["reading"] == "raises GSR? (a direction: 1 seed)"
    ceiling = table.loc["the simulator"]
    assert (ceiling["value"], ceiling["seeds"], ceiling["kind"]) == (pytest.approx(0.9), "1", "level")
    # one seed, two scenes (15/15 and 12/15): df 1, t 12.7 on a spread of 0.1 -> [0, 1], 0.82 not excluded
    assert ceiling["reading"] == "not shown to allow the paper's number"


def test_a_method_at_the_papers_number_or_above_it_and_the_ceiling_above_it():
    from fagl_bench.report.gap import explain

    rows = pd.concat([
        seed_rows("vgl-lite-paper-d1-paper", (22, 22, 22, 21, 21), "paper", method="vgl"),  # 108/150: the 0.72
        seed_rows("aspn-lite-paper-d1-paper", (3, 3, 3), "paper", method="aspn"),  # 0.1, far below 0.77
        seed_rows("oracle-paper", (30, 30, 30), "paper", profile="", method="oracle"),
    ], ignore_index=True)  # fmt: skip
    table = explain(rows)
    assert set(table["method"]) == {"aspn"}
    at, ceiling = table.iloc[0], table.iloc[-1]
    assert at["reading"] == "the paper's number outside"  # 0.1 with no spread between seeds: [0.04, 0.16]
    assert ceiling["reading"] == "the simulator allows more"  # 1.00, the attempts' floor: [0.97, 1]


def test_a_rescored_network_is_no_row_of_the_papers_tables():
    from fagl_bench.report.gap import setting_label
    from fagl_bench.report.labels import paper_label

    assert setting_label("fagl", ("paper", "strict", "paper")) == "fagl-lite-paper-d1-paper^strict"
    assert setting_label("fagl", ("quick", "paper", "paper")) == "fagl-lite-quick-d1-paper"
    assert paper_label("fagl-lite-paper-d1-paper^strict") is None
    assert paper_label("fagl-lite-paper-d1-paper") == "fagl"


def test_the_reference_studies_join_a_folders_rows_without_replacing_its_own(tmp_path):
    from fagl_bench.report.gap import with_references

    mine = seed_rows("fagl-lite-paper-d1", (3,), "strict")
    theirs = seed_rows("fagl-lite-paper-d1", (25, 25, 20), "strict")  # seed 0 also mine, seeds 1 and 2 not
    store = ResultStore.open(tmp_path / "paper")
    for run, rows in theirs.groupby("run_id"):
        store.write_rows(run, rows.to_dict("records"))
    joined = with_references(mine, tmp_path)
    assert joined.groupby("seed")["g"].sum().to_dict() == {0: 3, 1: 25, 2: 20}  # the folder's seed 0 kept
    assert set(with_references(mine, tmp_path, seeds=2)["seed"]) == {0, 1}  # `table --seeds 2` on both


def test_a_run_two_reference_studies_hold_is_read_from_the_first(tmp_path):
    # `paper-f32` trains seed 0 of `paper` again in float32: its 5 successes stand in for the
    # 25 of `paper`'s run of the same id; `paper`'s seed 1, which the control lacks, still joins
    from fagl_bench.report.gap import with_references

    mine = seed_rows("fagl-lite-paper-d1-paper", (3,), "paper")
    control = seed_rows("fagl-lite-paper-d1", (5,), "strict")
    theirs = seed_rows("fagl-lite-paper-d1", (25, 20), "strict")
    for name, rows in (("paper-f32", control), ("paper", theirs)):
        store = ResultStore.open(tmp_path / name)
        for run, run_rows in rows.groupby("run_id"):
            store.write_rows(run, run_rows.to_dict("records"))
    joined = with_references(mine, tmp_path)
    strict = joined[joined["label"] == "fagl-lite-paper-d1"]
    assert strict.groupby("seed")["g"].sum().to_dict() == {0: 5, 1: 20}
    assert len(strict) == len(control) + len(theirs[theirs["seed"] == 1])  # no run read twice


def test_a_folder_without_the_papers_setting_gets_one_clear_line(tmp_path):
    from typer.testing import CliRunner

    from fagl_bench.cli import app

    store = ResultStore.open(tmp_path)
    quick = seed_rows("fagl-lite-quick-d1-paper", (10,), "paper", profile="quick")  # the paper's rule, not its budget
    store.write_rows(quick["run_id"].iloc[0], quick.to_dict("records"))
    result = CliRunner().invoke(app, ["table", "--by", "gap", "--results", str(tmp_path), "--format", "markdown"])
    assert result.exit_code != 0
    assert "no cluttered rows of a method at the paper's setting" in result.output
    assert "Traceback" not in result.output


def test_a_difference_whose_sides_also_differ_in_precision_is_not_the_candidates_alone():
    from fagl_bench.report.gap import explain

    rows = settings()
    paper_setting = rows["label"] == "fagl-lite-paper-d1-paper"
    same = explain(rows.assign(precision="float32")).set_index("candidate").loc["the rule at evaluation"]
    assert (same["also"], same["reading"]) == ("-", "raises GSR")  # 0.5 - 0.3 separates (above)
    mixed = rows.assign(precision=np.where(paper_setting, "float32", "bf16"))
    r = explain(mixed).set_index("candidate").loc["the rule at evaluation"]
    assert r["also"] == "precision: float32 / bf16"
    assert r["reading"] == "raises GSR, or the precision does"
    assert r["value"] == pytest.approx(0.2)  # the value itself does not move
    unknown = rows.assign(precision=np.where(paper_setting, "float32", None))  # a side records none: say nothing
    assert explain(unknown).set_index("candidate").loc["the rule at evaluation", "also"] == "-"


def test_the_precision_of_each_side_is_read_from_its_runs_manifests(tmp_path):
    from fagl_bench.report.gap import with_references

    mine_rows = seed_rows("fagl-lite-paper-d1-paper^strict", (3,), "strict")
    theirs = seed_rows("fagl-lite-paper-d1", (25, 20), "strict")
    for folder, rows, precision in ((tmp_path / "mine", mine_rows, "float32"), (tmp_path / "paper", theirs, "bf16")):
        store = ResultStore.open(folder)
        for run, run_rows in rows.groupby("run_id"):
            store.write_rows(run, run_rows.to_dict("records"))
            store.write_manifest(run, {"run_id": run, "precision": precision})
    joined = with_references(mine_rows, tmp_path, folder=tmp_path / "mine")
    assert joined.groupby("label")["precision"].unique().map(list).to_dict() == {
        "fagl-lite-paper-d1": ["bf16"], "fagl-lite-paper-d1-paper^strict": ["float32"],
    }  # fmt: skip
