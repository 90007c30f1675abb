"""The protocol's rules, each where it lives: the episode loop, the retry memory, seeds, the
registry's privileges, the hw DEG path, learned methods on several workers, and the ablation."""

from __future__ import annotations

import multiprocessing

import numpy as np
import pytest
from typer.testing import CliRunner

from fagl_bench import __version__
from fagl_bench.cli import app
from fagl_bench.config import TEST_SEED_BASE
from fagl_bench.errors import FaglError
from fagl_bench.fagl import FaglConfig, FaglMethod
from fagl_bench.methods import MethodContext, RetryMemory
from fagl_bench.protocol.checkpoints import final_checkpoint
from fagl_bench.protocol.episode import PROTOCOL, Episode, Protocol
from fagl_bench.protocol.evaluate import SceneRunner, evaluate
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.profiles import training_scene_seed
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.protocol.store import ResultStore
from fagl_bench.quality import FeedbackConfig
from fagl_bench.registry import make_method
from fagl_bench.sim.scenes import eval_seeds, load_or_generate
from fagl_bench.types import Grasp, Observation, deg_column
from tests.helpers import feedback_by_hand, make_attempt

from .test_resume_parallel import comparable


def _scene(runner: SceneRunner, index: int = 0) -> None:
    seed = eval_seeds(runner.scenario)[index]
    load_or_generate(runner.world, runner.camera, runner.scenario, runner.objects, seed)


def _into_the_corner(obs: Observation) -> Grasp:  # an empty tray corner: always no contact
    return Grasp(-0.2, -0.2, 0.01, 0.0, pixel=(223, 0, 0))


@pytest.mark.parametrize("limit", [10, 3])  # 10: the protocol's own ("fails to grasp for over ten times")
def test_a_scene_ends_after_the_failure_limit(limit):
    runner = SceneRunner(EvalConfig.of("random", "scattered"))
    try:
        _scene(runner)
        parts = len(runner.world.parts_in_workspace())
        protocol = Protocol() if limit == 10 else Protocol(max_failures_in_a_row=limit)
        episode = Episode(runner.executor, protocol=protocol)
        steps = list(episode.play(_into_the_corner))
        assert len(steps) == limit and all(not s.attempt.g for s in steps)
        assert episode.given_up and not episode.cleared and len(runner.world.parts_in_workspace()) == parts
        assert [s.index for s in steps] == list(range(limit))
    finally:
        runner.close()


def test_an_episode_stops_at_its_cap_and_when_the_scene_is_cleared():
    runner = SceneRunner(EvalConfig.of("oracle", "single"))
    try:
        _scene(runner)
        assert len(list(Episode(runner.executor, cap=1).play(_into_the_corner))) == 1
        _scene(runner)
        episode = Episode(runner.executor)
        steps = list(episode.play(lambda obs: runner.method.act(obs)))
        assert episode.cleared and steps[-1].attempt.g and steps[-1].attempt.carried_out
    finally:
        runner.close()


def test_the_empty_scene_guard_stops_a_broken_scenario(monkeypatch):
    assert PROTOCOL.count_empty(5, attempts=2, what="x") == 0
    with pytest.raises(FaglError, match="20 scenes in a row"):
        PROTOCOL.count_empty(PROTOCOL.max_empty_scenes - 1, attempts=0, what="x")
    played = []
    monkeypatch.setattr(SceneRunner, "attempts", lambda self, seed, *a, **k: played.append(seed) or iter([]))
    with pytest.raises(FaglError, match="scenario 'single': 20 scenes in a row had no part"):
        evaluate(EvalConfig.of("random", "single", attempts=5))
    assert len(played) == PROTOCOL.max_empty_scenes


def test_the_retry_memory_blocks_what_failed_until_the_scene_changes():
    color = np.full((224, 224, 3), 30, np.uint8)
    color[100:140, 100:140] = 200
    memory = RetryMemory(radius_px=2)
    memory.see(Observation(color, np.zeros((224, 224), np.float32)))
    memory.remember(120, 120)
    memory.see(Observation(color.copy(), np.zeros((224, 224), np.float32)))  # unchanged: still tried
    blocked = memory.blocked((224, 224))
    assert blocked[118:123, 118:123].all() and blocked.sum() == 25 and memory.is_blocked(122, 118)
    assert not memory.is_blocked(123, 120)
    default = RetryMemory()  # 3 cells each way: a 7 x 7 square
    default.remember(120, 120)
    assert default.blocked((224, 224)).sum() == 49 and default.is_blocked(123, 117) and not default.is_blocked(124, 120)
    moved = color.copy()
    moved[100:140, 100:140] = 30  # the part is gone: a new scene, nothing is blocked
    memory.see(Observation(moved, np.zeros((224, 224), np.float32)))
    assert not memory.tried and not memory.blocked((224, 224)).any()


