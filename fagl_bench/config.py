"""Typed settings of the world: workspace, camera, physics. One object each, shared by all parts.

Frames: world Z is up; the tray floor's top surface is z = 0 and the workspace is the square
[-0.224, 0.224] m x [-0.224, 0.224] m around the origin. Heightmap pixel (row i, column j) covers
x = x_min + (j + 0.5) * res and y = y_max - (i + 0.5) * res, so a heightmap PNG is the true top
view (x to the right, y up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class WorkspaceConfig:
    """The square workspace and its heightmap grid (paper: 224 x 224 at 2 mm/px)."""

    size_m: float = 0.448
    pixels: int = 224
    center_xy: tuple[float, float] = (0.0, 0.0)
    max_height_m: float = 0.25  # points above this are not the scene (the gripper, the camera)

    @property
    def resolution_m(self) -> float:
        return self.size_m / self.pixels

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) in metres."""
        cx, cy = self.center_xy
        h = self.size_m / 2
        return cx - h, cx + h, cy - h, cy + h

    def pixel_of(self, x: np.ndarray | float, y: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """World (x, y) to integer heightmap (row, column); may fall outside the grid."""
        x_min, _, _, y_max = self.bounds
        col = np.floor((np.asarray(x) - x_min) / self.resolution_m).astype(np.int64)
        row = np.floor((y_max - np.asarray(y)) / self.resolution_m).astype(np.int64)
        return row, col

    def position_of(self, row: np.ndarray | float, col: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Heightmap (row, column) to the world (x, y) of the pixel's centre."""
        x_min, _, _, y_max = self.bounds
        x = x_min + (np.asarray(col) + 0.5) * self.resolution_m
        y = y_max - (np.asarray(row) + 0.5) * self.resolution_m
        return x, y


@dataclass(frozen=True)
class CameraConfig:
    """A fixed eye-to-hand RGB-D camera with RealSense-D415-like colour intrinsics at 640 x 480."""

    width: int = 640
    height: int = 480
    fx: float = 616.0
    fy: float = 616.0
    cx: float = 320.0
    cy: float = 240.0
    eye: tuple[float, float, float] = (0.0, -0.30, 0.62)  # oblique: about 64 deg above the tray
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    near_m: float = 0.1
    far_m: float = 2.0
    light_direction: tuple[float, float, float] = (0.2, -0.4, 1.0)
    ambient: float = 0.65
    diffuse: float = 0.35
    specular: float = 0.0
    # What is rendered (docs/design.md#camera): the window of the full image (u0, v0, u1, v1) that
    # sees the workspace and parts up to 10 cm tall on it, its columns and rows scaled so that
    # every 2 mm heightmap cell still gets at least one pixel (the far edge is the sparsest):
    # 376 x 416 pixels, 51 % of the full frame, through an off-axis projection.
    render_window: tuple[int, int, int, int] = (40, 18, 600, 455)
    render_scale: tuple[float, float] = (0.67, 0.95)

    @property
    def fov_y_deg(self) -> float:
        return math.degrees(2.0 * math.atan(self.height / (2.0 * self.fy)))

    @property
    def rendered(self) -> tuple[int, int, float, float, float, float]:
        """(width, height, fx, fy, cx, cy) of the rendered window, in its own pixels."""
        (u0, v0, u1, v1), (sx, sy) = self.render_window, self.render_scale
        left, top = math.floor(u0 * sx), math.floor(v0 * sy)
        width, height = math.ceil(u1 * sx) - left, math.ceil(v1 * sy) - top
        return width, height, self.fx * sx, self.fy * sy, self.cx * sx - left, self.cy * sy - top

    def rotation_world_camera(self) -> np.ndarray:
        """Columns are the camera's x (right), y (down) and z (forward) axes in the world."""
        eye, target = np.asarray(self.eye), np.asarray(self.target)
        forward = target - eye
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        return np.stack([right, down, forward], axis=1)


@dataclass(frozen=True)
class PhysicsConfig:
    """Fixed physics settings (docs/design.md#physics); all of them go into each run's manifest."""

    time_step_s: float = 1.0 / 240.0
    solver_iterations: int = 150
    gravity: float = -9.81
    deterministic_overlapping_pairs: int = 1
    cone_friction: int = 0  # pyramid (two-direction) friction: 40 % cheaper per step than the cone
    solver_residual_threshold: float = 1e-4  # the solver stops early once contacts are this well resolved
    tray_lateral_friction: float = 0.5
    tray_spinning_friction: float = 0.002
    tray_rolling_friction: float = 0.0005
    tray_wall_height_m: float = 0.03
    tray_color: tuple[float, float, float, float] = (0.13, 0.13, 0.15, 1.0)
    settle_linear_mps: float = 0.005  # a scene is settled when every part moves slower than this
    settle_angular_rps: float = 0.05
    settle_max_steps: int = 1200  # every loop is capped in simulation steps, never in wall time

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class WorldConfig:
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)


DEFAULT_WORLD = WorldConfig()

# Seeds: training scenes draw from [0, TEST_SEED_BASE); evaluation scenes from TEST_SEED_BASE up.
TEST_SEED_BASE = 1_000_000

# A heightmap cell higher than this above the tray floor shows a part (what methods may read
# from the depth image alone: random's and FC-GQ-CNN's sampling, the grasp space of `--explore
# parts`).
PART_HEIGHT_M = 0.003


@dataclass(frozen=True)
class GripperConfig:
    max_opening_m: float = 0.085
    finger_length_m: float = 0.055  # from the palm's underside to the fingertip
    finger_thickness_m: float = 0.008  # along the closing direction
    finger_width_m: float = 0.020
    palm_half_extents_m: tuple[float, float, float] = (0.0625, 0.015, 0.012)
    palm_mass_kg: float = 0.6
    finger_mass_kg: float = 0.05
    finger_force_n: float = 40.0
    finger_speed_mps: float = 0.30
    center_lead_m: float = 0.0005
    pad_friction: float = 1.5
    constraint_force_n: float = 400.0
    home: tuple[float, float, float] = (0.0, 0.42, 0.40)  # out of the camera's view
    move_speed_mps: float = 0.50
    lift_height_m: float = 0.06  # the approach height l above the grasp point T
    grasp_depth_m: float = 0.022  # how far below the surface at (x, y) the fingertips go
    min_tip_height_m: float = 0.002  # fingertips never aimed lower than this above the floor


@dataclass(frozen=True)
class RssConfig:
    clearance_m: float = 0.03  # free-space jumps end this far above the highest point seen
    lift_check_m: float = 0.02  # a part counts as lifted if it rose this much
    move_steps: int = 400  # cap per straight-line move
    settle_steps: int = 480  # cap on letting the scene come to rest before O^+
    success: str = "strict"  # the success rule: strict or paper (SUCCESS_RULES)
