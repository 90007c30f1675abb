"""The part cells through a noisy camera (docs/design.md#noisy-part-cells): what restricts every method's
grasps must not read the tray's noise as parts."""

import cv2
import numpy as np
import pytest

from fagl_bench.sim.camera import noisy_part_cells
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.types import Observation
from tests.test_deg import ELSEWHERE, TARGET, place


def test_noisy_part_cells_keep_the_parts_and_drop_what_noise_makes():
    depth = np.zeros((224, 224), np.float32)
    depth[20:30, 20:30] = 0.010  # a part's top, 100 cells: kept
    depth[60:65, 60:65] = 0.010  # 25 cells: kept
    depth[100:104, 100:104] = 0.010  # 16 cells survive the opening but are fewer than 20: dropped
    depth[150, 30:60] = 0.010  # a line one cell wide, 30 cells: the opening removes it
    depth[180:190, 180:190] = 0.0025  # below 3 mm: the tray
    expected = np.zeros((224, 224), bool)
    expected[20:30, 20:30] = expected[60:65, 60:65] = True
    assert np.array_equal(noisy_part_cells(depth), expected)


def test_an_observation_reads_the_executors_part_cells_when_it_has_them():
    depth = np.zeros((224, 224), np.float32)
    depth[5, 7] = 0.004
    assert list(zip(*np.nonzero(Observation(np.zeros((224, 224, 3), np.uint8), depth).part_cells()))) == [(5, 7)]
    given = np.zeros((224, 224), bool)
    given[9, 9] = True
    seen = Observation(np.zeros((224, 224, 3), np.uint8), depth, given).part_cells()
    assert list(zip(*np.nonzero(seen))) == [(9, 9)]


def scattered(world, executor):
    world.reset()
    place(world, "flat_bar_holes", *TARGET)
    for kind, xy in ELSEWHERE:
        place(world, kind, xy)
    world.settle()
    executor.attach(scene_seed=0)
    return executor.observe()


@pytest.mark.parametrize("model", ["norm", "kinect"])
def test_through_a_noisy_camera_the_part_cells_are_the_parts(world, camera, model):
    clean_executor = RestorativeExecutor(world, camera)
    clean_maps = scattered(world, clean_executor)
    assert clean_executor.observation(clean_maps).parts is None  # a perfect camera: the rows as before
    parts = clean_maps.depth > 0.003
    executor = RestorativeExecutor(world, camera, noise=model)
    maps = scattered(world, executor)
    raw, read = maps.depth > 0.003, executor.observation(maps).part_cells()
    far = ~cv2.dilate(parts.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)  # 2 cells from a part
    # the 3 mm test on the noisy heightmap takes a thousand or more tray cells for parts (per-pixel
    # 5 mm, or 1.3 mm axial noise, the highest of a cell's pixels kept; 22109 and 1187 here); read
    # off the filtered frame and cleaned, a few cells at most (11 and 0: a part's edge may grow by
    # a cell or two), and nearly all of each part is still there (69 and 266 of 2487 cells missed)
    assert (raw & far).sum() > 0.3 * parts.sum()
    assert (read & far).sum() < 0.01 * parts.sum()
    assert (parts & ~read).sum() < 0.15 * parts.sum()