@pytest.mark.parametrize(("added", "same_scene"), [(170, True), (180, False)])
def test_the_retry_memory_calls_a_tenth_of_the_union_changed_a_new_scene(added, same_scene):
    # a 40 x 40 part (1600 cells), then `added` cells of another part appear elsewhere: the masks'
    # union-DEG is added / (1600 + added): 170 / 1770 = 0.0960, below the 0.10 threshold (the same
    # scene: what was tried stays blocked); 180 / 1780 = 0.1011, above it (a new scene)
    color = np.full((224, 224, 3), 30, np.uint8)
    color[100:140, 100:140] = 200
    after = color.copy()
    after[10:20, 10 : 10 + added // 10] = 200
    memory, depth = RetryMemory(), np.zeros((224, 224), np.float32)
    memory.see(Observation(color, depth))
    memory.remember(120, 120)
    memory.see(Observation(after, depth))
    assert memory.is_blocked(120, 120) == same_scene


def test_a_greedy_method_does_not_repeat_a_grasp_on_an_unchanged_scene():
    method = FaglMethod(MethodContext(seed=3), FaglConfig())
    rng = np.random.default_rng(0)
    obs = Observation(rng.integers(0, 255, (224, 224, 3), dtype=np.uint8), np.zeros((224, 224), np.float32))
    first, second = method.act(obs), method.act(obs)
    assert max(abs(first.pixel[0] - second.pixel[0]), abs(first.pixel[1] - second.pixel[1])) > method.memory.radius
    method.begin_scene(1)  # a new scene forgets: the first choice again
    assert method.act(obs).pixel == first.pixel


def test_training_scenes_never_use_a_test_seed():
    seeds = [training_scene_seed(seed, index) for seed in (0, 1, 9, 10**6, 10**9) for index in (0, 1, 10**5, 10**7)]
    assert all(0 <= s < TEST_SEED_BASE for s in seeds)
    assert len({training_scene_seed(0, i) for i in range(1000)}) == 1000
    assert min(eval_seeds(SceneRunner(EvalConfig.of("random", "single")).scenario)) >= TEST_SEED_BASE


def test_only_a_privileged_method_is_handed_the_world(world):
    assert make_method("random", MethodContext(world=world)).context.world is None
    assert make_method("fagl", MethodContext(world=world), FaglConfig()).context.world is None
    assert make_method("oracle", MethodContext(world=world)).context.world is world


def test_the_hw_normalization_drives_the_labels_when_asked(tmp_path):
    rows = run_benchmark(EvalConfig.of("random", "scattered", attempts=4, deg_norm="hw"), tmp_path).rows
    assert (rows["deg_norm"] == "hw").all()
    assert np.allclose(rows["adg"], 1 - rows["deg_hw"]) and not np.allclose(rows["adg"], 1 - rows["deg_union"])
    lone_nudge = make_attempt(True, deg_union=0.9, deg_hw=0.01)  # many of few foreground pixels changed
    assert FeedbackConfig(deg_norm="hw").label(lone_nudge).feedback == pytest.approx(1.75)
    assert FeedbackConfig().label(lone_nudge).feedback == 0.5
    assert FaglMethod(MethodContext(), FaglConfig(deg_norm="hw")).label(lone_nudge) == pytest.approx(1.75)


def _stored_untrained_fagl(results, delta: float = 1.0) -> TrainConfig:
    """A FAGL checkpoint as training would store it (its weights untrained: these tests are about
    the harness around a checkpoint, not about learning)."""
    ResultStore.open(results)
    config = TrainConfig.of("fagl", "smoke", overrides={"delta": delta})
    method = config.build()
    meta = {"train_config": config.identity(), "grasps_done": config.budget, "budget": config.budget}
    meta["version"] = __version__
    method.save(final_checkpoint(results, config), meta)
    return config


def test_a_learned_method_on_two_workers_gives_the_serial_rows(tmp_path):
    _stored_untrained_fagl(tmp_path)
    config = EvalConfig.of("fagl", "scattered", attempts=6, profile="smoke")
    serial = evaluate(config, method=_load(tmp_path, config))
    parallel = run_benchmark(config, tmp_path, Execution(workers=2)).rows
    assert len(parallel) == 6
    assert comparable(parallel.to_dict("records")).equals(comparable(serial))
    assert not multiprocessing.active_children()


def _load(results, config: EvalConfig):
    from fagl_bench.protocol.train import load_trained

    return load_trained(results, config.training)


def test_ablate_evaluates_every_tolerance_under_the_base_c(tmp_path):
    for delta in (1.0, 2.0):
        _stored_untrained_fagl(tmp_path, delta)
    args = ["ablate", "--delta", "2", "--scenario", "single", "--attempts", "3", "--profile", "smoke"]
    result = CliRunner().invoke(app, [*args, "--results", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "Table III" in result.output and "fagl-lite-smoke-d1" in result.output and "d2" in result.output
    assert "delta 2 - delta 1" in result.output  # and each tolerance's difference from the base C
    from fagl_bench.report.tables import stored_rows

    rows = stored_rows(tmp_path)
    assert sorted(rows["label"].unique()) == ["fagl-lite-smoke-d1", "fagl-lite-smoke-d2"]
    trained_under_2c = EvalConfig.of("fagl", "single", profile="smoke", overrides={"delta": 2.0})
    assert trained_under_2c.labels.c == (0.0, 0.25, 0.5, 0.75)  # its rows: the base C, not {0, 1/2, 1, 3/2}
    for row in rows.itertuples():  # the row's label is the base C's, whatever C the model trained under
        p = getattr(row, deg_column(FeedbackConfig().deg_norm))
        assert row.feedback == pytest.approx(feedback_by_hand(bool(row.g), p)), (row.label, row.g, p)


def test_in_order_hands_calls_out_ahead_and_takes_them_back_in_order():
    import time as clock
    from concurrent.futures import ThreadPoolExecutor

    from fagl_bench.protocol.workers import in_order

    started = []
    with ThreadPoolExecutor(3) as pool:

        def submit(i):
            if i >= 8:
                return None
            started.append(i)
            return pool.submit(lambda: clock.sleep(0.02 * (8 - i)) or i)  # later calls finish first

        results = in_order(submit, in_flight=3, ahead=4)
        assert next(results) == 0 and len(started) <= 4  # never more than `ahead` not yet taken back
        assert list(results) == list(range(1, 8))


@pytest.mark.parametrize("name", ["fagl", "vgl", "ain", "aspn"])
def test_exploration_grasps_land_on_part_cells_for_every_method_that_explores(name):
    from dataclasses import replace

    color = np.full((224, 224, 3), 30, np.uint8)
    depth = np.zeros((224, 224), np.float32)
    color[60:80, 140:170], depth[60:80, 140:170] = 160, 0.02  # one part: 1.2 % of the workspace
    obs = Observation(color, depth)
    for explore, on_part_share in (("parts", 1.0), ("workspace", 0.2)):
        method = TrainConfig.of(name, "smoke", explore=explore).build()
        method.config = replace(method.config, epsilon_start=1.0, epsilon_min=1.0)  # every grasp explores
        pixels = [method.act(obs, explore=True).pixel for _ in range(30)]
        share = np.mean([depth[r, c] > 0 for r, c, _ in pixels])
        assert share == 1.0 if explore == "parts" else share < on_part_share, (name, explore, share)


def test_the_exploration_mode_enters_run_ids_and_stays_out_of_methods_that_do_not_explore(tmp_path):
    parts, workspace = TrainConfig.of("aspn", "smoke"), TrainConfig.of("aspn", "smoke", explore="workspace")
    assert parts.run_id != workspace.run_id and "__workspace__" in workspace.run_id
    assert EvalConfig.of("aspn", "single", explore="workspace").label == "aspn-lite-quick-d1-workspace"
    assert EvalConfig.of("aspn", "single").label == "aspn-lite-quick-d1"
    assert "explore" not in TrainConfig.of("fcgqcnn").run_id and "parts" not in TrainConfig.of("fcgqcnn").run_id
    with pytest.raises(FaglError, match="'fcgqcnn' samples its own training grasps"):
        TrainConfig.of("fcgqcnn", explore="workspace")
    with pytest.raises(FaglError, match="unknown --explore 'table'"):
        EvalConfig.of("fagl", "single", explore="table")
    manifest = run_benchmark(EvalConfig.of("random", "single", attempts=1), tmp_path).folder / "manifest.json"
    assert '"explore": "parts"' in manifest.read_text()


def test_greedy_training_grasps_skip_failed_cells_only_when_asked():
    from dataclasses import replace

    rng = np.random.default_rng(1)
    obs = Observation(rng.integers(0, 255, (224, 224, 3), dtype=np.uint8), np.zeros((224, 224), np.float32))
    for memory in (False, True):
        config = replace(FaglConfig(), epsilon_start=0.0, epsilon_min=0.0, retry_memory_in_training=memory)
        method = FaglMethod(MethodContext(seed=3), config)
        first, second = method.act(obs, explore=True), method.act(obs, explore=True)
        assert (first.pixel != second.pixel) == memory
