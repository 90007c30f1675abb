from __future__ import annotations

import pytest

from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.world import World


@pytest.fixture
def world():
    with World(DEFAULT_WORLD) as w:
        yield w


@pytest.fixture(scope="session")
def camera() -> Camera:
    return Camera(DEFAULT_WORLD.camera)
