import numpy as np
import pandas as pd
import pytest

from fagl_bench.norms import DEFAULT_DEG_NORM, DEG_NORMS
from fagl_bench.protocol.evaluate import evaluate
from fagl_bench.protocol.runs import EvalConfig
from fagl_bench.quality import FeedbackConfig, deg
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.antipodal import check_grasp
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor, disturbance
from fagl_bench.sim.scenes import Scene, build_scene, eval_seeds, fixed_scene_path
from fagl_bench.sim.world import World
from fagl_bench.types import OUTCOMES, TIMING_COLUMNS, Grasp

SEEN = None


def seen():
    global SEEN
    SEEN = SEEN or load_object_set("seen")
    return SEEN


def scene_file(scenario: str, index: int = 0, objects: str = "seen") -> Scene:
    seed = eval_seeds(load_scenario(scenario))[index]
    return Scene.from_json(fixed_scene_path(scenario, objects, seed).read_text())


@pytest.fixture
def executor(world, camera):
    return RestorativeExecutor(world, camera)


def place_single(world, executor, kind: str, position=(0.03, -0.02), yaw=0.4):
    world.reset()
    k = seen().kind(kind)
    orientation = (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))
    body = world.add_part(k, (*position, -k.bounds_m[0][2] + 0.0005), orientation)
    world.settle()
    executor.attach()
    return body


def test_untouched_scene_has_zero_deg(world, executor):
    build_scene(world, scene_file("cluttered"), seen())
    executor.attach()
    first, second = executor.observe(), executor.observe()
    smooth = [executor.median_heightmaps(maps) for maps in (first, second)]
    median = (smooth[0].color, smooth[1].color, smooth[0].depth)
    p = deg(first.color, second.color, first.depth, np.ones(first.depth.shape, bool), median)
    assert all(p.value(norm) == 0.0 for norm in DEG_NORMS)


def test_a_neighbour_pushed_2cm_shows_in_deg_and_in_the_true_displacement(world, executor):
    bodies = build_scene(world, scene_file("scattered"), seen())
    executor.attach()
    before = executor.observe()
    poses = {b: world.pose(b) for b in world.parts}
    pushed = bodies[0]
    pos, orn = world.pose(pushed).position, world.pose(pushed).orientation
    world.client.resetBasePositionAndOrientation(pushed, (pos[0] + 0.02, pos[1], pos[2]), orn)
    world.settle()
    after = executor.observe()
    p = deg(before.color, after.color, before.depth, np.zeros(before.depth.shape, bool))
    moved = disturbance(world, poses)
    assert p.value("union") > 0.05 and p.value("hw") > 0.0 and p.value("union-tol") > 0.04
    assert moved.max_mm > 5.0 and moved.n_moved == 1


def clean_and_sloppy(world, executor, kind: str, sloppy_turn_deg: float):
    """DEG of an aligned, centred grasp and of one turned `sloppy_turn_deg` off the part's axes."""
    results = []
    for turn in (0.0, np.radians(sloppy_turn_deg)):
        body = place_single(world, executor, kind, yaw=np.radians(10))  # short side along 100 deg
        x, y, _ = world.pose(body).position
        z = max(float(world.bounds(body)[1][2]) - 0.022, 0.002)
        before = executor.observe()
        outcome = executor.execute(Grasp(x, y, z, np.radians(100) + turn), before)
        results.append(outcome.attempt)
    return results


@pytest.mark.parametrize("kind", ["flat_bar_holes", "stepped_shaft", "hex_bolt"])
def test_clean_lift_and_put_back_of_an_isolated_part_has_small_deg(world, executor, kind):
    clean, sloppy = clean_and_sloppy(world, executor, kind, sloppy_turn_deg=50)
    assert clean.g and clean.outcome == "success" and clean.carried_out
    assert not world.parts  # carried out of the workspace
    # 1 px of edge shift already changes ~15 % of a small part's pixels at 2 mm/px
    assert clean.deg.value("union") < 0.25 and clean.deg.value("hw") < 0.002
    assert clean.deg.value(DEFAULT_DEG_NORM) < 0.05  # the tolerance forgives one-cell edge shifts
    for norm in ("union", DEFAULT_DEG_NORM):  # a grasp that turns the part shows it
        assert sloppy.deg.value(norm) > 2 * clean.deg.value(norm) + 0.01
    label = FeedbackConfig().label(clean)
    # Eq. 8 over C = {0, 0.25, 0.5, 0.75}: DEG 0 gives A_hat = 1, DEG in (0, 0.25] gives 1 - 0.25; Eq. 9: r + A_hat
    expected = 1.0 if label.deg == 0.0 else 0.75
    assert label.deg == clean.deg.value(DEFAULT_DEG_NORM)
    assert (label.adg_hat, label.feedback) == (expected, 1 + expected)


def test_grasped_part_does_not_slip_during_the_lift(world, executor):
    body = place_single(world, executor, "hex_bolt", yaw=0.0)
    gripper = executor.gripper
    x, y, _ = world.pose(body).position
    grasp_z = max(float(world.bounds(body)[1][2]) - 0.01, 0.003)
    gripper.teleport(np.array([x, y, grasp_z + 0.06]), np.pi / 2)  # close across the bolt's shank
    assert gripper.move_line(np.array([x, y, grasp_z]), 400, guard=True) == "reached"
    assert gripper.close() > 0.005
    offsets = []
    for k in range(1, 7):
        gripper.move_line(np.array([x, y, grasp_z + 0.01 * k]), 200)
        offsets.append(np.asarray(world.pose(body).position) - gripper.tcp)
    drift = np.linalg.norm(np.asarray(offsets) - offsets[0], axis=1).max()
    assert world.pose(body).position[2] > 0.05
    assert drift < 0.002


