"""The study (`reproduce`): its plan, skipping what is stored, its estimate, its outputs; and `plot`."""

import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.protocol import execute
from fagl_bench.protocol import jobs as jobs_mod
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.protocol.store import ResultStore
from fagl_bench.registry import resolve_methods
from fagl_bench.report import outputs, study

runner = CliRunner()


def test_the_plan_is_every_method_scenario_and_object_set_plus_the_ablation():
    jobs = study.plan("quick", seeds=1, attempts=30)
    trains = [j for j in jobs if j.kind == "train"]
    evals = [j.config for j in jobs if j.kind == "evaluate"]
    assert sorted({(t.config.method, t.config.delta) for t in trains}) == [
        ("ain", 1.0), ("aspn", 1.0), ("fagl", 0.5), ("fagl", 1.0), ("fagl", 2.0), ("fcgqcnn", 1.0), ("vgl", 1.0),
    ]  # fmt: skip
    fagl = [t.config.method_config for t in trains if t.config.method == "fagl"]
    grid = {(c.inputs, c.feedback, c.angles) for c in fagl if c.delta == 1.0}
    assert grid == {
        ("rgbd", "adg", "channels"), ("rgb", "adg", "channels"), ("rgbd", "binary", "channels"),
        ("rgb", "binary", "channels"), ("rgbd", "adg", "turned"),
    }  # fmt: skip
    assert len(trains) == 5 + 2 + 3 + 1  # every learned method, Table III's deltas, the grid, the angle control
    # seven methods x scenarios x object sets, then Table III, the components and the control on seen workpieces
    assert len(evals) == 7 * 3 * 2 + 2 * 3 + 3 * 3 + 3
    switched = [c for c in evals if c.overrides]  # a tolerance or a component away from FAGL as published
    assert {c.objects for c in switched} == {"seen"} and len(switched) == 2 * 3 + 3 * 3 + 3
    assert len(study.plan("quick", seeds=2)) == 2 * len(jobs)
    # a training precedes the evaluations of its checkpoint
    order = [j.name for j in jobs]
    training, evaluation = "vgl__quick__lite__delta1__parts__seed0", "vgl-lite-quick-d1__single__seen__seed0__local-tol"
    assert order.index(training) < order.index(evaluation)


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    results = tmp_path_factory.mktemp("study")
    for method in ("random", "oracle"):
        for scenario in ("single", "scattered"):
            run_benchmark(EvalConfig.of(method, scenario, attempts=3), results)
    return results


def test_the_study_skips_what_is_stored_and_its_estimate_shrinks(stored, tmp_path):
    jobs = [j for j in study.plan("quick", attempts=3) if j.config.method in ("random", "oracle")]
    done = [j for j in jobs if jobs_mod.job_done(j, stored)]
    assert len(done) == 4 and len(jobs) == 12
    assert jobs_mod.remaining_s(jobs, stored) < jobs_mod.remaining_s(jobs, tmp_path)
    executed = []
    execute.run_study(jobs, stored, evaluate=lambda config: executed.append(config.run_id))
    assert len(executed) == 8 and not {j.name for j in done} & set(executed)


@pytest.mark.parametrize("float32, workers, expected_s", [(False, 1, 20.0), (True, 1, 30.0), (True, 2, 22.5)])
def test_a_trainings_estimate_is_its_cost_a_grasp_and_longer_in_float32(float32, workers, expected_s):
    from types import SimpleNamespace

    from fagl_bench.methods import Cost

    spec = SimpleNamespace(cost=Cost(train_s=2.0, train_one_core_s=3.0, decide_s=0.5, float32_x=1.5))
    training = jobs_mod.Job("train", SimpleNamespace(spec=spec, budget=10))
    # 10 grasps x 2 s alone; x 1.5 in float32; side by side 10 x 3 s x 1.5 shared by 2 workers
    assert training.estimate_s(workers, float32) == pytest.approx(expected_s)
    evaluation = jobs_mod.Job("evaluate", SimpleNamespace(spec=spec, attempts=4, scenario="cluttered"))
    assert evaluation.estimate_s(1, float32) == pytest.approx(4 * (1.0 + 0.5))  # precision does not scale it


