import numpy as np
import pytest

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.quality import binarize
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.bullet import p
from fagl_bench.sim.camera import observe
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.scenes import Scene, build_scene, eval_seeds, fixed_scene_path

WS = DEFAULT_WORLD.workspace


def add_box(world, half, position, rgba):
    c = world.client
    col = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
    vis = c.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
    return c.createMultiBody(0, col, vis, basePosition=position)


def footprint(center_xy, half_xy, grow_px=0):
    """Boolean heightmap mask of the cells whose centres fall inside an axis-aligned rectangle."""
    rows, cols = np.mgrid[0 : WS.pixels, 0 : WS.pixels]
    x, y = WS.position_of(rows, cols)
    g = grow_px * WS.resolution_m
    return (np.abs(x - center_xy[0]) <= half_xy[0] + g) & (np.abs(y - center_xy[1]) <= half_xy[1] + g)


def test_empty_tray_reads_zero(world, camera):
    maps = observe(world, camera)
    assert maps.depth.shape == (224, 224) and maps.color.shape == (224, 224, 3)
    assert np.abs(maps.depth).max() < 0.001
    assert maps.color.max() < 60  # the dark tray
    assert (maps.body != -1).mean() > 0.98  # the camera sees almost all of it


def test_box_of_known_height_reads_that_height_at_the_right_pixels_only(world, camera):
    center, half = (0.071, -0.043), (0.025, 0.015)
    height = 0.030
    body = add_box(world, [*half, height / 2], [*center, height / 2], [0.9, 0.2, 0.2, 1])
    maps = observe(world, camera)
    inside = footprint(center, half, grow_px=-1)
    outside = ~footprint(center, half, grow_px=1)
    assert inside.sum() > 200
    np.testing.assert_allclose(maps.depth[inside], height, atol=0.002)
    assert np.abs(maps.depth[outside]).max() < 0.002
    assert (maps.body[inside] == body).all()


def test_color_heightmap_carries_the_part_color(world, camera):
    center, half = (-0.1, 0.08), (0.02, 0.02)
    add_box(world, [*half, 0.01], [*center, 0.01], [0.2, 0.3, 0.9, 1])
    maps = observe(world, camera)
    blue = maps.color[footprint(center, half, grow_px=-1)].astype(int)
    assert (blue[:, 2] > 150).all() and (blue[:, 2] > blue[:, 0] + 80).all()
    tray = maps.color[~footprint(center, half, grow_px=8)]
    assert tray.max() < 60


@pytest.mark.parametrize("xy", [(0.0, 0.0), (0.15, -0.12), (-0.18, 0.17), (0.1, 0.2)])
def test_part_appears_where_the_workspace_mapping_predicts(world, camera, xy):
    body = add_box(world, [0.01, 0.01, 0.01], [*xy, 0.01], [0.8, 0.8, 0.8, 1])
    maps = observe(world, camera)
    rows, cols = np.nonzero(maps.body == body)
    row, col = WS.pixel_of(*xy)
    assert abs(rows.mean() - row) <= 1.0 and abs(cols.mean() - col) <= 1.0
    x, y = WS.position_of(rows.mean(), cols.mean())  # the mask's centroid, back in metres
    assert abs(x - xy[0]) < 0.002 and abs(y - xy[1]) < 0.002


def test_the_workspace_ends_at_its_bounds_and_below_a_quarter_metre(world, camera):
    # 0.448 m square about (0, 0) at 2 mm a cell: x and y in [-0.224, 0.224]. A 9 mm cube at
    # (0.2195, -0.2195) covers x in [0.215, 0.224] and y in [-0.224, -0.215]: columns and rows
    # 220-223 whole (the grid's last four; 219 half). A plate at 0.3 m (above the 0.25 m the scene
    # may reach, where the gripper and the camera are) is not the scene: away from the cube, 0
    cube = add_box(world, [0.0045, 0.0045, 0.005], [0.2195, -0.2195, 0.005], [0.8, 0.8, 0.8, 1])
    add_box(world, [0.02, 0.02, 0.002], [0.0, 0.0, 0.3], [0.8, 0.8, 0.8, 1])
    maps = observe(world, camera)
    assert (maps.body[220:224, 220:224] == cube).all()
    np.testing.assert_allclose(maps.depth[220:224, 220:224], 0.01, atol=0.002)
    assert np.abs(maps.depth[:218]).max() < 0.002 and np.abs(maps.depth[:, :218]).max() < 0.002


