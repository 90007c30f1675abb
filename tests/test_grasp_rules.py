"""The rules every row rests on, pinned with numbers worked out by hand: where a pixel's grasp goes
(`grasp_at_pixel`), how the heightmap's aliasing holes are filled, what the physics does with a
part too heavy for the pads or missed at the carry-out, and the verdict's seed rule."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fagl_bench.config import GripperConfig, WorkspaceConfig
from fagl_bench.pixel_grasp import grasp_at_pixel
from fagl_bench.quality import FeedbackConfig
from fagl_bench.report.versus import compare
from fagl_bench.sim.camera import _fill_aliasing_holes
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.types import Grasp

# --- grasp_at_pixel: fingertips 22 mm below the surface, at least 2 mm above the floor, the palm
# (55 mm fingers, so 50 mm with its 5 mm margin) above the highest point within
# ceil((85 / 2 + 8) / 2) = 26 cells of the pixel


def grasp_on(depth: np.ndarray, row: int = 100, col: int = 100, angle: int = 9) -> Grasp:
    return grasp_at_pixel(depth, row, col, angle, 18, WorkspaceConfig(), GripperConfig())


def test_the_fingertips_go_22_mm_below_the_surface_seen_at_the_pixel():
    depth = np.zeros((224, 224), np.float32)
    depth[100, 100] = 0.030
    g = grasp_on(depth)
    assert g.z == pytest.approx(0.008, abs=1e-6)  # 30 - 22 mm
    # the cell's centre: x = -224 + 100.5 * 2 mm, y = 224 - 100.5 * 2 mm; angle 9 of 18 is 180 deg
    assert (g.x, g.y) == pytest.approx((-0.023, 0.023), abs=1e-9)
    assert g.phi == pytest.approx(np.pi) and g.omega == 0.085 and g.pixel == (100, 100, 9)


def test_a_low_part_is_grasped_2_mm_above_the_floor():
    depth = np.zeros((224, 224), np.float32)
    depth[100, 100] = 0.010  # 10 - 22 mm would be below the floor
    assert grasp_on(depth).z == pytest.approx(0.002, abs=1e-6)


def test_a_tall_neighbour_within_reach_raises_the_grasp():
    depth = np.zeros((224, 224), np.float32)
    depth[100, 100] = 0.030
    depth[100, 127] = 0.090  # 27 cells away: beyond the jaws' reach
    assert grasp_on(depth).z == pytest.approx(0.008, abs=1e-6)
    depth[100, 126] = 0.085  # 26 cells away: the palm must stay above 85 - 50 = 35 mm
    assert grasp_on(depth).z == pytest.approx(0.035, abs=1e-6)
    depth[100, 126] = 0.0
    depth[74, 100] = 0.070  # 26 cells up the column: 70 - 50 = 20 mm, above 30 - 22
    assert grasp_on(depth).z == pytest.approx(0.020, abs=1e-6)


# --- the aliasing fill: an unseen cell with at least 6 of its 8 neighbours seen takes the
# neighbour whose height is nearest their median; one with 5 or fewer is a shadow and stays empty


def three_by_three(seen_heights: dict[tuple[int, int], float]):
    """3 x 3 heightmaps with the centre unseen: `seen_heights` maps a neighbour to its height, and
    each seen neighbour has its own colour and body (cells of equal height share them)."""
    height = np.zeros((3, 3), np.float32)
    color = np.zeros((3, 3, 3), np.uint8)
    body = np.full((3, 3), -1, np.int32)
    seen = np.zeros((3, 3), bool)
    for (r, c), h in seen_heights.items():
        height[r, c], seen[r, c] = h, True
        color[r, c] = (int(h * 1000), 2 * int(h * 1000), 7)
        body[r, c] = int(h * 1000)
    return [height, color, body], seen


def test_a_hole_with_six_seen_neighbours_takes_the_median_one():
    # seen: 1, 2, 3, 3, 5 and 100 mm (the corners (0, 0) and (2, 2) unseen); the median is 3 mm,
    # where the highest would be 100 mm and the mean 19 mm (nearest 5 mm)
    maps, seen = three_by_three({(0, 1): 0.001, (0, 2): 0.002, (1, 0): 0.003, (1, 2): 0.003, (2, 0): 0.005,
                                 (2, 1): 0.100})  # fmt: skip
    _fill_aliasing_holes(maps, seen)
    assert maps[0][1, 1] == pytest.approx(0.003) and tuple(maps[1][1, 1]) == (3, 6, 7) and maps[2][1, 1] == 3
    assert maps[0][0, 0] == 0 and maps[2][2, 2] == -1  # corners see 3 neighbours at most: shadows


def test_a_hole_with_five_seen_neighbours_is_a_shadow():
    maps, seen = three_by_three({(0, 1): 0.001, (0, 2): 0.002, (1, 0): 0.003, (1, 2): 0.003, (2, 0): 0.005})
    _fill_aliasing_holes(maps, seen)
    assert maps[0][1, 1] == 0 and tuple(maps[1][1, 1]) == (0, 0, 0) and maps[2][1, 1] == -1


# --- scripted physics outcomes


def lone_cuboid(world, camera, mass_kg: float | None = None):
    """A 60 x 30 x 30 mm cuboid, long along x, at the centre (made `mass_kg` heavy if given)."""
    kind = load_object_set("blocks").kind("cuboid")
    executor = RestorativeExecutor(world, camera)
    world.reset()
    body = world.add_part(kind, (0.0, 0.0, -kind.bounds_m[0][2] + 0.0005), (0.0, 0.0, 0.0, 1.0))
    if mass_kg is not None:
        world.client.changeDynamics(body, -1, mass=mass_kg)
    world.settle()
    executor.attach()
    return executor, body


def test_a_part_too_heavy_for_the_pads_slips_on_the_lift(world, camera):
    # 40 N per finger, pad friction 1.5: at most 2 x 40 x 1.5 = 120 N of friction, and a 50 kg
    # part weighs 490 N
    executor, body = lone_cuboid(world, camera, mass_kg=50.0)
    attempt = executor.execute(Grasp(0.0, 0.0, 0.008, np.pi / 2), executor.observe()).attempt
    assert attempt.outcome == "slip_on_lift" and not attempt.g and not attempt.carried_out
    assert FeedbackConfig().label(attempt).feedback == 0.0 and list(world.parts) == [body]


def test_a_missed_regrasp_at_the_carry_out_still_removes_the_part(world, camera, monkeypatch):
    executor, body = lone_cuboid(world, camera)
    carry_out = executor._carry_out

    def after_a_nudge(t, t_l, phi, target):  # the part slides 10 cm away before the re-grasp
        pose = world.pose(target)
        world.client.resetBasePositionAndOrientation(target, (0.1, 0.1, pose.position[2]), pose.orientation)
        return carry_out(t, t_l, phi, target)

    monkeypatch.setattr(executor, "_carry_out", after_a_nudge)
    attempt = executor.execute(Grasp(0.0, 0.0, 0.008, np.pi / 2), executor.observe()).attempt
    assert attempt.outcome == "success" and attempt.g and not attempt.carried_out
    assert not world.parts  # removed all the same: the paper's robot would try again


# --- the verdict's seed rule: a difference is a finding only at 3 seeds on both sides


def clear_gap(seeds: int) -> pd.DataFrame:
    """FAGL succeeds at every attempt (ADG 0.9), AIN at none: 10 single attempts per seed."""
    rows = []
    for label, g in (("fagl-lite-quick-d1", True), ("ain-lite-quick-d1", False)):
        for seed in range(seeds):
            rows += [{"label": label, "method": label.split("-")[0], "objects": "seen", "scenario": "single",
                      "seed": seed, "g": g, "adg": 0.9 if g else 0.0, "deg_norm": "local-tol"}] * 10  # fmt: skip
    return pd.DataFrame(rows)


def test_a_clear_gap_at_two_seeds_is_not_a_finding():
    two = compare(clear_gap(2), "fagl").iloc[0]
    # the interval excludes 0 by far: each side's 20 attempts with Agresti-Coull's pseudo-attempts
    # (22/24 and 2/24), both variances added, normal quantile (no spread between the seeds)
    half = 1.959964 * (2 * (22 / 24) * (2 / 24) / 24) ** 0.5
    assert two["GSR"] == 1.0 and two["GSR_lo"] == pytest.approx(1.0 - half) and two["GSR_hi"] == 1.0
    assert two["GSR verdict"] == "better? (2 seeds)" and two["seeds"] == "2/2"
    assert compare(clear_gap(3), "fagl").iloc[0]["GSR verdict"] == "better"
