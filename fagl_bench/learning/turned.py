"""RA-Net on turned inputs: the control for FAGL's one-pass angle head (docs/design.md#fagl-components).

FAGL's RA-Net maps one image to C = 18 angle channels. With `angles='turned'` the same network has
a single output channel, the value of a grasp that closes along the image's columns, and sees each
candidate angle the way the rotation-based peers do: the scene turned by -phi_k (padded to its
diagonal, so nothing leaves the frame), one pass per angle, each map turned back by +phi_k.

Its samples are stored turned the same way. The scene is shifted so that the grasp pixel sits at
the centre (zeros shift in), then turned by -phi, or by -(phi + 180 deg), which is the same grasp
for symmetric jaws (chosen by the sample's own seed). The executed grasp then closes along the
columns at the centre, which is channel 0 at a fixed cell. Everything else (the label, the Double
DQN, the replay, exploration) is FAGL's.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from fagl_bench.learning.dqn import rotate_samples
from fagl_bench.learning.ranet import to_tensors
from fagl_bench.learning.rotations import angles_of, pad_to_diagonal, rotate


def turned_values(q_values: Callable, color: torch.Tensor, depth: torch.Tensor, n_angles: int) -> torch.Tensor:
    """(n_angles, H, W) values of one observation ((1, 3, H, W) color, (1, 1, H, W) depth) from
    `q_values`, a one-channel net: channel k is its map of the scene turned by -phi_k, turned back."""
    size = color.shape[-1]
    phi = angles_of(torch.arange(n_angles), n_angles).to(color.device)
    (color, pad), (depth, _) = pad_to_diagonal(color), pad_to_diagonal(depth)
    each = (n_angles, -1, -1, -1)
    turned = q_values(rotate(color.expand(each), -phi), rotate(depth.expand(each), -phi))
    back = rotate(turned.float(), phi)
    return back[:, 0, pad : pad + size, pad : pad + size]


def shifted(image: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """`image` moved down by `rows` and right by `cols` cells (negative: up, left), zeros shifting in."""
    out = np.zeros_like(image)
    h, w = image.shape[:2]
    src_r, dst_r = slice(max(-rows, 0), h - max(rows, 0)), slice(max(rows, 0), h - max(-rows, 0))
    src_c, dst_c = slice(max(-cols, 0), w - max(cols, 0)), slice(max(cols, 0), w - max(-cols, 0))
    out[dst_r, dst_c] = image[src_r, src_c]
    return out


def turned_sample(
    color: np.ndarray, depth: np.ndarray, pixel: tuple[int, int, int], n_angles: int, flip: bool
) -> tuple[np.ndarray, np.ndarray, tuple[int, int, int]]:
    """One executed grasp as the one-channel net learns it: the (H, W, 3) uint8 color and (H, W)
    depth heightmaps shifted to put the grasp pixel at the centre and turned so that the grasp (or,
    with `flip`, its 180-degree twin) closes along the columns; returns them and the grasp's new
    (row, col, 0)."""
    row, col, angle = pixel
    centre = color.shape[0] // 2
    down, right = centre - row, centre - col
    c, d = to_tensors(shifted(color, down, right)[None], shifted(depth, down, right)[None])
    target = angle + (n_angles // 2 if flip else 0)
    steps = torch.tensor([(-target) % n_angles])
    c, d, moved = rotate_samples(c, d, torch.tensor([[centre, centre, angle]]), steps, n_angles)
    color_out = (c[0].permute(1, 2, 0) * 255.0).round().clamp(0, 255).to(torch.uint8).numpy()
    new_row, new_col, _ = (int(v) for v in moved[0])
    return color_out, d[0, 0].numpy(), (new_row, new_col, 0)
