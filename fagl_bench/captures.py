"""Capture folders: one camera frame as files that a real robot can write too (docs/design.md#captures).

A capture folder holds

- `color.png`: 8-bit RGB;
- `depth.png`: 16-bit unsigned, `depth_scale` metres per unit along the optical axis, 0 = no
  reading (the OpenNI form of ROS REP 118); and/or `depth.npy`: float metres (0 or not finite =
  no reading, the 32-bit float form). When both are there `depth.npy` is read: `run
  --save-captures` writes it beside the 16-bit copy because it is, to the bit, what was measured;
- `camera.json`: `intrinsics` (3 x 3), `pose` (4 x 4 camera-to-world, OpenCV optical axes),
  `depth_scale` (metres per unit of depth.png) and `workspace`: `bounds` [[x_min, x_max],
  [y_min, y_max], [z_min, z_max]] (metres, world frame; z_min is the floor heights are measured
  from, z_max the highest point kept) and `cell_m`, the heightmap's cell size. The grid must be
  square with a whole number of cells.

A VPG log (the visual-pushing-grasping logger's folders) is read where it lies: the frame of
iteration N is `data/color-images/NNNNNN.0.color.png` and `data/depth-images/NNNNNN.0.depth.png`
(uint16, 0.1 mm: VPG applies its calibrated depth scale before saving), with
`info/camera-intrinsics.txt`, `camera-pose.txt`, `heightmap-boundaries.txt` and
`heightmap-resolution.txt`. The frame after iteration N's action is iteration N + 1's.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from fagl_bench.config import WorkspaceConfig
from fagl_bench.errors import FaglError
from fagl_bench.sim.camera import Capture, Heightmaps, Pinhole, median_filtered, project_heightmaps

SAVED_DEPTH_SCALE = 1e-4  # metres per unit of the depth.png a run saves (VPG's 0.1 mm)
VPG_DEPTH_SCALE = 1e-4
BOUNDS = "[[x_min, x_max], [y_min, y_max], [z_min, z_max]]"
RIGID_TOLERANCE = 1e-4  # how far R^T R may be from I (and det R from 1) in a camera pose


@dataclass(frozen=True)
class Frame:
    """A capture as read: the frame, the camera that took it and the grid to project it on."""

    capture: Capture
    camera: Pinhole
    workspace: WorkspaceConfig
    where: str

    def heightmaps(self) -> Heightmaps:
        """The heightmaps of the frame, by the projection every run uses (`project_heightmaps`)."""
        return project_heightmaps(self.capture, self.camera, self.workspace)

    def median_filtered(self, size: int) -> Frame:
        """The frame with its depth image median-filtered (the `-med` DEG, docs/design.md#median-filtered-deg)."""
        return replace(self, capture=median_filtered(self.capture, size))


# --- writing -------------------------------------------------------------------------------


def camera_record(camera: Pinhole, workspace: WorkspaceConfig, depth_scale: float = SAVED_DEPTH_SCALE) -> dict:
    """camera.json's content for a camera and a heightmap grid whose floor is z = 0."""
    x_min, x_max, y_min, y_max = workspace.bounds
    return {
        "intrinsics": np.asarray(camera.intrinsics, dtype=float).tolist(),
        "pose": np.asarray(camera.pose, dtype=float).tolist(),
        "depth_scale": depth_scale,
        "workspace": {
            "bounds": [[x_min, x_max], [y_min, y_max], [0.0, workspace.max_height_m]],
            "cell_m": workspace.resolution_m,
        },
    }


def write_capture(folder: Path, capture: Capture, camera: Pinhole, workspace: WorkspaceConfig) -> None:
    """Write a frame as a capture folder: color.png, depth.png (0.1 mm), depth.npy and camera.json."""
    folder.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(folder / "color.png"), cv2.cvtColor(capture.rgb, cv2.COLOR_RGB2BGR))
    units = np.where(np.isfinite(capture.depth), np.round(capture.depth / SAVED_DEPTH_SCALE), 0)
    cv2.imwrite(str(folder / "depth.png"), np.where(units <= 65535, units, 0).astype(np.uint16))
    np.save(folder / "depth.npy", capture.depth.astype(np.float32))
    (folder / "camera.json").write_text(json.dumps(camera_record(camera, workspace), indent=1) + "\n")


# --- reading -------------------------------------------------------------------------------