def test_the_plan_prices_its_trainings_in_the_precision_this_machine_computes(tmp_path, monkeypatch):
    from fagl_bench.protocol import networks

    monkeypatch.setattr(networks, "STUDIES", tmp_path / "none")  # nothing published: the training runs
    args = ["reproduce", "--method", "fagl", "--no-ablations", "--seeds", "1", "--dry-run", "--results", str(tmp_path)]
    minutes = {}
    for choice in ("always", "never"):  # FAGL_BENCH_BF16: bf16 forced, or float32
        output = runner.invoke(app, args, env={"COLUMNS": "200", "FAGL_BENCH_BF16": choice}).output
        minutes[choice] = int(output.split("about ")[-1].split()[0])
    # FAGL's 900 grasps at 0.51 s (bf16) are 7.65 min of the plan; in float32 2.4 x that, 18.36
    assert minutes["never"] - minutes["always"] in (10, 11)  # 10.7, each side rounded


def test_with_two_workers_the_trainings_run_side_by_side_before_the_evaluations(tmp_path):
    from fagl_bench.protocol.checkpoints import has_checkpoint
    from fagl_bench.protocol.runs import TrainConfig

    trainings = [
        jobs_mod.Job("train", TrainConfig.of(m, "smoke", stage="blocks", grasps=2)) for m in ("aspn", "fcgqcnn")
    ]
    evaluation = jobs_mod.Job("evaluate", EvalConfig.of("random", "single", attempts=1))
    executed, reports = [], []
    jobs = [trainings[0], evaluation, trainings[1]]
    execute.run_study(jobs, tmp_path, Execution(workers=2), lambda what, s: reports.append(what), executed.append)
    assert all(has_checkpoint(tmp_path, t.config) for t in trainings)
    assert executed == [evaluation.config]  # the trainings ran in the pool, not in this process
    assert reports[0] == "training 2 runs, 2 at a time" and sum(r.startswith("trained ") for r in reports) == 2


def test_outputs_are_the_three_tables_and_the_figures(stored):
    folder = outputs.write_outputs(stored, "quick", "lite", seeds=1)
    table = (folder / "table_I.md").read_text()
    assert "| random |" in table and "| oracle |" in table
    names = ("table_II.csv", "table_III.md", "metrics_seen.png", "deg_validation.png", "learning_curves_blocks.png")
    for name in names:
        assert (folder / name).exists(), name


def test_reproduce_dry_run_prints_the_plan_and_estimate(tmp_path, monkeypatch):
    from fagl_bench.protocol import networks

    monkeypatch.setattr(networks, "STUDIES", tmp_path / "none")  # nothing published: every training runs
    args = ["reproduce", "--profile", "quick", "--dry-run", "--results", str(tmp_path)]
    result = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert result.exit_code == 0 and "213 jobs, 213 to run, about" in result.output  # 3 seeds by default
    lines = {line.split()[0]: line.split()[1:] for line in result.output.splitlines() if line.strip()}
    labels = ("vgl-lite-quick-d1", "fagl-lite-quick-d1", "fagl-lite-quick-d1-rgb", "fagl-lite-quick-d1-rgb-binary")
    for label in (*labels, "fagl-lite-quick-d1-turned"):
        assert lines[label][:4] == ["0,", "1,", "2", "3"], label  # seeds 0-2, one training each


def test_plot_draws_every_figure(stored, tmp_path):
    result = runner.invoke(
        app, ["plot", "--results", str(stored), "--out", str(tmp_path), "--method", "oracle", "--scenario", "single"]
    )
    assert result.exit_code == 0, result.output
    names = {p.name for p in tmp_path.iterdir()}
    assert {"metrics_seen.png", "deg_validation_seen.png", "learning_curves_blocks.png"} <= names
    assert any(n.startswith("fig5_oracle_single_") for n in names)
    bad = runner.invoke(app, ["plot", "--kind", "pie", "--results", str(stored)])
    assert bad.exit_code == 1 and "unknown --kind" in bad.output


def test_without_ablations_the_study_is_the_methods_as_published():
    jobs = study.plan("paper", seeds=1, methods=resolve_methods(["vgl", "fagl"]), ablations=False)
    trains = [j.config for j in jobs if j.kind == "train"]
    assert [(t.method, t.delta, t.overrides) for t in trains] == [("fagl", 1.0, ()), ("vgl", 1.0, ())]
    assert len(jobs) == 2 + 2 * 3 * 2  # two trainings, each evaluated on every scenario and object set


