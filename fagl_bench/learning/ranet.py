"""RA-Net (Section IV-E): a multi-channel grasp affordance map in one forward pass.

Colour encoder and depth encoder (dilated ResNets, output stride 8) -> fusion of two blocks of
two 3x3 convolutions (2048 then 64 channels, ReLU) -> decoder of three blocks of two 3x3
deconvolutions (32, 32, 16 channels, ReLU) -> 1x1 convolution to C = 18 rotation channels (one
per 20 degrees) -> 8x bilinear upsample back to the input's 224 x 224.

`paper` is that network on ResNet-50 encoders; `lite` keeps the structure on ResNet-18 encoders
of a quarter of the width with a 128-channel first fusion block, the CPU default.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional

from fagl_bench.learning.backbones import resnet
from fagl_bench.learning.device import to_device

DEPTH_SCALE_M = 0.05  # depth heightmaps are divided by this before entering the net
COLOR_MEAN = (0.45, 0.45, 0.45)
COLOR_STD = (0.25, 0.25, 0.25)


@dataclass(frozen=True)
class RANetConfig:
    depth: int = 50
    width: int = 64
    fusion: tuple[int, int] = (2048, 64)
    decoder: tuple[int, int, int] = (32, 32, 16)
    n_angles: int = 18


NETS = {
    "paper": RANetConfig(),
    "lite": RANetConfig(depth=18, width=16, fusion=(128, 64)),
}


def _pair(conv: type[nn.Module], in_ch: int, out_ch: int) -> list[nn.Module]:
    return [
        conv(in_ch, out_ch, 3, padding=1),
        nn.ReLU(inplace=True),
        conv(out_ch, out_ch, 3, padding=1),
        nn.ReLU(inplace=True),
    ]


class RANet(nn.Module):
    """With `use_depth=False` (FAGL's input ablation) there is no depth encoder and the fusion
    sees the colour features alone: the depth heightmap is accepted and ignored."""

    def __init__(self, config: RANetConfig = NETS["lite"], use_depth: bool = True):
        super().__init__()
        self.config = config
        self.color_encoder = resnet(config.depth, 3, config.width, output_stride=8)
        self.depth_encoder = resnet(config.depth, 1, config.width, output_stride=8) if use_depth else None
        fused_in = self.color_encoder.out_channels + (self.depth_encoder.out_channels if use_depth else 0)
        f1, f2 = config.fusion
        self.fusion = nn.Sequential(*_pair(nn.Conv2d, fused_in, f1), *_pair(nn.Conv2d, f1, f2))
        d1, d2, d3 = config.decoder
        self.decoder = nn.Sequential(
            *_pair(nn.ConvTranspose2d, f2, d1), *_pair(nn.ConvTranspose2d, d1, d2), *_pair(nn.ConvTranspose2d, d2, d3)
        )
        self.head = nn.Conv2d(d3, config.n_angles, 1)
        self.register_buffer("color_mean", torch.tensor(COLOR_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("color_std", torch.tensor(COLOR_STD).view(1, 3, 1, 1), persistent=False)

    def coarse(self, color: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """Q before the 8x upsample: (B, 18, H / 8, W / 8)."""
        v_sc = self.color_encoder((color - self.color_mean) / self.color_std)
        if self.depth_encoder is None:
            return self.head(self.decoder(self.fusion(v_sc)))
        v_sd = self.depth_encoder(depth / DEPTH_SCALE_M)
        v_m = self.fusion(torch.cat([v_sc, v_sd], dim=1))
        return self.head(self.decoder(v_m))

    def forward(self, color: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """color (B, 3, H, W) in [0, 1], depth (B, 1, H, W) in metres -> Q (B, 18, H, W)."""
        return upsample(self.coarse(color, depth), color.shape[-1])


def upsample(coarse: torch.Tensor, size: int) -> torch.Tensor:
    """The 8x bilinear upsample of the affordance to the heightmap grid."""
    return functional.interpolate(coarse, size=(size, size), mode="bilinear", align_corners=False)


def at_pixels(coarse: torch.Tensor, rows: torch.Tensor, cols: torch.Tensor, size: int) -> torch.Tensor:
    """(B, A) values that `upsample(coarse, size)` has at each sample's (row, col), without
    computing the other size^2 - 1 cells: the same bilinear weights (pixel centres, edge
    coordinates clamped as the upsample clamps them). A training step needs Q at the executed
    pixel only, and the full-resolution map was half of its cost."""
    x = (cols.to(coarse.dtype) + 0.5) / size * 2 - 1
    y = (rows.to(coarse.dtype) + 0.5) / size * 2 - 1
    grid = torch.stack([x, y], -1).view(-1, 1, 1, 2)
    sampled = functional.grid_sample(coarse, grid, mode="bilinear", padding_mode="border", align_corners=False)
    return sampled.flatten(1)


def to_tensors(color, depth, device: str = "cpu") -> tuple[torch.Tensor, torch.Tensor]:
    """Heightmaps (B, H, W, 3) uint8 and (B, H, W) float as network inputs on `device`."""
    c = to_device(color, device).permute(0, 3, 1, 2).float().div_(255.0)
    d = to_device(depth, device).float().unsqueeze(1)
    return c, d
