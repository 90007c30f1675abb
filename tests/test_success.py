"""The two success rules (`--success strict|paper`, docs/design.md#success-rules): a double pick fails under
strict and succeeds under the paper's finger-distance check, and the rule names every run it sets."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.config import RssConfig
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.quality import FeedbackConfig
from fagl_bench.report import outputs
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor, succeeded
from fagl_bench.types import Grasp
from tests.helpers import feedback_by_hand

from .test_cli import assert_one_line_error


def double_pick(world, camera, rule: str, second: str = "cube"):
    """A 60 x 30 x 30 mm cuboid (long along x) and a 40 mm cube (or a second cuboid) side by side
    along y, touching; the jaws (85 mm open) close along y across both (70 or 60 mm), 6 mm off
    their seam into the second."""
    blocks = load_object_set("blocks")
    executor = RestorativeExecutor(world, camera, config=RssConfig(success=rule))
    world.reset()
    bodies = {}
    for key, name, y in (("first", "cuboid", 0.0151), ("second", second, -0.0201 if second == "cube" else -0.0151)):
        kind = blocks.kind(name)
        bodies[key] = world.add_part(kind, (0.0, y, -kind.bounds_m[0][2] + 0.0005), (0.0, 0.0, 0.0, 1.0))
    world.settle()
    executor.attach()
    before = executor.observe()
    # fingertips 22 mm below the cuboid's 30 mm top, as grasp_at_pixel would put them there
    attempt = executor.execute(Grasp(0.0, -0.006, 0.008, np.pi / 2), before).attempt
    return attempt, bodies


def test_a_double_pick_fails_strict_and_succeeds_under_the_papers_rule(world, camera):
    strict, bodies = double_pick(world, camera, "strict")
    assert strict.outcome == "multi_pick" and not strict.g and not strict.carried_out
    assert set(world.parts) == set(bodies.values())  # nothing leaves the scene
    assert FeedbackConfig().label(strict).feedback == 0.0  # Eq. 9 with g = 0
    assert len(strict.disturbance.moved_mm) == 2 and min(strict.disturbance.moved_mm) > 1.0  # both were lifted

    paper, bodies = double_pick(world, camera, "paper")
    assert paper.outcome == "multi_pick" and paper.g
    label = FeedbackConfig().label(paper)
    p = paper.deg.value(FeedbackConfig().deg_norm)  # the grasped part's disturbance, measured
    assert 0 < p < 0.75 and label.feedback == pytest.approx(feedback_by_hand(True, p))  # Eq. 9 with g = 1
    # the grasped part is the one nearest the grasp (the cube's centre 14 mm away, the cuboid's
    # 21 mm, though the cuboid was added first): only the cuboid's motion counts, and the cube
    # leaves the scene (here the put-back shifted it 12 mm, so the re-grasp misses it: removed all
    # the same)
    assert paper.grasped_kind == "cube" and bodies["second"] not in world.parts
    assert len(paper.disturbance.moved_mm) == 1 and paper.disturbance.moved_mm[0] > 1.0
    assert paper.deg == strict.deg  # the same motions, the same images: only the verdict differs


def test_the_papers_carry_out_takes_out_every_part_its_regrasp_lifts(world, camera):
    strict, bodies = double_pick(world, camera, "strict", second="cuboid")
    assert strict.outcome == "multi_pick" and set(world.parts) == set(bodies.values())
    paper, _ = double_pick(world, camera, "paper", second="cuboid")
    assert paper.outcome == "multi_pick" and paper.g and paper.carried_out
    assert not world.parts  # the re-grasp lifted both cuboids again, and both left the scene


@pytest.mark.parametrize(
    ("outcome", "holding", "strict", "paper"),
    [
        ("success", True, True, True),
        ("multi_pick", True, False, True),
        ("multi_pick", False, False, False),  # two parts rose but the fingers closed on neither
        ("lost_on_place", True, False, True),  # held at T^l, dropped on the way back down
        ("slip_on_lift", False, False, False),
        ("no_contact", False, False, False),
        ("collision", False, False, False),
    ],
)
def test_g_under_each_rule(outcome, holding, strict, paper):
    assert succeeded(outcome, holding, "strict") is strict
    assert succeeded(outcome, holding, "paper") is paper


def test_the_rule_names_runs_only_when_it_is_not_strict():
    assert TrainConfig.of("fagl").run_id == "fagl__quick__lite__delta1__parts__seed0"  # as published
    assert TrainConfig.of("fagl", success="paper").run_id == "fagl__quick__lite__delta1__parts__paper__seed0"
    paper = EvalConfig.of("fagl", "cluttered", success="paper", overrides={"inputs": "rgb"})
    assert paper.label == "fagl-lite-quick-d1-rgb-paper"
    assert paper.training.run_id == "fagl__quick__lite__delta1__parts__rgb__paper__seed0"
    assert EvalConfig.of("oracle", "single", success="paper").run_id == "oracle-paper__single__seen__seed0__local-tol"
    assert EvalConfig.of("oracle", "single").run_id == "oracle__single__seen__seed0__local-tol"


def test_rows_manifests_and_tables_keep_the_rules_apart(tmp_path):
    invoke = CliRunner().invoke
    base = ["run", "--method", "random", "--scenario", "single", "--attempts", "3", "--results", str(tmp_path)]
    assert invoke(app, base).exit_code == 0
    result = invoke(app, [*base, "--success", "paper"])
    assert result.exit_code == 0, result.output
    run = tmp_path / "runs" / "random-paper__single__seen__seed0__local-tol"
    assert json.loads((run / "manifest.json").read_text())["config"]["success"] == "paper"
    rows = pd.read_parquet(run / "attempts.parquet")
    assert (rows["success_rule"] == "paper").all() and len(rows) == 3
    table = invoke(app, ["table", "--results", str(tmp_path), "--format", "csv"]).output
    cells = [line.split(",")[1] for line in table.splitlines()[1:]]
    assert sorted(cells) == ["random", "random-paper"]  # two rows of a table, never one pooled cell
    refused = invoke(app, [*base, "--success", "loose"])
    assert_one_line_error(refused, "unknown --success 'loose': choose strict or paper")


def test_a_study_under_the_papers_rule_writes_its_own_folder_from_its_own_rows(tmp_path):
    invoke = CliRunner().invoke
    for rule in ("strict", "paper"):
        args = ["run", "--method", "oracle", "--attempts", "2", "--results", str(tmp_path), "--success", rule]
        assert invoke(app, args).exit_code == 0
    folder = outputs.write_outputs(tmp_path, "quick", "lite", seeds=1, success="paper")
    assert folder == tmp_path / "studies" / "quick-paper"
    table = pd.read_csv(folder / "table_I.csv")
    assert set(table["method"]) == {"oracle-paper"} and set(table["success_rule"]) == {"paper"}
    assert json.loads((folder / "summary.json").read_text())["success_rule"] == "paper"
    strict = pd.read_csv(outputs.write_outputs(tmp_path, "quick", "lite", seeds=1) / "table_I.csv")
    assert set(strict["method"]) == {"oracle"} and set(strict["success_rule"]) == {"strict"}


def test_reproduce_plans_the_papers_rule_for_every_job(tmp_path):
    args = ["reproduce", "--profile", "smoke", "--seeds", "1", "--method", "aspn", "--method", "random"]
    result = CliRunner().invoke(app, [*args, "--success", "paper", "--dry-run", "--results", str(tmp_path)],
                                env={"COLUMNS": "200"})  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "aspn-lite-smoke-d1-paper" in result.output and "random-paper" in result.output


@pytest.mark.parametrize("rule", ["strict", "paper"])
def test_a_part_released_during_the_put_back_is_lost_on_place(world, camera, rule, monkeypatch):
    kind = load_object_set("blocks").kind("cuboid")
    executor = RestorativeExecutor(world, camera, config=RssConfig(success=rule))
    world.reset()
    body = world.add_part(kind, (0.0, 0.0, -kind.bounds_m[0][2] + 0.0005), (0.0, 0.0, 0.0, 1.0))
    world.settle()
    executor.attach()
    put_back = executor._put_back

    def after_letting_go(t, t_l, target):  # the jaws open at T^l: the part falls 6 cm back to the tray
        executor.gripper.open(instant=True)
        world.step(120)
        return put_back(t, t_l, target)

    monkeypatch.setattr(executor, "_put_back", after_letting_go)
    attempt = executor.execute(Grasp(0.0, 0.0, 0.008, np.pi / 2), executor.observe()).attempt
    assert attempt.outcome == "lost_on_place"
    label = FeedbackConfig().label(attempt)
    if rule == "strict":  # held at T^l is not enough: the part must reach T in the jaws
        assert not attempt.g and label.feedback == 0.0 and list(world.parts) == [body]
    else:  # the paper checks the fingers after the lift only
        assert attempt.g and label.feedback > 0 and not world.parts
