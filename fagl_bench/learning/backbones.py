"""ResNet and DenseNet backbones written in the project (no torchvision, no pretrained weights offline).

ResNet-18/34 (basic blocks) and ResNet-50 (bottlenecks) after He et al. 2016, with an
`output_stride` option: 32 as published, or 16 / 8 by replacing the stride of the last stages
with dilation (Chen et al., DeepLab), so that RA-Net's 8x upsample lands back at 224 x 224.
`width` scales every stage's channels (64 for the published nets; the `lite` RA-Net uses less).
Initialisation: Kaiming-normal convolutions, unit BN, and the last BN of every residual branch
zero-initialised so each block starts as the identity (Goyal et al. 2017).

DenseNet-121 (Huang et al. 2017: growth 32, blocks 6-12-24-16, bottleneck 4x, compression 0.5,
ending in its final BatchNorm as torchvision's `features` does) is VPG's trunk; `densenet` also
builds narrower and shallower dense trunks, and an output stride of 16 by dropping the last
transition's pooling.
"""

from __future__ import annotations

import torch
from torch import nn


class BasicBlock(nn.Module):
    expansion = 1

    def __init__(self, in_ch: int, ch: int, stride: int = 1, dilation: int = 1, downsample: nn.Module | None = None):
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, ch, 3, stride, padding=dilation, dilation=dilation, bias=False)
        self.bn1 = nn.BatchNorm2d(ch)
        self.conv2 = nn.Conv2d(ch, ch, 3, 1, padding=dilation, dilation=dilation, bias=False)
        self.bn2 = nn.BatchNorm2d(ch)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = downsample

    def last_bn(self) -> nn.BatchNorm2d:
        return self.bn2

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return self.relu(out + identity)


class Bottleneck(nn.Module):
    expansion = 4

    def __init__(self, in_ch: int, ch: int, stride: int = 1, dilation: int = 1, downsample: nn.Module | None = None):
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, ch, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(ch)
        self.conv2 = nn.Conv2d(ch, ch, 3, stride, padding=dilation, dilation=dilation, bias=False)
        self.bn2 = nn.BatchNorm2d(ch)
        self.conv3 = nn.Conv2d(ch, ch * self.expansion, 1, bias=False)
        self.bn3 = nn.BatchNorm2d(ch * self.expansion)
        self.relu = nn.ReLU(inplace=True)
        self.downsample = downsample

    def last_bn(self) -> nn.BatchNorm2d:
        return self.bn3

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        identity = x if self.downsample is None else self.downsample(x)
        out = self.relu(self.bn1(self.conv1(x)))
        out = self.relu(self.bn2(self.conv2(out)))
        out = self.bn3(self.conv3(out))
        return self.relu(out + identity)


LAYERS = {18: (BasicBlock, (2, 2, 2, 2)), 34: (BasicBlock, (3, 4, 6, 3)), 50: (Bottleneck, (3, 4, 6, 3))}