def test_camera_sees_the_whole_workspace(camera):
    x_min, x_max, y_min, y_max = WS.bounds
    corners = np.array([[x, y, z] for x in (x_min, x_max) for y in (y_min, y_max) for z in (0.0, 0.1)])
    u, v = camera.pixel_of(corners)
    cfg = DEFAULT_WORLD.camera
    assert (u > 0).all() and (u < cfg.width).all() and (v > 0).all() and (v < cfg.height).all()
    # oblique: the optical axis is well away from vertical
    forward = cfg.rotation_world_camera()[:, 2]
    assert 15 < np.degrees(np.arccos(-forward[2])) < 45


@pytest.mark.parametrize("objects", ["seen", "unseen"])
@pytest.mark.parametrize("scenario", ["scattered", "cluttered"])
def test_otsu_foreground_agrees_with_the_segmentation(world, camera, objects, scenario):
    """The tray (docs/design.md#tray-and-gripper) is darker than every part, so Otsu's foreground is the parts."""
    seed = eval_seeds(load_scenario(scenario))[0]
    scene = Scene.from_json(fixed_scene_path(scenario, objects, seed).read_text())
    bodies = build_scene(world, scene, load_object_set(objects))
    maps = observe(world, camera)
    binary = binarize(maps.color)  # B(I), as DEG reads it: Otsu with its floor
    truth = np.isin(maps.body, bodies)
    assert truth.sum() > 100
    assert (binary == truth).mean() >= 0.98


def test_otsu_separates_random_block_colors(world, camera):
    from fagl_bench.sim.camera import Camera
    from fagl_bench.sim.scenes import generate_scene

    blocks = load_object_set("blocks")
    generate_scene(world, Camera(DEFAULT_WORLD.camera), load_scenario("scattered"), blocks, seed=5)
    maps = observe(world, camera)
    truth = np.isin(maps.body, list(world.parts))
    assert (binarize(maps.color) == truth).mean() >= 0.98


def _floor_pixels_per_cell(camera, z: float = 0.0) -> np.ndarray:
    """How many rendered pixels' rays meet the plane at height z inside each heightmap cell."""
    eye = np.asarray(DEFAULT_WORLD.camera.eye, dtype=np.float64)
    rays = camera._rays_world.astype(np.float64)
    points = eye + rays * ((z - eye[2]) / rays[:, 2])[:, None]
    rows, cols = WS.pixel_of(points[:, 0], points[:, 1])
    inside = (rows >= 0) & (rows < WS.pixels) & (cols >= 0) & (cols < WS.pixels)
    return np.bincount(rows[inside] * WS.pixels + cols[inside], minlength=WS.pixels**2)


def test_the_rendered_window_gives_every_cell_a_pixel(camera):
    width, height = camera.width, camera.height
    assert width * height < 0.55 * DEFAULT_WORLD.camera.width * DEFAULT_WORLD.camera.height
    assert _floor_pixels_per_cell(camera).min() >= 1  # the tray floor, the sparsest surface
    x_min, x_max, y_min, y_max = WS.bounds  # and the window holds the workspace with 10 cm tall parts
    corners = np.array([[x, y, z] for x in (x_min, x_max) for y in (y_min, y_max) for z in (0.0, 0.1)])
    u, v = camera.pixel_of(corners)
    (u0, v0, u1, v1) = DEFAULT_WORLD.camera.render_window
    assert (u > u0).all() and (u < u1).all() and (v > v0).all() and (v < v1).all()


def test_the_rendered_window_sees_what_the_full_frame_sees(world, camera):
    from dataclasses import replace

    from fagl_bench.sim.camera import Camera

    full = Camera(replace(DEFAULT_WORLD.camera, render_window=(0, 0, 640, 480), render_scale=(1.0, 1.0)))
    seed = eval_seeds(load_scenario("cluttered"))[0]
    scene = Scene.from_json(fixed_scene_path("cluttered", "seen", seed).read_text())
    build_scene(world, scene, load_object_set("seen"))
    a, b = observe(world, full), observe(world, camera)
    assert (np.abs(a.depth - b.depth) < 0.001).mean() > 0.99
    assert (a.body == b.body).mean() > 0.99