def test_outputs_of_a_study_without_successes_or_fagl(tmp_path):
    run_benchmark(EvalConfig.of("random", "cluttered", attempts=1, seed=5), tmp_path)  # one attempt, likely a failure
    rows = ResultStore.open(tmp_path).all_rows()
    rows.loc[:, "g"] = False  # as if nothing succeeded: no DEG validation, no FAGL to compare
    ResultStore.open(tmp_path).write_rows(rows["run_id"].iloc[0], rows.to_dict("records"))
    folder = outputs.write_outputs(tmp_path, "quick", "lite", seeds=6)
    assert (folder / "table_I.md").exists() and (folder / "components.md").exists()
    assert not (folder / "deg_validation.png").exists() and not (folder / "versus_fagl_seen.md").exists()


def test_a_training_whose_evaluations_are_all_stored_is_not_run_again(tmp_path):
    from fagl_bench.registry import method_spec

    jobs = study.plan("smoke", attempts=2, methods=[method_spec("aspn")], ablations=False)
    training, evaluations = jobs[0], jobs[1:]
    assert training.kind == "train" and len(evaluations) == 6
    store = ResultStore.open(tmp_path)
    for job in evaluations[:5]:  # rows carried over from another machine, no checkpoint beside them
        store.write_manifest(job.name, {"run_id": job.name, "complete": True})
    assert not jobs_mod.unneeded(training, jobs, tmp_path)  # one evaluation is still to run: it needs the net
    store.write_manifest(evaluations[5].name, {"run_id": evaluations[5].name, "complete": True})
    assert jobs_mod.unneeded(training, jobs, tmp_path)
    ran = []
    execute.run_study(jobs, tmp_path, evaluate=lambda config: ran.append(config.run_id))
    assert ran == [] and not (tmp_path / "checkpoints" / training.name).exists()


def test_table_iii_tables_every_tolerance_at_the_seeds_they_all_hold(tmp_path):
    # the shipped quick rebuild: delta 1 at seeds 0-2, delta 0.5 and 2 at seed 0 alone; Table III
    # sets delta 1's seed 0 beside them (its seen cluttered GSR 7 of 30), not its three seeds pooled
    from pathlib import Path

    import pandas as pd

    from fagl_bench.report.labels import published
    from fagl_bench.report.tables import stored_rows

    rows = stored_rows(Path(__file__).resolve().parents[1] / "results" / "studies" / "quick")
    subject = rows[(rows["method"] == "fagl") & (rows["objects"] == "seen") & published(rows)]  # as write_outputs
    assert set(subject.loc[subject["delta"] == 1.0, "seed"]) == {0, 1, 2}  # the premise
    outputs._table_iii(tmp_path, subject)
    table = pd.read_csv(tmp_path / "table_III.csv")
    clutter = table[table["scenario"] == "cluttered"].set_index("method")
    assert clutter.loc["fagl-lite-quick-d1", "GSR"] == pytest.approx(7 / 30)
    assert set(table["seeds"]) == {1}


def test_the_component_grid_tables_every_variant_at_the_seeds_they_all_hold(tmp_path):
    # the shipped quick rebuild: FAGL as published at seeds 0-2, its angle-head control at seed 0
    # alone; the grid sets the published FAGL's seed 0 beside it (seen cluttered GSR 7 of 30, where
    # its three seeds pool 22 of 90), as the differences under it do
    from pathlib import Path

    from fagl_bench.report.tables import stored_rows

    rows = stored_rows(Path(__file__).resolve().parents[1] / "results" / "studies" / "quick")
    components = rows[(rows["method"] == "fagl") & (rows["delta"] == 1.0)]
    assert set(components.loc[components["label"] == "fagl-lite-quick-d1-turned", "seed"]) == {0}  # the premise
    template = EvalConfig.of("fagl", "single", profile="quick")
    outputs._components(tmp_path, components, template)
    grid = (tmp_path / "components.md").read_text().split("\n\n")[0]
    published = next(line for line in grid.splitlines() if line.startswith("| fagl-lite-quick-d1 |"))
    cells = [c.strip() for c in published.split("|")]
    assert cells[12].startswith("0.23 [") and cells[16] == "2"  # cluttered GSR 7/30 over seed 0's 2 piles