class ResNet(nn.Module):
    """A ResNet trunk without the classifier: (B, in_channels, H, W) -> (B, out_channels, H/s, W/s)."""

    def __init__(self, depth: int = 18, in_channels: int = 3, width: int = 64, output_stride: int = 32):
        super().__init__()
        if depth not in LAYERS:
            raise ValueError(f"ResNet depth must be one of {sorted(LAYERS)}, got {depth}")
        if output_stride not in (8, 16, 32):
            raise ValueError(f"output_stride must be 8, 16 or 32, got {output_stride}")
        block, counts = LAYERS[depth]
        self.stem = nn.Sequential(
            nn.Conv2d(in_channels, width, 7, 2, 3, bias=False),
            nn.BatchNorm2d(width),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(3, 2, 1),
        )
        # stages 3 and 4 trade their stride for dilation to reach the requested output stride
        strides, dilations = [1, 2, 2, 2], [1, 1, 1, 1]
        if output_stride <= 16:
            strides[3], dilations[3] = 1, 2
        if output_stride == 8:
            strides[2], dilations[2], dilations[3] = 1, 2, 4
        self.in_ch = width
        self.stages = nn.Sequential(
            *[
                self._stage(
                    block, width * 2**i, counts[i], strides[i], dilations[i], first_dilation=max(1, dilations[i] // 2)
                )
                for i in range(4)
            ]
        )
        self.out_channels = self.in_ch
        self.output_stride = output_stride
        self._init_weights()

    def _stage(self, block, ch, count, stride, dilation, first_dilation) -> nn.Sequential:
        downsample = None
        if stride != 1 or self.in_ch != ch * block.expansion:
            downsample = nn.Sequential(
                nn.Conv2d(self.in_ch, ch * block.expansion, 1, stride, bias=False), nn.BatchNorm2d(ch * block.expansion)
            )
        layers = [block(self.in_ch, ch, stride, first_dilation, downsample)]
        self.in_ch = ch * block.expansion
        layers += [block(self.in_ch, ch, 1, dilation) for _ in range(1, count)]
        return nn.Sequential(*layers)

    def _init_weights(self) -> None:
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.ones_(m.weight)
                nn.init.zeros_(m.bias)
        for m in self.modules():
            if isinstance(m, BasicBlock | Bottleneck):
                nn.init.zeros_(m.last_bn().weight)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.stages(self.stem(x))


def resnet(depth: int, in_channels: int = 3, width: int = 64, output_stride: int = 8) -> ResNet:
    return ResNet(depth, in_channels, width, output_stride)


class DenseLayer(nn.Module):
    """BN-ReLU-conv1x1(bn_size * growth)-BN-ReLU-conv3x3(growth), concatenated to its input."""

    def __init__(self, in_ch: int, growth: int, bn_size: int):
        super().__init__()
        self.body = nn.Sequential(
            nn.BatchNorm2d(in_ch),
            nn.ReLU(inplace=True),
            nn.Conv2d(in_ch, bn_size * growth, 1, bias=False),
            nn.BatchNorm2d(bn_size * growth),
            nn.ReLU(inplace=True),
            nn.Conv2d(bn_size * growth, growth, 3, padding=1, bias=False),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.cat([x, self.body(x)], dim=1)


class DenseNet(nn.Module):
    """A DenseNet trunk without the classifier: (B, in_channels, H, W) -> (B, out_channels, H/s, W/s)."""

    def __init__(
        self,
        blocks: tuple[int, ...] = (6, 12, 24, 16),
        growth: int = 32,
        init_channels: int = 64,
        bn_size: int = 4,
        in_channels: int = 3,
        output_stride: int = 32,
    ):
        super().__init__()
        if output_stride not in (16, 32):
            raise ValueError(f"DenseNet output_stride must be 16 or 32, got {output_stride}")
        layers: list[nn.Module] = [
            nn.Conv2d(in_channels, init_channels, 7, 2, 3, bias=False),
            nn.BatchNorm2d(init_channels),
            nn.ReLU(inplace=True),
            nn.MaxPool2d(3, 2, 1),
        ]
        ch = init_channels
        for i, count in enumerate(blocks):
            for _ in range(count):
                layers.append(DenseLayer(ch, growth, bn_size))
                ch += growth
            if i < len(blocks) - 1:  # transition: halve the channels, and (but the last at stride 16) the size
                pool = i < len(blocks) - 2 or output_stride == 32
                layers += [nn.BatchNorm2d(ch), nn.ReLU(inplace=True), nn.Conv2d(ch, ch // 2, 1, bias=False)]
                layers.append(nn.AvgPool2d(2, 2) if pool else nn.Identity())
                ch //= 2
        layers.append(nn.BatchNorm2d(ch))
        self.features = nn.Sequential(*layers)
        self.out_channels = ch
        self.output_stride = output_stride
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight)
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.ones_(m.weight)
                nn.init.zeros_(m.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.features(x)


def densenet(
    blocks: tuple[int, ...] = (6, 12, 24, 16),
    growth: int = 32,
    init_channels: int = 64,
    in_channels: int = 3,
    output_stride: int = 32,
) -> DenseNet:
    """DenseNet-121 by default."""
    return DenseNet(blocks, growth, init_channels, 4, in_channels, output_stride)
