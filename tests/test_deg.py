"""DEG that grades the grasp (docs/design.md#deg-validation) and the analytic mu_min, in the real simulator."""

import numpy as np
import pytest

from fagl_bench.norms import DEFAULT_DEG_NORM, DEG_NORMS
from fagl_bench.quality import changed_pixels, footprint, jaw_region
from fagl_bench.sim.antipodal import mu_min
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.types import Grasp

TARGET = ((0.03, -0.02), np.radians(10))  # flat_bar_holes, its short side along 100 degrees
ELSEWHERE = [
    ("spur_gear", (-0.15, 0.15)),
    ("hex_nut", (0.15, 0.15)),
    ("pulley", (-0.15, -0.15)),
    ("u_channel", (0.15, -0.15)),
]


@pytest.fixture
def executor(world, camera):
    return RestorativeExecutor(world, camera)


def place(world, kind: str, xy, yaw: float = 0.0, objects: str = "seen") -> int:
    k = load_object_set(objects).kind(kind)
    orientation = (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))
    return world.add_part(k, (*xy, -k.bounds_m[0][2] + 0.0005), orientation)


def clean_grasp(world, executor, others: int = 4, push: str | None = None):
    """The centred grasp across flat_bar_holes, with `others` untouched parts far from it; `push`
    names a neighbour set 8 cm away along the bar that is pushed 2 cm after O^- is seen, as a
    grasp that shoves it would (the simulator's disturbance starts at the grasp, so only DEG sees it)."""
    world.reset()
    body = place(world, "flat_bar_holes", *TARGET)
    for kind, xy in ELSEWHERE[:others]:
        place(world, kind, xy)
    neighbour = place(world, push, (0.11, -0.02)) if push else None
    world.settle()
    executor.attach(scene_seed=0)
    x, y, _ = world.pose(body).position
    z = max(float(world.bounds(body)[1][2]) - 0.022, 0.002)
    before = executor.observe()
    if neighbour is not None:
        pose = world.pose(neighbour)
        p = pose.position
        world.client.resetBasePositionAndOrientation(neighbour, (p[0] + 0.02, p[1], p[2]), pose.orientation)
        world.settle()
    return executor.execute(Grasp(x, y, z, np.radians(100)), before).attempt


def test_a_clean_centred_lift_and_put_back_in_a_scattered_scene_reads_near_zero(world, executor):
    attempt = clean_grasp(world, executor)
    assert attempt.g and attempt.outcome == "success"
    assert attempt.deg.value(DEFAULT_DEG_NORM) < 0.05
    assert attempt.deg.value("union") > attempt.deg.value("union-tol")  # edge shifts alone read above 0


@pytest.mark.parametrize("model", ["norm", "trans"])
def test_a_clean_lift_through_per_pixel_noise_reads_near_zero_only_after_the_median_filter(world, camera, model):
    # 5 mm of noise on every pixel reorders which point of a cell is highest, so the Otsu edges of
    # the colour heightmap jitter by more than one cell: docs/design.md#deg-under-noise measured clean lifts
    # under local-tol at a p90 of 0.48 (norm) and 1.0 (trans), and under local-tol2-med at most 0.03.
    # This lift reads local-tol 0.015 / 0.090, local-tol2 0.002 / 0.014, local-tol2-med 0 / 0.004:
    # the same two-cell count without the filter reads more
    attempt = clean_grasp(world, RestorativeExecutor(world, camera, noise=model))
    assert attempt.g and attempt.outcome == "success"
    assert attempt.deg.value("local-tol2-med") < 0.01
    assert attempt.deg.value("local-tol2-med") < attempt.deg.value("local-tol2") < attempt.deg.value("local-tol")


def test_a_grasp_that_pushes_a_neighbour_2cm_reads_higher(world, executor):
    clean = clean_grasp(world, executor)
    pushed = clean_grasp(world, executor, push="spur_gear")
    assert pushed.g and clean.g
    for norm in DEG_NORMS:
        assert pushed.deg.value(norm) > clean.deg.value(norm)
    assert pushed.deg.value(DEFAULT_DEG_NORM) > clean.deg.value(DEFAULT_DEG_NORM) + 0.3


def test_local_deg_does_not_depend_on_untouched_parts_elsewhere(world, executor):
    alone, among = clean_grasp(world, executor, others=0), clean_grasp(world, executor, others=4)
    for norm in ("local", "local-tol"):
        assert alone.deg.value(norm) == pytest.approx(among.deg.value(norm), abs=0.02)
    assert alone.deg.footprint == among.deg.footprint
    assert alone.deg.value("union") > 3 * among.deg.value("union")  # what `local` is for


def test_the_footprint_is_the_part_under_the_jaws_not_its_touching_neighbour(world, camera, executor):
    """Two touching parts: a washer lying on a tall block's flank is cut off by the height step."""
    world.reset()
    place(world, "cube", (0.0, 0.0), objects="blocks")
    place(world, "washer", (0.0, 0.0385))
    world.settle()
    maps = executor.observe()
    from fagl_bench.quality import binarize

    before = binarize(maps.color)
    ws = world.config.workspace
    row, col = ws.pixel_of(0.0, 0.0)
    cube = footprint(before, maps.depth, jaw_region(before.shape, row, col, 0.0, 5, 3))
    side = 0.04 / ws.resolution_m
    assert side**2 * 0.8 < np.count_nonzero(cube) < side**2 * 1.3  # the cube's top, not the washer with it
    assert np.count_nonzero(before) > np.count_nonzero(cube) + 100


