"""GQ-CNN's network as FC-GQ-CNN-style evaluates it (baselines/fcgqcnn.py): its image stream
(conv 7x7, pool, conv 5x5 x2, pool, the first fully connected layer as a 6x6 convolution, two 1x1
layers) over heights relative to the grasp depth, and every depth bin from one first-layer pass
(the first layer is linear and has no zero padding inside its window); updates on one thread.
"""

from __future__ import annotations

from contextlib import contextmanager

import torch
from torch import nn

HEIGHT_SCALE_M = 0.02  # heights are fed in units of 2 cm


@contextmanager
def one_thread():
    """Updates on one thread: float sums depend on the thread count, and the learner's process
    has one thread or two depending on who plays its training scenes; on one, a training with
    collection workers ends bit for bit with the serial network."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


class GQCNN(nn.Module):
    """(B, 1, 46 + 4n, 46 + 4n) heights relative to the grasp depth -> (B, 1, n + 1, n + 1) logits."""

    def __init__(self, width: int = 16, fc: int = 64):
        super().__init__()
        self.conv1 = nn.Conv2d(1, width, 7)
        self.rest = nn.Sequential(
            nn.ReLU(inplace=True),
            nn.MaxPool2d(2),
            nn.Conv2d(width, width, 5),
            nn.ReLU(inplace=True),
            nn.Conv2d(width, width, 5),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(2),
            nn.Conv2d(width, fc, 6),  # GQ-CNN's first fully connected layer, as a convolution
            nn.ReLU(inplace=True),
            nn.Conv2d(fc, fc, 1),
            nn.ReLU(inplace=True),
            nn.Conv2d(fc, 1, 1),
        )

    def forward(self, relative: torch.Tensor) -> torch.Tensor:
        return self.rest(self.conv1(relative / HEIGHT_SCALE_M))

    def forward_depths(self, heights: torch.Tensor, depths: torch.Tensor) -> torch.Tensor:
        """Logits for every depth bin: (B, 1, S, S) heights, (D,) depths -> (B, D, n, n)."""
        first = self.conv1(heights / HEIGHT_SCALE_M)  # (B, C, s, s)
        shift = (depths / HEIGHT_SCALE_M)[:, None] * self.conv1.weight.sum((1, 2, 3))[None]  # (D, C)
        b, c, s, _ = first.shape
        x = (first[:, None] - shift[None, :, :, None, None]).reshape(b * len(depths), c, s, s)
        out = self.rest(x)
        return out.reshape(b, len(depths), *out.shape[-2:])