def test_closing_on_air_is_a_no_contact_failure(world, executor):
    place_single(world, executor, "washer", position=(0.15, 0.15))
    before = executor.observe()
    outcome = executor.execute(Grasp(-0.1, -0.1, 0.01, 0.0), before)
    a = outcome.attempt
    assert not a.g and a.outcome == "no_contact" and FeedbackConfig().label(a).feedback == 0.0
    assert len(world.parts) == 1


def test_landing_a_finger_on_a_part_is_a_collision(world, executor):
    body = place_single(world, executor, "bearing_housing", yaw=0.0)
    x, y, _ = world.pose(body).position
    before = executor.observe()
    # the jaw at -x lands on the housing's top: the centre is 42 mm to its right
    outcome = executor.execute(Grasp(x + 0.042, y, 0.004, 0.0), before)
    assert outcome.attempt.outcome == "collision" and not outcome.attempt.g


def test_antipodal_test_accepts_the_short_side_and_rejects_the_long_side(world):
    from fagl_bench.sim.bullet import p

    c = world.client
    half = [0.05, 0.015, 0.015]  # a 100 mm x 30 mm bar: wider than the 85 mm jaws along X
    body = c.createMultiBody(0.1, c.createCollisionShape(p.GEOM_BOX, halfExtents=half), -1, [0, 0, 0.015])
    world.parts[body] = seen().kinds[0]  # registered as a part so the test can name it
    across_short = check_grasp(world, Grasp(0.0, 0.0, 0.008, np.pi / 2))
    across_long = check_grasp(world, Grasp(0.0, 0.0, 0.008, 0.0))
    assert across_short.antipodal and across_short.target == body
    assert across_short.width_m == pytest.approx(0.03, abs=0.002)
    assert not across_long.antipodal and not across_long.jaws_clear
    tilted = check_grasp(world, Grasp(0.0, 0.0, 0.008, np.pi / 2 + np.radians(35)))
    assert not tilted.antipodal  # contact normals 35 deg off the closing line: outside the mu = 0.5 cone


def test_oracle_beats_random_on_single_seen_scenes():
    rows = {m: evaluate(EvalConfig.of(m, "single", "seen", attempts=30)) for m in ("random", "oracle")}
    gsr = {m: np.mean([r["g"] for r in rs]) for m, rs in rows.items()}
    assert gsr["oracle"] >= 0.8
    assert gsr["oracle"] >= gsr["random"] + 0.2


@pytest.mark.parametrize("method", ["random", "oracle"])
def test_cluttered_runs_complete_and_account_for_every_part(method):
    rows = []
    with World() as world:
        evaluate(EvalConfig.of(method, "cluttered", "seen", attempts=30), world=world, on_attempt=rows.append)
    assert len(rows) == 30
    per_scene = {}
    for r in rows:
        per_scene.setdefault(r["scene_seed"], []).append(r)
    for seed, scene_rows in per_scene.items():
        parts = len(Scene.from_json(fixed_scene_path("cluttered", "seen", seed).read_text()).parts)
        removed = sum(r["g"] for r in scene_rows)
        assert removed <= parts
        for r in scene_rows:
            assert r["outcome"] in OUTCOMES
            assert r["g"] == (r["outcome"] == "success")
            assert r["g"] == (r["grasped_kind"] != "")
    assert all(0.0 <= r["deg_local_tol"] <= 1.0 and r["adg"] == pytest.approx(1 - r["deg_local_tol"]) for r in rows)


def test_same_seed_gives_identical_rows():
    timing = set(TIMING_COLUMNS)
    first = evaluate(EvalConfig.of("random", "scattered", "seen", attempts=8, seed=3))
    second = evaluate(EvalConfig.of("random", "scattered", "seen", attempts=8, seed=3))
    strip = [pd.DataFrame(rows).drop(columns=list(timing)) for rows in (first, second)]
    assert strip[0].equals(strip[1])  # NaN (a failed grasp's grasped_moved_mm) equals NaN here


def test_scene_motion_is_the_largest_corner_motion(world):
    from types import SimpleNamespace

    from fagl_bench.sim.rss import corner_motion_mm
    from fagl_bench.sim.world import Pose

    bar = SimpleNamespace(bounds_m=((-0.05, -0.015, -0.015), (0.05, 0.015, 0.015)))
    still = Pose((0.0, 0.0, 0.015), (0.0, 0.0, 0.0, 1.0))
    turned = Pose((0.0, 0.0, 0.015), (0.0, 0.0, float(np.sin(np.pi / 4)), float(np.cos(np.pi / 4))))
    slid = Pose((0.01, 0.0, 0.015), (0.0, 0.0, 0.0, 1.0))
    assert corner_motion_mm(world, bar, still, still) == pytest.approx(0.0)
    assert corner_motion_mm(world, bar, still, slid) == pytest.approx(10.0)
    # a quarter turn moves the corner (50, 15) mm to (-15, 50) mm
    assert corner_motion_mm(world, bar, still, turned) == pytest.approx(np.hypot(65, 35), abs=0.01)
