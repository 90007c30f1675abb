"""The fixed RGB-D camera and the vertical projection of its point cloud into heightmaps.

`Camera.capture` renders colour, depth and segmentation with PyBullet's CPU renderer, only the
window of the frame that sees the workspace and at the coarsest resolution that still gives
every heightmap cell a pixel (`CameraConfig.render_window`, an off-axis projection);
`project_heightmaps` back-projects the depth image to world points and keeps, for every 2 mm
cell of the workspace, the highest point (its height above the tray floor, its colour and the
body it belongs to). Cells the camera cannot see (occlusion shadows) stay empty: height 0,
colour black, body -1. Cells left empty only by sampling aliasing (at least 6 of 8 neighbours
seen) take the neighbour of median height.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import cv2
import numpy as np

from fagl_bench.config import PART_HEIGHT_M, CameraConfig, WorkspaceConfig
from fagl_bench.sim.bullet import p


@dataclass(frozen=True)
class Capture:
    """One camera frame: rgb (H, W, 3) uint8, depth (H, W) float32 metres along the optical axis,
    body (H, W) int32 id of the body seen at each pixel (-1: nothing)."""

    rgb: np.ndarray
    depth: np.ndarray
    body: np.ndarray


@dataclass(frozen=True)
class Heightmaps:
    """Vertical projections over the workspace grid: color (P, P, 3) uint8, depth (P, P) float32
    metres above the tray floor, body (P, P) int32 (simulator truth, for tests and metrics only),
    and the camera frame they were projected from (what `run --save-captures` writes)."""

    color: np.ndarray
    depth: np.ndarray
    body: np.ndarray
    capture: Capture | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Pinhole:
    """A pinhole depth camera as a capture folder records it: image size, intrinsics K (3 x 3) and
    the camera-to-world pose (4 x 4, OpenCV optical axes: x right, y down, z forward). Depth is
    metres along the optical axis (z), as a RealSense or ROS (REP 118) gives it."""

    width: int
    height: int
    intrinsics: np.ndarray
    pose: np.ndarray

    @cached_property
    def _rays_world(self) -> np.ndarray:
        (fx, _, cx), (_, fy, cy) = self.intrinsics[0], self.intrinsics[1]
        u, v = np.meshgrid(np.arange(self.width) + 0.5, np.arange(self.height) + 0.5)
        rays = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)], axis=-1).reshape(-1, 3)
        return (rays @ self.pose[:3, :3].T).astype(np.float32)  # scaled by depth along the axis

    @cached_property
    def _ray_columns(self) -> tuple[np.ndarray, ...]:
        return tuple(np.ascontiguousarray(self._rays_world[:, k]) for k in range(3))

    def world_xyz(self, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Back-project a depth image to the world x, y and z of its H*W points, three contiguous
        float32 arrays (inf where nothing was seen)."""
        flat, origin = depth.reshape(-1), self.pose[:3, 3].astype(np.float32)
        x, y, z = (ray * flat + origin[k] for k, ray in enumerate(self._ray_columns))
        return x, y, z


