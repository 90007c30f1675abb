"""FAGL's angle control, --set angles=turned: one output channel scored on 18 turned inputs."""

import math

import numpy as np
import pytest
import torch
from torch.nn import functional

from fagl_bench.learning.ranet import to_tensors
from fagl_bench.learning.turned import shifted, turned_sample, turned_values
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.types import Observation

from .helpers import make_attempt

N = 18


def oriented(color: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
    """A one-channel 'net': high where a bar runs along the image's columns (a 1 x 9 line filter)."""
    kernel = torch.zeros(1, 1, 9, 9)
    kernel[0, 0, 4, :] = 1.0 / 9
    kernel[0, 0, 2, :] = kernel[0, 0, 6, :] = -0.5 / 9
    return functional.conv2d(depth, kernel, padding=4)


def bar(phi: float, centre=(80.0, 150.0), size: int = 224) -> np.ndarray:
    """A depth heightmap with a 50 px bar along the world direction phi (image rows grow towards -y)."""
    depth = np.zeros((size, size), np.float32)
    for t in np.linspace(-25, 25, 201):
        depth[int(round(centre[0] - t * math.sin(phi))), int(round(centre[1] + t * math.cos(phi)))] = 0.02
    return depth


def test_turned_values_score_a_bar_highest_at_the_angle_that_runs_along_it():
    phi = 2 * math.pi * 3 / N  # 60 deg: channel 3 (and its twin, 12)
    color, depth = to_tensors(np.zeros((1, 224, 224, 3), np.uint8), bar(phi)[None])
    q = turned_values(oriented, color, depth, N)
    assert q.shape == (N, 224, 224)
    assert int(torch.argmax(q[:, 80, 150])) in (3, 12)
    assert q[3, 80, 150] > 2 * q[0, 80, 150] and q[3, 80, 150] > 2 * q[9, 80, 150]


@pytest.mark.parametrize("pixel", [(80, 150, 3), (20, 200, 7), (200, 15, 12)])
def test_a_stored_sample_shows_the_net_what_turned_values_reads(pixel):
    """The net's value of a stored sample at its new cell, channel 0, is the value `turned_values`
    gives the original grasp: both turn the scene the same way (a corner grasp included)."""
    row, col, angle = pixel
    rng = np.random.default_rng(0)
    depth = functional.avg_pool2d(torch.tensor(rng.random((1, 1, 224, 224)), dtype=torch.float32), 7, 1, 3)[0, 0]
    depth = (depth.numpy() * 0.05).astype(np.float32)
    color = np.zeros((224, 224, 3), np.uint8)
    q = turned_values(oriented, *to_tensors(color[None], depth[None]), N)
    spread = float(q.std())
    for flip, channel in ((False, angle), (True, (angle + N // 2) % N)):
        c, d, (r, k, a) = turned_sample(color, depth, pixel, N, flip)
        assert a == 0 and abs(r - 112) <= 1 and abs(k - 112) <= 1  # the grasp now sits at the centre
        seen = oriented(*to_tensors(c[None], d[None]))[0, 0, r, k]
        assert abs(float(seen) - float(q[channel, row, col])) < 0.25 * spread, (flip, channel)


def test_shifted_moves_an_image_and_fills_zeros():
    image = np.arange(16).reshape(4, 4)
    assert shifted(image, 1, -2).tolist() == [[0, 0, 0, 0], [2, 3, 0, 0], [6, 7, 0, 0], [10, 11, 0, 0]]
    assert shifted(image, 0, 0).tolist() == image.tolist()


def test_the_turned_control_is_fagl_with_one_channel_and_turned_samples():
    turned = TrainConfig.of("fagl", overrides={"angles": "turned"})
    assert turned.run_id == "fagl__quick__lite__delta1__parts__turned__seed0"
    assert EvalConfig.of("fagl", "single", overrides={"angles": "turned"}).label == "fagl-lite-quick-d1-turned"
    method = TrainConfig.of("fagl", "smoke", overrides={"angles": "turned"}).build()
    assert method.dqn.online.head.out_channels == 1 and not method.dqn.config.augment
    rng = np.random.default_rng(1)
    obs = Observation(rng.integers(0, 255, (224, 224, 3), dtype=np.uint8), (rng.random((224, 224)) * 0.03).astype("f"))
    assert method.affordance(obs).shape == (N, 224, 224)
    attempt = make_attempt(True, deg_union=0.0)
    method.record(attempt, obs, obs)
    stored = tuple(int(v) for v in method.replay.action[0])
    assert stored[2] == 0 and abs(stored[0] - 112) <= 1 and abs(stored[1] - 112) <= 1
    assert method.replay.reward[0] == 2.0  # Eq. 9's label, as FAGL's
