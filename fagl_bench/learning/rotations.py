"""Turning heightmaps and affordance maps about a point, in the workspace's convention.

A scene turned by theta (radians, counterclockwise in the world frame, from +x towards +y) moves
the cell at offset (u, v) = (col - c, row - c) from the centre to (u cos + v sin, -u sin + v cos):
image rows grow towards -y, so a world turn is clockwise-looking in (col, row). A grasp at angle
phi closes along world (cos phi, sin phi); turning the scene by -phi makes it close along +x,
the image's columns, which is how the rotation-based methods (VGL, AIN, FC-GQ-CNN) see every
grasp: horizontally. Cells turned in from outside the image read 0.
"""

from __future__ import annotations

import math

import torch
from torch.nn import functional

N_ROTATIONS = 16  # the turned inputs of the rotation-based peers (VGL, AIN): 22.5 degrees apart


def _affine(theta: torch.Tensor, scale_x, scale_y, tx, ty) -> torch.Tensor:
    cos, sin = torch.cos(theta), torch.sin(theta)
    return torch.stack(
        [torch.stack([cos * scale_x, -sin * scale_x, tx], 1), torch.stack([sin * scale_y, cos * scale_y, ty], 1)], 1
    )


def angles_of(indices, n_angles: int, span: float = 2 * math.pi) -> torch.Tensor:
    """Grasp angles (rad) of angle indices: `n_angles` steps over `span` (360 degrees by default)."""
    return torch.as_tensor(indices).float() * (span / n_angles)


def rotate(x: torch.Tensor, theta: torch.Tensor | float, mode: str = "bilinear") -> torch.Tensor:
    """Each image of (B, C, H, W) turned by its theta about the image centre."""
    b, _, h, w = x.shape
    theta = torch.as_tensor(theta, dtype=x.dtype, device=x.device)
    theta = theta.expand(b) if theta.dim() == 0 else theta.to(x.device, x.dtype)
    zero = torch.zeros_like(theta)
    affine = _affine(theta, 1.0, 1.0, zero, zero)
    grid = functional.affine_grid(affine, [b, 1, h, w], align_corners=False)
    return functional.grid_sample(x, grid, mode=mode, padding_mode="zeros", align_corners=False)


def crop(x: torch.Tensor, rows, cols, theta: torch.Tensor, size: int) -> torch.Tensor:
    """(B, C, size, size) windows of (B, C, H, W), each centred on its (row, col) of the scene turned
    by its theta about that cell: with theta = -phi the grasp at the centre closes along the columns."""
    b, _, h, w = x.shape
    rows = torch.as_tensor(rows, dtype=x.dtype, device=x.device)
    cols = torch.as_tensor(cols, dtype=x.dtype, device=x.device)
    tx = (cols + 0.5) * 2 / w - 1
    ty = (rows + 0.5) * 2 / h - 1
    affine = _affine(torch.as_tensor(theta, dtype=x.dtype, device=x.device), size / w, size / h, tx, ty)
    grid = functional.affine_grid(affine, [b, 1, size, size], align_corners=False)
    return functional.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=False)


def rotate_pixel(row, col, theta, size: int):
    """Where the cell (row, col) of a (size x size) image lands when the scene turns by theta."""
    c = (size - 1) / 2
    u, v = col - c, row - c
    cos, sin = (torch.cos(theta), torch.sin(theta)) if torch.is_tensor(theta) else (math.cos(theta), math.sin(theta))
    return c - u * sin + v * cos, c + u * cos + v * sin


def pad_to_diagonal(x: torch.Tensor, multiple: int = 32) -> tuple[torch.Tensor, int]:
    """Zero-pad (B, C, S, S) so no part of it leaves the frame when turned; the side becomes a
    multiple of `multiple` (VPG's padding). Returns the padded tensor and the padding on each side."""
    side = x.shape[-1]
    diagonal = int(math.ceil(side * math.sqrt(2) / multiple) * multiple)
    pad = (diagonal - side) // 2
    return functional.pad(x, (pad, diagonal - side - pad, pad, diagonal - side - pad)), pad
