"""Small frozen records that flow between the parts of the suite."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Observation:
    """What a method sees: the color heightmap (224, 224, 3) uint8 and the depth heightmap
    (224, 224) float32, metres above the tray floor. Never simulator state."""

    color: np.ndarray
    depth: np.ndarray
