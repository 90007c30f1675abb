"""The one rule for a grasp at a heightmap cell, which every pixel-wise method and the
restorative manipulation share: where the fingertips go for (row, column, angle index).
Geometry only: the heightmap and the gripper's dimensions, no simulator.
"""

from __future__ import annotations

import numpy as np

from fagl_bench.config import GripperConfig
from fagl_bench.types import Grasp


def grasp_at_pixel(depth, row, col, angle_index, n_angles, workspace, gripper: GripperConfig) -> Grasp:
    """The grasp at a heightmap cell: fingertips `grasp_depth` below the surface seen there, but
    never lower than `min_tip_height` above the floor, nor so low that the palm would meet the
    highest point within the open jaws' reach (the fingers are only `finger_length` long)."""
    x, y = workspace.position_of(row, col)
    surface = float(depth[row, col])
    reach = int(np.ceil((gripper.max_opening_m / 2 + gripper.finger_thickness_m) / workspace.resolution_m))
    window = depth[max(row - reach, 0) : row + reach + 1, max(col - reach, 0) : col + reach + 1]
    palm_floor = float(window.max()) - gripper.finger_length_m + 0.005
    z = max(surface - gripper.grasp_depth_m, gripper.min_tip_height_m, palm_floor)
    phi = 2 * np.pi * angle_index / n_angles
    return Grasp(float(x), float(y), z, float(phi), gripper.max_opening_m, (int(row), int(col), int(angle_index)))