def test_the_tolerance_forgives_a_one_cell_shift_and_nothing_more():
    before = np.zeros((40, 40), bool)
    before[10:20, 10:20] = True
    for shift, unexplained in ((1, 0), (3, 2 * 10 * 2)):  # a 3-cell shift leaves two 2-cell bands
        after = np.roll(before, shift, axis=1)
        changed, changed_tol = changed_pixels(before, after)
        assert changed == 2 * 10 * shift and changed_tol == unexplained


def test_an_empty_jaw_region_is_its_own_footprint():
    region = jaw_region((50, 50), 25, 25, 0.3, 10, 4)
    assert np.array_equal(footprint(np.zeros((50, 50), bool), np.zeros((50, 50), np.float32), region), region)


def box(world) -> tuple[float, float, float]:
    world.reset()
    body = place(world, "cube", (0.0, 0.0), objects="blocks")
    world.settle()
    return world.pose(body).position


def test_mu_min_across_a_boxs_faces_is_near_zero(world):
    x, y, _ = box(world)
    assert mu_min(world, Grasp(x, y, 0.02, 0.0)) < 0.05
    assert mu_min(world, Grasp(x, y, 0.02, np.pi / 2)) < 0.05


def test_mu_min_across_a_boxs_corner_is_large(world):
    x, y, _ = box(world)
    # the closing line cuts the corner (+x, +y): one jaw meets the +y face, the other the +x face
    corner = mu_min(world, Grasp(x + 0.012, y + 0.012, 0.02, -np.pi / 4))
    assert corner == pytest.approx(1.0, abs=0.15)
    assert mu_min(world, Grasp(x + 0.3, y, 0.02, 0.0)) == np.inf  # the jaws meet nothing


def test_rows_carry_every_deg_and_the_truth(tmp_path):
    from fagl_bench.protocol.run import run_benchmark
    from fagl_bench.protocol.runs import EvalConfig
    from fagl_bench.protocol.store import ResultStore

    config = EvalConfig.of("oracle", "scattered", attempts=3)
    run_benchmark(config, tmp_path)
    rows = ResultStore.open(tmp_path).read_rows(config.run_id)
    assert {f"deg_{n.replace('-', '_')}" for n in DEG_NORMS} | {"mu_min", "grasped_moved_mm"} <= set(rows)
    assert rows["g"].all() and (rows["mu_min"] < 0.6).all()  # the oracle's grasps are antipodal at mu 0.5
    assert np.allclose(rows["adg"], 1 - rows["deg_local_tol"])


def test_the_default_rule_passes_over_a_binary_label_however_well_it_ranks():
    import pandas as pd

    from fagl_bench.report.deg_check import TRUTHS, best_normalization, label_bits

    labels = pd.DataFrame({0.5: [0.0, 0.2, 0.1], 1.75: [0.5, 0.3, 0.9], 2.0: [0.5, 0.5, 0.0]}, index=["a", "b", "c"])
    bits = label_bits(labels)
    assert bits["a"] == pytest.approx(1.0) and bits["c"] == pytest.approx(0.469, abs=0.001)
    assert bits["b"] == pytest.approx(1.485, abs=0.001)
    labels.loc["b"] = [0.2, 0.4, 0.4]  # three values, 1.52 bits: graded
    rho = {"a": 0.9, "b": 0.6, "c": 0.95}
    spearman = pd.DataFrame(
        [{"deg_norm": n, "scenario": s, **{t: rho[n] for t in TRUTHS}} for n in rho for s in ("single", "all")]
    )
    assert best_normalization(spearman, labels) == "b"


@pytest.mark.parametrize("norm", DEG_NORMS)
def test_run_takes_every_deg_norm_and_labels_its_rows_with_it(tmp_path, norm):
    import pandas as pd
    from typer.testing import CliRunner

    from fagl_bench.cli import app
    from fagl_bench.types import deg_column

    args = ["run", "--method", "random", "--scenario", "scattered", "--attempts", "2", "--deg-norm", norm]
    result = CliRunner().invoke(app, [*args, "--results", str(tmp_path)])
    assert result.exit_code == 0, result.output
    rows = pd.read_parquet(tmp_path / "runs" / f"random__scattered__seen__seed0__{norm}" / "attempts.parquet")
    assert np.allclose(rows["adg"], 1 - rows[deg_column(norm)]) and "mu_min" in rows


def test_an_unknown_deg_norm_is_one_line(tmp_path):
    from typer.testing import CliRunner

    from fagl_bench.cli import app

    result = CliRunner().invoke(app, ["run", "--deg-norm", "tol", "--results", str(tmp_path)])
    assert result.exit_code != 0 and result.output.strip().count("\n") == 0 and "local-tol" in result.output
