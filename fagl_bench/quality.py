"""Grasp quality from images: DEG (Eq. 1), ADG (Eq. 2), discrete ADG (Eq. 8), feedback (Eq. 9).

DEG compares Otsu binarizations of the color heightmaps before (I^-) and after (I^+) the
restorative manipulation. Three normalizations are kept (docs/design.md#deg-normalization): `hw` divides the
changed pixels by H x W as Eq. 1 does; `union` by the pixels that are foreground in either image;
`local` by the grasped part's footprint in I^- (found from the images alone), so the value grades
the grasp whatever else lies in the scene. Each has a `-tol` twin that counts only the changes no
one-cell shift of an edge explains (docs/design.md#deg-validation), so a clean lift and put-back reads 0,
a `-tol2` twin forgiving shifts of two cells, which a noisy camera's edges make (docs/design.md#deg-under-noise), and
`-tol2-med`, the same on heightmaps projected from 5 x 5 median-filtered depth images, the
measure that holds under per-pixel depth noise (docs/design.md#median-filtered-deg).

The executor only measures (an `Attempt` holds DEG under every normalization); labels are made
here, in one place: `FeedbackConfig.label` turns an attempt into (DEG, ADG, A_hat, R) under one
configuration. The harness labels its rows with the base tolerance C; FAGL labels its samples
with its own C x delta through the same call.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from fagl_bench.norms import DEFAULT_DEG_NORM, DEG_NORMS
from fagl_bench.types import Attempt, Deg

__all__ = ["DEG_NORMS", "Deg", "FeedbackConfig", "Jaws", "Label", "adg", "adg_hat", "binarize", "deg", "feedback"]
ADG_STEPS = ("equation", "figure")
OTSU_FLOOR = 60  # gray level: Otsu never splits the dark tray from its black shadows below this
CELL_KERNEL = np.ones((3, 3), np.uint8)  # one cell in every direction
TWO_CELLS = np.ones((5, 5), np.uint8)  # two cells in every direction: the `-tol2` normalizations
PART_STEP_M = 0.004  # a height step between neighbouring cells that ends a part's surface in I^-
MEDIAN_PX = 5  # the `-med` twins' median filter of each depth image, pixels (docs/design.md#median-filtered-deg)


def binarize(color: np.ndarray, floor: int = OTSU_FLOOR) -> np.ndarray:
    """B(I): Otsu's threshold on the grayscale color heightmap (bool, True = foreground).

    On a scene with no part left Otsu would split the tray from the camera's black shadows; the
    threshold is therefore never taken below `floor`, which sits between the tray (gray < 45)
    and the darkest part or block (gray > 85).
    """
    gray = cv2.cvtColor(np.ascontiguousarray(color), cv2.COLOR_RGB2GRAY)
    otsu, _ = cv2.threshold(gray, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    return gray > max(otsu, floor)


def changed_pixels(before: np.ndarray, after: np.ndarray) -> tuple[int, int]:
    """Pixels whose binary value differs, and how many of them no shift of at most one cell of
    an edge in the other image explains: a pixel that turned background counts only if no
    foreground of B(I^+) lies within one cell of it, and one that turned foreground only if no
    foreground of B(I^-) does (the boundary tolerance of docs/design.md#deg-validation)."""
    changed, unexplained = changed_masks(before, after)
    return int(np.count_nonzero(changed)), int(np.count_nonzero(unexplained))


def changed_masks(
    before: np.ndarray, after: np.ndarray, kernel: np.ndarray = CELL_KERNEL
) -> tuple[np.ndarray, np.ndarray]:
    """The changed pixels and the unexplained ones of `changed_pixels`, as bool masks; `kernel`
    is how far an edge may shift and still explain a change (TWO_CELLS for `-tol2`)."""
    grown_before = cv2.dilate(before.view(np.uint8), kernel).view(bool)
    grown_after = cv2.dilate(after.view(np.uint8), kernel).view(bool)
    return before != after, (before & ~grown_after) | (after & ~grown_before)


def footprint(before: np.ndarray, depth: np.ndarray, region: np.ndarray, step: float = PART_STEP_M) -> np.ndarray:
    """The grasped part as the images show it: the surface of B(I^-) that the jaws meet, grown
    from the foreground cell under the jaws nearest their centre across neighbouring cells
    whose heights differ by at most `step` (PART_STEP_M: a part's surface is smooth at 2 mm a
    cell, the edge between two touching parts is not), plus its one-cell rim. When the jaws meet no
    foreground, the region between them: what a grasp there could have held. A bool mask."""
    under = before & region
    if not under.any():
        return region
    rows, cols = np.nonzero(under)
    centre = np.mean(np.nonzero(region), axis=1)
    nearest = int(np.argmin((rows - centre[0]) ** 2 + (cols - centre[1]) ** 2))
    fill = np.pad(~before, 1).view(np.uint8)  # floodFill never enters the background
    heights = np.ascontiguousarray(depth, dtype=np.float32)
    flags = 8 | cv2.FLOODFILL_MASK_ONLY | (2 << 8)
    cv2.floodFill(heights, fill, (int(cols[nearest]), int(rows[nearest])), 0, step, step, flags)
    surface = fill[1:-1, 1:-1] == 2
    return cv2.dilate(surface.view(np.uint8), CELL_KERNEL).view(bool) & before


def jaw_region(
    shape: tuple[int, int], row: float, col: float, phi: float, half_length: float, half_width: float
) -> np.ndarray:
    """The heightmap cells between the open jaws of a grasp centred at (row, col) whose fingers
    close along phi (rows grow towards -y), as a bool mask; lengths in cells."""
    mask = np.zeros(shape, np.uint8)
    cv2.fillConvexPoly(mask, np.round(jaw_corners(row, col, phi, half_length, half_width)).astype(np.int32), 1)
    return mask.view(bool)


def jaw_corners(row: float, col: float, phi: float, half_length: float, half_width: float) -> np.ndarray:
    """The four corners of the jaws' closing rectangle as (column, row) cell coordinates, (4, 2)."""
    u = np.array([np.cos(phi), -np.sin(phi)])  # (column, row) direction of closing
    v = np.array([-u[1], u[0]])
    centre = np.array([col, row], dtype=float)
    signs = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    return np.array([centre + a * half_length * u + b * half_width * v for a, b in signs])


@dataclass(frozen=True)
class Jaws:
    """A grasp's open jaws on the heightmap grid: the cell of their centre, the direction phi they
    close along (rad, counter-clockwise from +x in the top view, where rows grow towards -y), the
    opening between them and a finger's width (m). DEG looks for the grasped part between them."""

    row: int
    col: int
    phi: float
    opening_m: float
    finger_width_m: float

    def _halves(self, resolution_m: float) -> tuple[float, float]:
        return self.opening_m / 2 / resolution_m, self.finger_width_m / 2 / resolution_m

    def region(self, shape: tuple[int, int], resolution_m: float) -> np.ndarray:
        """The cells between the jaws, as a bool mask."""
        return jaw_region(shape, float(self.row), float(self.col), self.phi, *self._halves(resolution_m))

    def corners(self, resolution_m: float) -> np.ndarray:
        """The closing rectangle's corners as (column, row) cell coordinates, (4, 2)."""
        return jaw_corners(float(self.row), float(self.col), self.phi, *self._halves(resolution_m))


def deg_from_binary(before: np.ndarray, after: np.ndarray, footprint: int = 0) -> Deg:
    """DEG of two binary images, as counts (Eq. 1 and the normalizations of docs/design.md#deg-normalization)."""
    changed, changed_tol = changed_pixels(before, after)
    changed_tol2 = int(np.count_nonzero(changed_masks(before, after, TWO_CELLS)[1]))
    union = int(np.count_nonzero(before | after))
    return Deg(changed, changed_tol, before.size, union, footprint, changed_tol2)


Maps = tuple[np.ndarray, np.ndarray, np.ndarray]  # I^-'s color, I^+'s color, I^-'s depth heightmap


def deg(
    color_before: np.ndarray,
    color_after: np.ndarray,
    depth_before: np.ndarray,
    region: np.ndarray,
    median: Maps | None = None,
) -> Deg:
    """DEG P of a restorative manipulation from the heightmaps of I^- and I^+ (Eq. 1); `region`
    is the cells between the grasp's open jaws, which finds the grasped part in I^-. `median`:
    the same heightmaps projected from median-filtered depth images, for the `-med` twins."""
    return measure(color_before, color_after, depth_before, region, median)[0]


def measure(
    color_before: np.ndarray,
    color_after: np.ndarray,
    depth_before: np.ndarray,
    region: np.ndarray,
    median: Maps | None = None,
) -> tuple[Deg, dict[str, np.ndarray]]:
    """DEG as `deg` gives it, with the masks it is counted on: `before` and `after` (Otsu),
    the grasped part's `footprint`, the `changed` pixels and the `unexplained` ones."""
    before, after = binarize(color_before), binarize(color_after)
    part = footprint(before, depth_before, region)
    changed, unexplained = changed_masks(before, after)
    masks = {"before": before, "after": after, "footprint": part, "changed": changed, "unexplained": unexplained}
    measured = deg_from_binary(before, after, int(np.count_nonzero(part)))
    if median is not None:
        measured = replace(measured, median=measure(*median, region)[0])
    return measured, masks


def adg(p: float) -> float:
    """ADG A = 1 - P (Eq. 2); any non-increasing function of P may stand in its place."""
    return 1.0 - p


def tolerance(n: int = 3, delta: float = 1.0, steps: str = "equation") -> tuple[float, ...]:
    """The destruction tolerance C = {c_j}, j = 0..n, scaled by delta (Section V-E).

    `equation`: c_j = j / (n + 1) as the paper sets it (so c_0 = 0). `figure`: the staircase of
    the supplementary Fig. S1, which starts above zero; read here as c_j = (j + 1) / (n + 2).
    """
    if delta <= 0:
        raise ValueError(f"delta must be positive, got {delta}")
    if steps == "equation":
        base = [j / (n + 1) for j in range(n + 1)]
    elif steps == "figure":
        base = [(j + 1) / (n + 2) for j in range(n + 1)]
    else:
        raise ValueError(f"unknown ADG staircase '{steps}' (choose {', '.join(ADG_STEPS)})")
    return tuple(delta * c for c in base)


def adg_hat(p: float, c: tuple[float, ...]) -> float:
    """Discrete ADG (Eq. 8): 1 for P <= c_0; 1 - c_i for c_(i-1) < P <= c_i; 0 beyond c_n."""
    if p <= c[0]:
        return 1.0
    for i in range(1, len(c)):
        if c[i - 1] < p <= c[i]:
            return 1.0 - c[i]
    return 0.0


@dataclass(frozen=True)
class Label:
    """What one configuration makes of an attempt: the DEG it reads, A, A_hat and R."""

    deg_norm: str
    deg: float
    adg: float
    adg_hat: float
    feedback: float


@dataclass(frozen=True)
class FeedbackConfig:
    """Everything the labels of Eqs. 2, 8 and 9 depend on."""

    r: float = 1.0  # primary basic reward
    e: float = 0.5  # secondary basic reward
    n: int = 3
    delta: float = 1.0
    steps: str = "equation"
    deg_norm: str = DEFAULT_DEG_NORM  # which DEG drives A

    @property
    def c(self) -> tuple[float, ...]:
        return tolerance(self.n, self.delta, self.steps)

    def label(self, attempt: Attempt) -> Label:
        """A = 1 - P (Eq. 2), A_hat (Eq. 8) and R (Eq. 9) of a measured attempt."""
        return self.grade(attempt.deg, attempt.g)

    def grade(self, measured: Deg, g: bool) -> Label:
        """The label of DEG `measured` for a grasp whose flag is g (what `label` makes of an attempt)."""
        p = measured.value(self.deg_norm)
        c = self.c
        a, a_hat = adg(p), adg_hat(p, c)
        return Label(self.deg_norm, p, a, a_hat, feedback(g, a, a_hat, c, self.r, self.e))


def feedback(g: bool, a: float, a_hat: float, c: tuple[float, ...], r: float = 1.0, e: float = 0.5) -> float:
    """Augmented feedback R (Eq. 9) from the grasp flag g, ADG A and discrete ADG A_hat."""
    if not g:
        return 0.0
    if a <= 1.0 - c[-1]:
        return e
    return r + a_hat
