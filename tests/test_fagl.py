from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.fagl import FaglConfig, FaglMethod
from fagl_bench.learning.checkpoint import load_checkpoint
from fagl_bench.learning.dqn import DQNConfig
from fagl_bench.methods import MethodContext, MethodSpec
from fagl_bench.protocol.checkpoints import checkpoint_dir, final_checkpoint
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import load_trained, train
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import observe
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import Scene, build_scene, eval_seeds, fixed_scene_path
from fagl_bench.types import Observation
from tests.helpers import make_attempt

from .test_cli import assert_one_line_error

SMOKE = TrainConfig.of(profile="smoke", grasps=10, checkpoint_every=5)  # 10 blocks + 10 seen grasps


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A smoke run interrupted after 12 grasps, then resumed to its budget of 20."""
    results = tmp_path_factory.mktemp("results")
    first = train(SMOKE, results, stop_after=12)
    assert first.grasps == 12 and not final_checkpoint(results, SMOKE).exists()
    second = train(SMOKE, results)
    return results, first, second


@pytest.fixture(scope="module")
def observations(tmp_path_factory):
    from fagl_bench.config import DEFAULT_WORLD
    from fagl_bench.sim.camera import Camera
    from fagl_bench.sim.world import World

    obs = []
    with World() as world:
        camera = Camera(DEFAULT_WORLD.camera)
        for name in ("single", "scattered", "cluttered"):
            seed = eval_seeds(load_scenario(name))[1]
            build_scene(
                world, Scene.from_json(fixed_scene_path(name, "seen", seed).read_text()), load_object_set("seen")
            )
            maps = observe(world, camera)
            obs.append(Observation(maps.color, maps.depth))
    return obs


def test_resume_after_interruption_reaches_the_budget_without_repeats_or_losses(trained):
    results, first, second = trained
    assert second.resumed_from == 10  # the last checkpoint before the interruption
    assert second.grasps == 20
    log = pd.read_parquet(checkpoint_dir(results, SMOKE) / "log.parquet")
    assert list(log["grasp"]) == list(range(1, 21))
    assert list(log["stage"]) == ["blocks"] * 10 + ["seen"] * 10
    state = load_checkpoint(final_checkpoint(results, SMOKE), "fagl")["state"]
    assert state["replay"]["count"] == 20 and state["grasps_seen"] == 20
    assert state["replay"]["color"].shape[0] == 20
    from fagl_bench.report.figures import training_curve

    assert training_curve(first, SMOKE) is None  # an interrupted run has no curve of its own yet
    assert training_curve(second, SMOKE) == checkpoint_dir(results, SMOKE) / "learning_curve.png"
    assert (checkpoint_dir(results, SMOKE) / "learning_curve.png").stat().st_size > 1000


def test_checkpoint_round_trip(trained, observations, tmp_path):
    results, _, _ = trained
    method = load_trained(results, SMOKE)
    method.save(tmp_path / "copy.pt", {"note": "copy"})
    again = FaglMethod(MethodContext(seed=5), FaglConfig())
    assert again.load(tmp_path / "copy.pt") == {"note": "copy"}
    for obs in observations:
        np.testing.assert_array_equal(method.affordance(obs), again.affordance(obs))
    assert again.grasps_seen == method.grasps_seen and len(again.replay) == len(method.replay)
    assert again.epsilon == method.epsilon


def test_bf16_and_fp32_choose_the_same_grasp(trained, observations, monkeypatch):
    results, _, _ = trained
    method = load_trained(results, SMOKE)
    monkeypatch.setenv("FAGL_BENCH_BF16", "always")  # bf16 on any CPU (emulated where it is not native)
    method.dqn.config = replace(method.dqn.config, bf16=True)
    fast = [method.act(obs) for obs in observations]
    fast_q = [method.affordance(obs) for obs in observations]
    method.dqn.config = replace(method.dqn.config, bf16=False)
    exact = [method.act(obs) for obs in observations]
    # the first maps were computed in bf16: not one of them is the float32 map (else this compared
    # float32 with float32, as it did on a CPU without native bf16)
    assert all(not np.array_equal(f, method.affordance(obs)) for f, obs in zip(fast_q, observations))
    for a, b, obs in zip(fast, exact, observations):
        q = method.affordance(obs)  # float32
        row, col, angle = a.pixel
        gap = q.max() - q[angle, row, col]
        # the bf16 choice is the fp32 choice, or one the fp32 map rates within 1 % of its range
        assert a.pixel == b.pixel or gap <= 0.01 * (q.max() - q.min())


def test_label_is_the_augmented_feedback_under_the_training_tolerance():
    def attempt(g, p):
        return make_attempt(g, deg_union=p, pixel=(1, 2, 3))

    base = FaglMethod(MethodContext(), FaglConfig(net="lite"))
    tight = FaglMethod(MethodContext(), FaglConfig(net="lite", delta=0.5))
    assert base.label(attempt(True, 0.3)) == pytest.approx(1.5)  # 0.25 < P <= 0.5: r + 0.5
    assert tight.label(attempt(True, 0.3)) == pytest.approx(1.625)  # C_t = {0, .125, .25, .375}: r + 0.625
    assert tight.label(attempt(True, 0.4)) == 0.5  # beyond c_n = 0.375: e
    assert base.label(attempt(False, 0.0)) == 0.0


def test_exploration_schedule_and_uniform_exploration(observations):
    method = FaglMethod(MethodContext(seed=1), FaglConfig())
    assert method.epsilon == 0.5
    method.grasps_seen = 20_000
    assert method.epsilon == 0.1
    method.grasps_seen = 0
    grasps = [method.act(observations[0], explore=True) for _ in range(40)]
    rows = {g.pixel[0] for g in grasps}
    assert len(rows) > 10  # about half are uniform random grasps over the workspace


def test_train_rejects_bad_input(tmp_path):
    runner = CliRunner()
    for args, fragment in [
        (["--delta", "-1"], "'fagl': delta must be a positive number, got -1"),
        (["--delta", "0"], "'fagl': delta must be a positive number, got 0"),
        (["--method", "random"], "does not learn"),
        (["--profile", "huge"], "unknown --profile"),
        (["--net", "huge"], "unknown --net"),
        (["--grasps", "0"], "--grasps must be a positive number"),
    ]:
        assert_one_line_error(runner.invoke(app, ["train", *args, "--results", str(tmp_path)]), fragment)
    result = runner.invoke(app, ["train", "--delta", "abc"])
    assert result.exit_code != 0 and "Traceback" not in result.output


def test_a_corrupt_checkpoint_gets_a_clear_error(tmp_path):
    from fagl_bench.protocol.store import ResultStore

    ResultStore.open(tmp_path)
    config = TrainConfig.of(profile="smoke")
    path = final_checkpoint(tmp_path, config)
    path.parent.mkdir(parents=True)
    path.write_bytes(b"\x00" * 64)
    runner = CliRunner()
    result = runner.invoke(
        app, ["run", "--method", "fagl", "--profile", "smoke", "--attempts", "1", "--results", str(tmp_path)]
    )
    assert_one_line_error(result, "not a readable fagl-bench checkpoint")  # no seal: found when loaded


def test_latency_times_the_decision():
    import time

    from fagl_bench.protocol.latency import measure_latency

    class Slow:  # a decision that takes 20 ms
        def act(self, obs, explore=False):
            time.sleep(0.02)

    result = measure_latency("random", calls=50, method=Slow())
    assert result.calls == 50 and 19.5 <= result.median_ms <= result.p90_ms < 60


class Sleeps20ms:
    """A method whose every decision takes 20 ms: the latency command's known answer."""

    def act(self, obs, explore=False):
        import time

        time.sleep(0.02)
        return MethodContext().grasp_at(obs, 100, 100, 0)