class Camera:
    def __init__(self, config: CameraConfig):
        self.config = config
        cfg = config
        self._rotation = cfg.rotation_world_camera()
        self._view = p.computeViewMatrix(cfg.eye, cfg.target, [0, 0, 1])
        self.width, self.height, fx, fy, cx, cy = cfg.rendered
        near = cfg.near_m  # the window's frustum at the near plane (image rows grow downwards)
        left, right = -cx / fx * near, (self.width - cx) / fx * near
        top, bottom = cy / fy * near, -(self.height - cy) / fy * near
        self._projection = p.computeProjectionMatrix(left, right, bottom, top, near, cfg.far_m)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = self._rotation, cfg.eye
        self.pinhole = Pinhole(self.width, self.height, np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]), pose)
        self._rays_world = self.pinhole._rays_world

    def capture(self, client) -> Capture:
        cfg = self.config
        width, height = self.width, self.height
        _, _, rgba, depth_buffer, seg = client.getCameraImage(
            width,
            height,
            self._view,
            self._projection,
            shadow=0,
            lightDirection=cfg.light_direction,
            lightAmbientCoeff=cfg.ambient,
            lightDiffuseCoeff=cfg.diffuse,
            lightSpecularCoeff=cfg.specular,
            renderer=p.ER_TINY_RENDERER,
        )
        rgba = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)
        buffer = np.asarray(depth_buffer, dtype=np.float32).reshape(height, width)
        near, far = cfg.near_m, cfg.far_m
        depth = far * near / (far - (far - near) * buffer)
        depth[buffer >= 1.0] = np.inf  # nothing rendered there
        body = np.asarray(seg, dtype=np.int32).reshape(height, width)
        return Capture(np.ascontiguousarray(rgba[..., :3]), depth.astype(np.float32), body)

    def world_xyz(self, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.pinhole.world_xyz(depth)

    def pixel_of(self, points_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project world points to (u, v) pixel coordinates (columns, rows) of the full frame."""
        cam = (np.atleast_2d(points_world) - np.asarray(self.config.eye)) @ self._rotation
        u = self.config.fx * cam[:, 0] / cam[:, 2] + self.config.cx
        v = self.config.fy * cam[:, 1] / cam[:, 2] + self.config.cy
        return u, v


def project_heightmaps(capture: Capture, camera: Camera | Pinhole, workspace: WorkspaceConfig) -> Heightmaps:
    """The heightmaps of a frame seen by `camera` (the simulated one or a capture folder's)."""
    n = workspace.pixels
    x, y, z = camera.world_xyz(capture.depth)
    with np.errstate(invalid="ignore"):  # no reading (inf) gives no point: dropped by `keep`
        row, col = workspace.pixel_of(x, y)
    keep = np.isfinite(z) & (row >= 0) & (row < n) & (col >= 0) & (col < n) & (z <= workspace.max_height_m)
    idx = np.flatnonzero(keep)
    cell = (row[idx] * n + col[idx]).astype(np.uint16 if n * n <= 65536 else np.int64)
    order = np.argsort(cell, kind="stable")  # a radix sort for 16-bit keys: linear time
    cell_sorted, z_sorted = cell[order], z[idx][order]
    starts = np.flatnonzero(np.r_[True, cell_sorted[1:] != cell_sorted[:-1]])
    peak = np.repeat(np.maximum.reduceat(z_sorted, starts), np.diff(np.r_[starts, len(order)]))
    at_top = np.flatnonzero(z_sorted == peak)
    top_cells = cell_sorted[at_top]
    first = np.r_[True, top_cells[1:] != top_cells[:-1]]  # one highest point per cell
    winners = idx[order[at_top[first]]]
    cells = top_cells[first].astype(np.int64)

    height = np.zeros(n * n, dtype=np.float32)
    color = np.zeros((n * n, 3), dtype=np.uint8)
    body = np.full(n * n, -1, dtype=np.int32)
    seen = np.zeros(n * n, dtype=bool)
    height[cells] = np.maximum(z[winners], 0.0)
    color[cells] = capture.rgb.reshape(-1, 3)[winners]
    body[cells] = capture.body.reshape(-1)[winners]
    seen[cells] = True
    maps = [height.reshape(n, n), color.reshape(n, n, 3), body.reshape(n, n)]
    _fill_aliasing_holes(maps, seen.reshape(n, n))
    return Heightmaps(color=maps[1], depth=maps[0], body=maps[2], capture=capture)


def median_filtered(capture: Capture, size: int) -> Capture:
    """The frame with its depth image passed through a size x size median filter (cv2 takes 3 or 5
    on float32). Pixels with no reading enter the filter as 0 and keep no reading after it."""
    valid = np.isfinite(capture.depth)
    smooth = cv2.medianBlur(np.where(valid, capture.depth, 0).astype(np.float32), size)
    return replace(capture, depth=np.where(valid, smooth, np.inf).astype(np.float32))


PART_MIN_CELLS = 20  # 80 mm^2; the smallest part's top view (the dowel pin's) is 180 cells


def noisy_part_cells(depth: np.ndarray) -> np.ndarray:
    """The cells that show a part, read through a noisy camera (docs/design.md#noisy-part-cells): on the depth
    heightmap of the median-filtered frame, the cells above PART_HEIGHT_M, opened with a 3 x 3
    square (a cell of noise standing alone is not a part) and kept where at least PART_MIN_CELLS
    of them join (8-connected)."""
    above = (depth > PART_HEIGHT_M).astype(np.uint8)
    opened = cv2.morphologyEx(above, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    _, label, stats, _ = cv2.connectedComponentsWithStats(opened, connectivity=8)
    keep = stats[:, cv2.CC_STAT_AREA] >= PART_MIN_CELLS
    keep[0] = False  # the background
    return keep[label]


def _fill_aliasing_holes(maps: list[np.ndarray], seen: np.ndarray) -> None:
    """Fill unseen cells with at least 6 seen neighbours from their median-height neighbour, in place.

    The median (not the highest) keeps a part's edge from growing into a hole beside it.
    """
    n = seen.shape[0]
    pad_h = np.pad(np.where(seen, maps[0], np.nan), 1, constant_values=np.nan)
    shifts = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
    neighbour_h = np.stack([pad_h[1 + dr : 1 + dr + n, 1 + dc : 1 + dc + n] for dr, dc in shifts])
    holes = (~seen) & ((~np.isnan(neighbour_h)).sum(axis=0) >= 6)
    if not holes.any():
        return
    rows, cols = np.nonzero(holes)
    around = neighbour_h[:, rows, cols]  # (8, holes)
    median = np.nanmedian(around, axis=0)
    best = np.nanargmin(np.abs(around - median), axis=0)
    offsets = np.array(shifts)[best]
    src_r, src_c = rows + offsets[:, 0], cols + offsets[:, 1]
    for m in maps:
        m[rows, cols] = m[src_r, src_c]


def observe(world, camera: Camera) -> Heightmaps:
    """Render the world from the fixed camera and project the heightmaps."""
    return project_heightmaps(camera.capture(world.client), camera, world.config.workspace)


def depth_colormap(depth: np.ndarray, max_height_m: float = 0.1) -> np.ndarray:
    """A depth heightmap as a BGR image (OpenCV's turbo colormap, 0 to `max_height_m`)."""
    import cv2

    scaled = np.clip(depth / max_height_m, 0.0, 1.0)
    return cv2.applyColorMap((scaled * 255).astype(np.uint8), cv2.COLORMAP_TURBO)