def read_capture(folder: Path) -> Frame:
    """A capture folder, checked: every problem is one FaglError line naming the file."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FaglError(f"capture {folder}: no such folder")
    record = _read_json(folder / "camera.json")
    scale = record.get("depth_scale")
    if not isinstance(scale, (int, float)) or isinstance(scale, bool) or scale <= 0:
        raise FaglError(f"{folder / 'camera.json'}: depth_scale must be a positive number of metres, got {scale!r}")
    rgb = _read_color(folder / "color.png")
    if (folder / "depth.npy").exists():
        depth = _metres_from_float(folder / "depth.npy")
    else:
        depth = _metres_from_16_bit(folder / "depth.png", scale)
    camera, workspace = _camera_of(record, rgb.shape, folder / "camera.json")
    return Frame(_capture(rgb, depth, folder), camera, workspace, str(folder))


def read_vpg_log(log: Path, iteration: int) -> tuple[Frame, Frame]:
    """Iteration N of a VPG log as (before, after): the frames of iterations N and N + 1."""
    log = Path(log)
    if iteration < 0:
        raise FaglError(f"--iteration must not be negative, got {iteration}")
    info = log / "info"
    intrinsics = _read_text_matrix(info / "camera-intrinsics.txt")
    pose = _read_text_matrix(info / "camera-pose.txt")
    bounds = _read_text_matrix(info / "heightmap-boundaries.txt")
    cell = _read_text_matrix(info / "heightmap-resolution.txt").reshape(-1)
    if cell.size != 1:
        raise FaglError(f"{info / 'heightmap-resolution.txt'}: expected one number, got {cell.size}")
    record = {"intrinsics": intrinsics.tolist(), "pose": pose.tolist(), "depth_scale": VPG_DEPTH_SCALE}
    record["workspace"] = {"bounds": bounds.tolist(), "cell_m": float(cell[0])}
    frames = []
    for n in (iteration, iteration + 1):
        rgb = _read_color(log / "data" / "color-images" / f"{n:06d}.0.color.png")
        depth = _metres_from_16_bit(log / "data" / "depth-images" / f"{n:06d}.0.depth.png", VPG_DEPTH_SCALE)
        camera, workspace = _camera_of(record, rgb.shape, info)
        where = f"{log} iteration {n}"
        frames.append(Frame(_capture(rgb, depth, where), camera, workspace, where))
    return frames[0], frames[1]


def check_pair(before: Frame, after: Frame) -> None:
    """I^- and I^+ must be the same size and be projected on the same grid."""
    if before.capture.rgb.shape != after.capture.rgb.shape:
        sizes = _size(before.capture.depth), _size(after.capture.depth)
        raise FaglError(f"{before.where} is {sizes[0]} but {after.where} is {sizes[1]}: I^- and I^+ must match")
    if before.workspace != after.workspace:
        raise FaglError(f"{before.where} and {after.where} give different workspace bounds or cell sizes")


def _capture(rgb: np.ndarray, depth: np.ndarray, where) -> Capture:
    if rgb.shape[:2] != depth.shape:
        raise FaglError(f"{where}: the color image is {_size(rgb)} but the depth image is {_size(depth)}")
    return Capture(rgb, depth, np.full(depth.shape, -1, np.int32))  # no segmentation off the simulator


def _size(image: np.ndarray) -> str:
    return f"{image.shape[1]} x {image.shape[0]}"


def _read_json(path: Path) -> dict:
    if not path.exists():
        raise FaglError(f"{path}: no such file")
    try:
        record = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise FaglError(f"{path}: not readable JSON ({error})") from None
    if not isinstance(record, dict):
        raise FaglError(f"{path}: expected a JSON object")
    return record


def _read_image(path: Path) -> np.ndarray:
    if not path.exists():
        raise FaglError(f"{path}: no such file")
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise FaglError(f"{path}: not a readable image")
    return image


def _read_color(path: Path) -> np.ndarray:
    image = _read_image(path)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] not in (3, 4):
        raise FaglError(f"{path}: a color image must be 8-bit RGB, got {_describe(image)}")
    return np.ascontiguousarray(cv2.cvtColor(image[..., :3], cv2.COLOR_BGR2RGB))


def _metres_from_16_bit(path: Path, scale: float) -> np.ndarray:
    raw = _read_image(path)
    if raw.dtype != np.uint16 or raw.ndim != 2:
        wanted = "16-bit with one channel (or a float depth.npy)"
        raise FaglError(f"{path}: a depth image must be {wanted}, got {_describe(raw)}")
    depth = raw.astype(np.float32) * np.float32(scale)
    depth[raw == 0] = np.inf
    return depth


def _metres_from_float(path: Path) -> np.ndarray:
    try:
        depth = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as error:
        raise FaglError(f"{path}: not a readable .npy array ({error})") from None
    if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
        raise FaglError(f"{path}: a float depth image must be a 2-D float array of metres, got {_describe(depth)}")
    depth = depth.astype(np.float32)
    depth[~np.isfinite(depth) | (depth <= 0)] = np.inf
    return depth


def _describe(image: np.ndarray) -> str:
    channels = 1 if image.ndim == 2 else image.shape[2] if image.ndim == 3 else None
    return f"{image.dtype} with {channels} channel(s)" if channels else f"{image.dtype} of shape {image.shape}"


def _read_text_matrix(path: Path) -> np.ndarray:
    if not path.exists():
        raise FaglError(f"{path}: no such file")
    try:
        return np.loadtxt(path, dtype=float, ndmin=2)
    except ValueError as error:
        raise FaglError(f"{path}: not a matrix of numbers ({error})") from None


def _camera_of(record: dict, image_shape: tuple, where: Path) -> tuple[Pinhole, WorkspaceConfig]:
    """The camera and heightmap grid of a camera record, checked; the pose is moved so that the
    workspace floor (z_min) is z = 0, as the projection measures heights from there."""
    intrinsics = _matrix(record, "intrinsics", (3, 3), where)
    if intrinsics[0, 0] <= 0 or intrinsics[1, 1] <= 0 or not np.allclose(intrinsics[2], [0, 0, 1]):
        raise FaglError(f"{where}: intrinsics must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0")
    pose = _matrix(record, "pose", (4, 4), where)
    rotation = pose[:3, :3]
    rigid = np.allclose(rotation.T @ rotation, np.eye(3), atol=RIGID_TOLERANCE)
    if not rigid or abs(np.linalg.det(rotation) - 1) > RIGID_TOLERANCE or not np.allclose(pose[3], [0, 0, 0, 1]):
        raise FaglError(f"{where}: pose is not a rigid transform (a rotation and a translation, last row 0 0 0 1)")
    workspace, floor = _workspace_of(record.get("workspace"), where)
    if floor:
        pose = pose.copy()
        pose[2, 3] -= floor
    return Pinhole(image_shape[1], image_shape[0], intrinsics, pose), workspace


def _matrix(record: dict, key: str, shape: tuple[int, int], where) -> np.ndarray:
    try:
        value = np.asarray(record.get(key), dtype=float)
    except (TypeError, ValueError):
        raise FaglError(f"{where}: {key} must be a {shape[0]} x {shape[1]} matrix of numbers") from None
    if value.shape != shape or not np.isfinite(value).all():
        got = " x ".join(map(str, value.shape)) or "a scalar"
        raise FaglError(f"{where}: {key} must be {shape[0]} x {shape[1]}, got {got}")
    return value


def _workspace_of(record, where) -> tuple[WorkspaceConfig, float]:
    """The square heightmap grid of a workspace record, and its floor height z_min."""
    if not isinstance(record, dict):
        raise FaglError(f"{where}: workspace must hold bounds {BOUNDS} and cell_m")
    bounds = _matrix(record, "bounds", (3, 2), where)
    cell = record.get("cell_m")
    if not isinstance(cell, (int, float)) or isinstance(cell, bool) or cell <= 0:
        raise FaglError(f"{where}: workspace cell_m must be a positive number of metres, got {cell!r}")
    (x_min, x_max), (y_min, y_max), (z_min, z_max) = bounds
    width, depth, cells = x_max - x_min, y_max - y_min, (x_max - x_min) / cell
    if min(width, depth, z_max - z_min) <= 0:
        raise FaglError(f"{where}: workspace bounds must be {BOUNDS}, each min below its max")
    if abs(width - depth) > 1e-9 or abs(cells - round(cells)) > 1e-6:
        shape = f"{width:g} x {depth:g} m, {cells:g} cells across"
        raise FaglError(f"{where}: the workspace must be square with a whole number of cells ({shape})")
    centre = ((x_min + x_max) / 2, (y_min + y_max) / 2)
    grid = WorkspaceConfig(size_m=float(width), pixels=round(cells), center_xy=centre, max_height_m=z_max - z_min)
    return grid, z_min
