"""A camera that is not perfect: noise models for the depth image (docs/design.md#camera-noise).

Each model is applied to the rendered depth image (metres along the optical axis, inf where
there is no reading) before it is projected into heightmaps, so every method, and DEG, sees the
same noisy frame. The parameters are the published ones:

- `norm` (GIGA's `--add-noise norm`): N(0, 5 mm) on every pixel;
- `trans` (GIGA's `trans`): each pixel reads the depth at its coordinates shifted by N(0, 1 px)
  (nearest pixel), then N(0, 5 mm);
- `dex` (Dex-Net's `_distort`, GIGA's `dex`): depth scaled by a gamma draw of shape 1000 and
  scale 1/1000 (mean 1, sd 3.2 %), then, for half the frames, correlated Gaussian noise of sd
  5 mm drawn on a grid at a quarter of the resolution and resized up bilinearly. The scale is a
  calibration error of the camera: it is drawn once per scene, common to all its frames (drawn
  per frame, it moves the whole heightmap between I^- and I^+ and every grasp reads DEG 1);
- `kinect` (Nguyen, Izadi and Lovell 2012): axial noise of sd 0.0012 + 0.0019 (z - 0.4)^2 m, and
  no reading where a structured-light sensor finds no match: in the projector's shadow beside a
  step (the projector sits 75 mm to the camera's right: a pixel whose right-hand neighbours, s
  pixels away, are closer by a disparity of at least s is not lit) and, with probability 0.5, on
  pixels within one pixel of a depth step over 10 mm (the match window straddles two surfaces).

Pixel distances are in the full-resolution sensor's pixels: the rendered window is scaled by
`CameraConfig.render_scale`, which `pixel_scale` carries. Draws come from a generator seeded by
(scene seed, the frame's index in the scene), so a noisy run is as reproducible as a clean one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from fagl_bench.config import CameraConfig
from fagl_bench.names import check_noise

NOISE_STREAM = 0x5E9501  # keeps the noise draws apart from every other stream seeded by a scene
PIXEL_SD_M = 0.005  # GIGA's norm and trans
SHIFT_SD_PX = 1.0  # GIGA's trans
GAMMA_SHAPE = 1000.0  # Dex-Net: gamma(shape k, scale 1/k)
FIELD_SD_M, FIELD_CELL_PX, FIELD_PROBABILITY = 0.005, 4, 0.5  # Dex-Net's correlated noise
AXIAL_SD = (0.0012, 0.0019, 0.4)  # Nguyen et al. 2012: a + b (z - z0)^2
BASELINE_M = 0.075  # projector to IR camera of a Kinect-class sensor
STEP_M, STEP_DROP = 0.010, 0.5  # a depth step the match window cannot straddle, and how often it fails


@dataclass(frozen=True)
class CameraNoise:
    """One noise model for every frame of a run; `none` leaves frames untouched."""

    model: str = "none"
    pixel_scale: tuple[float, float] = (1.0, 1.0)  # rendered pixels per sensor pixel (columns, rows)
    fx_px: float = 616.0  # the rendered window's focal length in columns (kinect's disparity)

    def __post_init__(self) -> None:
        check_noise(self.model)

    @classmethod
    def of(cls, model: str, camera: CameraConfig) -> CameraNoise:
        """The model for the frames `camera` renders (its window's pixel scale and focal length)."""
        sx, sy = camera.render_scale
        return cls(model, (sx, sy), camera.fx * sx)

    @property
    def on(self) -> bool:
        return self.model != "none"

    def apply(self, depth: np.ndarray, scene_seed: int, frame: int) -> np.ndarray:
        """The depth image as this camera reads it: the `frame`-th of the scene `scene_seed`."""
        if not self.on:
            return depth
        rng = np.random.default_rng([NOISE_STREAM, scene_seed, frame])
        valid = np.isfinite(depth)
        noisy = {"norm": self._norm, "trans": self._trans, "dex": self._dex, "kinect": self._kinect}[self.model](
            depth.astype(np.float64), valid, rng, scene_seed
        )
        return np.where(np.isfinite(noisy), noisy, np.inf).astype(np.float32)

    def _norm(self, depth, valid, rng, _scene):
        return np.where(valid, depth + rng.normal(0.0, PIXEL_SD_M, depth.shape), np.inf)

    def _trans(self, depth, valid, rng, _scene):
        h, w = depth.shape
        sx, sy = self.pixel_scale
        rows = np.rint(np.arange(h)[:, None] + rng.normal(0.0, SHIFT_SD_PX * sy, (h, w))).astype(np.int64)
        cols = np.rint(np.arange(w)[None, :] + rng.normal(0.0, SHIFT_SD_PX * sx, (h, w))).astype(np.int64)
        shifted = depth[np.clip(rows, 0, h - 1), np.clip(cols, 0, w - 1)]
        return self._norm(shifted, np.isfinite(shifted), rng, _scene)

    def _dex(self, depth, valid, rng, scene_seed):
        scale = np.random.default_rng([NOISE_STREAM, scene_seed]).gamma(GAMMA_SHAPE, 1.0 / GAMMA_SHAPE)
        depth = np.where(valid, depth * scale, np.inf)
        if rng.random() < FIELD_PROBABILITY:
            h, w = depth.shape
            sx, sy = self.pixel_scale
            grid = (math.ceil(h / (FIELD_CELL_PX * sy)), math.ceil(w / (FIELD_CELL_PX * sx)))
            field = cv2.resize(rng.normal(0.0, FIELD_SD_M, grid), (w, h), interpolation=cv2.INTER_LINEAR)
            depth = np.where(valid, depth + field, np.inf)
        return depth

    def _kinect(self, depth, valid, rng, _scene):
        a, b, z0 = AXIAL_SD
        sd = a + b * (np.where(valid, depth, z0) - z0) ** 2
        noisy = np.where(valid, depth + rng.normal(0.0, 1.0, depth.shape) * sd, np.inf)
        return np.where(self._shadow(depth, valid) | self._straddled(depth, valid, rng), np.inf, noisy)

    def _shadow(self, depth, valid) -> np.ndarray:
        """Pixels the projector, BASELINE_M to the right, cannot light: a neighbour s pixels to the
        right closer by a disparity of at least s (in rendered pixels) stands in the way."""
        disparity = np.where(valid, self.fx_px * BASELINE_M / np.where(valid, depth, 1.0), 0.0)
        shadow = np.zeros(depth.shape, bool)
        reach = int(np.ceil(disparity.max() - disparity[valid].min())) if valid.any() else 0
        for s in range(1, min(reach, depth.shape[1] - 1) + 1):
            shadow[:, :-s] |= disparity[:, s:] - disparity[:, :-s] >= s
        return shadow & valid

    def _straddled(self, depth, valid, rng) -> np.ndarray:
        """Pixels within one pixel of a depth step over STEP_M, each dropped with probability STEP_DROP."""
        kernel = np.ones((3, 3), np.uint8)
        filled = np.where(valid, depth, 0.0).astype(np.float32)
        highest = cv2.dilate(filled, kernel)
        lowest = -cv2.dilate(np.where(valid, -depth, -1e3).astype(np.float32), kernel)
        step = (highest - lowest > STEP_M) & valid
        return step & (rng.random(depth.shape) < STEP_DROP)
