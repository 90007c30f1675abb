import math

import numpy as np
import pytest
import torch

from fagl_bench.learning.rotations import crop, pad_to_diagonal, rotate, rotate_pixel


def peak(image: torch.Tensor) -> tuple[float, float]:
    """The centroid of an image's mass, (row, col)."""
    w = image[0, 0].clamp(min=0)
    rows, cols = torch.meshgrid(torch.arange(w.shape[0]).float(), torch.arange(w.shape[1]).float(), indexing="ij")
    return float((w * rows).sum() / w.sum()), float((w * cols).sum() / w.sum())


@pytest.mark.parametrize("degrees", [22.5, 90.0, 157.5, 300.0])
def test_a_turned_cell_lands_where_rotate_pixel_says_and_turns_back(degrees):
    image = torch.zeros(1, 1, 224, 224)
    image[0, 0, 60:63, 150:153] = 1.0  # a 3 x 3 blob centred on (61, 151)
    theta = math.radians(degrees)
    turned = rotate(image, torch.tensor([theta]))
    row, col = rotate_pixel(61.0, 151.0, theta, 224)
    assert np.hypot(peak(turned)[0] - row, peak(turned)[1] - col) <= 0.5
    back = rotate(turned, torch.tensor([-theta]))
    assert np.hypot(peak(back)[0] - 61, peak(back)[1] - 151) <= 0.5


def test_turning_by_minus_phi_makes_a_grasp_at_phi_close_along_the_columns():
    phi = math.radians(60)
    image = torch.zeros(1, 1, 224, 224)
    # a bar along the world direction phi: image rows grow towards -y
    for t in np.linspace(-40, 40, 161):
        image[0, 0, int(round(111.5 - t * math.sin(phi))), int(round(111.5 + t * math.cos(phi)))] = 1.0
    turned = rotate(image, torch.tensor([-phi]))[0, 0]
    rows = torch.nonzero(turned > 0.4)[:, 0].float()
    assert rows.std() < 1.5  # one image row: the closing line is horizontal
    assert turned.sum(0).gt(0.1).sum() > 70  # and still 80 px long


def test_a_crop_is_the_window_of_the_turned_image():
    rng = torch.Generator().manual_seed(0)
    image = torch.rand(1, 1, 224, 224, generator=rng)
    image = torch.nn.functional.avg_pool2d(image, 5, 1, 2)  # smooth, so interpolation agrees
    phi = math.radians(35)
    turned = rotate(image, torch.tensor([-phi]))[0, 0]
    row, col = rotate_pixel(100.0, 120.0, -phi, 224)
    window = crop(image, torch.tensor([100.0]), torch.tensor([120.0]), torch.tensor([-phi]), 21)[0, 0]
    r, c = int(round(row)), int(round(col))
    reference = turned[r - 10 : r + 11, c - 10 : c + 11]
    assert torch.allclose(window, reference, atol=0.03)


def test_padding_to_the_diagonal_keeps_the_corners():
    image = torch.ones(1, 1, 224, 224)
    padded, pad = pad_to_diagonal(image, multiple=32)
    assert padded.shape[-1] == 320 and pad == 48
    turned = rotate(padded, torch.tensor([math.radians(45)]))
    assert turned.sum() == pytest.approx(224 * 224, rel=0.01)  # nothing turned out of the frame