SLEEPS_20MS = MethodSpec("sleeps20ms", "tests.test_fagl:Sleeps20ms", "sleeps 20 ms a decision", "depth", "none")


def test_latency_command():
    import re

    line = r"median ([\d.]+) ms, p90 ([\d.]+) ms per decision over (\d+) calls, (\d+) threads"
    result = CliRunner().invoke(app, ["latency", "--method", "tests.test_fagl:SLEEPS_20MS", "--calls", "50"])
    assert result.exit_code == 0, result.output
    median, p90, calls, threads = re.search(line, result.output).groups()
    assert 19.5 <= float(median) <= float(p90) < 60 and int(calls) == 50  # a sleep of 20 ms, and no more than 40 on top
    result = CliRunner().invoke(app, ["latency", "--method", "fagl", "--calls", "50"])
    assert result.exit_code == 0, result.output
    assert re.search(line, result.output).group(4) == str(torch.get_num_threads())
    assert_one_line_error(CliRunner().invoke(app, ["latency", "--calls", "10"]), "at least 50")


def test_updates_per_grasp_takes_that_many_gradient_steps(observations):
    config = FaglConfig(net="lite", dqn=DQNConfig(batch=2, updates_per_grasp=3))
    method = FaglMethod(MethodContext(seed=1), config)
    for k, obs in enumerate(observations[:2]):
        method.replay.add(obs.color, obs.depth, (100, 100 + k, k), 1.0)
    stats = method.update()
    assert method.dqn.updates == 3 and np.isfinite(stats["loss"])


def test_exploration_on_parts_draws_part_cells_only(observations):
    config = FaglConfig(net="lite", epsilon_start=1.0, epsilon_min=1.0, grasp_on_parts=True)
    method = FaglMethod(MethodContext(seed=2), config)
    obs = observations[0]
    pixels = [method.act(obs, explore=True).pixel for _ in range(40)]
    assert all(obs.depth[r, c] > 0.003 for r, c, _ in pixels)
    assert (obs.depth > 0.003).mean() < 0.2  # a workspace-uniform draw would miss the part mostly
