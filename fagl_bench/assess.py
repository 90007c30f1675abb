"""ADG of a grasp from two captures, off the simulator: what `fagl-bench quality` prints.

`assess(before, after, jaws)` projects I^- and I^+ into heightmaps by the projection every run
uses, measures DEG under every normalization from the images alone (quality.py: Otsu masks, the
grasped part's footprint found in I^-, the one-cell tolerance) and labels it for the grasp flag
g: A (Eq. 2), A_hat (Eq. 8) and R (Eq. 9) under the base tolerance C scaled by delta. On the
frames `run --save-captures` wrote it gives the row's DEG to the bit: they are what was measured.

    from fagl_bench.assess import assess
    result = assess("captures/0003/before", "captures/0003/after", "captures/0003/grasp.json")
    result.as_dict()["deg"]["local-tol"]
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from fagl_bench.captures import Frame, check_pair, read_capture, read_vpg_log
from fagl_bench.config import GripperConfig
from fagl_bench.errors import FaglError
from fagl_bench.norms import DEFAULT_DEG_NORM, DEG_NORMS
from fagl_bench.quality import MEDIAN_PX, FeedbackConfig, Jaws, Label, measure
from fagl_bench.sim.camera import Heightmaps
from fagl_bench.types import Deg


@dataclass(frozen=True)
class Assessment:
    """DEG, A, A_hat and R of one grasp, with the masks they were counted on (for the picture)."""

    deg: Deg
    label: Label
    g: bool
    delta: float
    jaws: Jaws
    resolution_m: float  # of the heightmap grid
    before: Heightmaps
    after: Heightmaps
    masks: dict[str, np.ndarray]  # before, after (Otsu), footprint, changed, unexplained
    seconds: float  # reading, projecting and measuring the pair

    def as_dict(self) -> dict:
        return {
            "deg": {norm: self.deg.value(norm) for norm in DEG_NORMS},
            "deg_norm": self.label.deg_norm,
            "adg": self.label.adg,
            "adg_hat": self.label.adg_hat,
            "feedback": self.label.feedback,
            "g": self.g,
            "delta": self.delta,
        }


def assess(
    before: Frame | Path | str,
    after: Frame | Path | str,
    grasp: Jaws | Path | str,
    g: bool = True,
    delta: float = 1.0,
    deg_norm: str = DEFAULT_DEG_NORM,
) -> Assessment:
    """DEG and its labels for a grasp between two frames (capture folders or frames already read);
    `grasp` is a Jaws, a grasp.json or "ROW,COL,ANGLE" (heightmap cell, degrees)."""
    start = time.perf_counter()
    if deg_norm not in DEG_NORMS:
        raise FaglError(f"unknown --deg-norm '{deg_norm}': choose {', '.join(DEG_NORMS)}")
    if delta <= 0:
        raise FaglError(f"--delta must be positive, got {delta}")
    before = before if isinstance(before, Frame) else read_capture(Path(before))
    after = after if isinstance(after, Frame) else read_capture(Path(after))
    check_pair(before, after)
    workspace = before.workspace
    jaws = grasp if isinstance(grasp, Jaws) else read_jaws(grasp)
    if not (0 <= jaws.row < workspace.pixels and 0 <= jaws.col < workspace.pixels):
        n = workspace.pixels
        raise FaglError(f"the grasp at cell ({jaws.row}, {jaws.col}) is outside the {n} x {n} workspace grid")
    maps_before, maps_after = before.heightmaps(), after.heightmaps()
    region = jaws.region(maps_before.depth.shape, workspace.resolution_m)
    smooth_before, smooth_after = (frame.median_filtered(MEDIAN_PX).heightmaps() for frame in (before, after))
    median = (smooth_before.color, smooth_after.color, smooth_before.depth)
    measured, masks = measure(maps_before.color, maps_after.color, maps_before.depth, region, median)
    label = FeedbackConfig(delta=delta, deg_norm=deg_norm).grade(measured, g)
    seconds = time.perf_counter() - start
    return Assessment(measured, label, g, delta, jaws, workspace.resolution_m, maps_before, maps_after, masks, seconds)


def frames(
    before: Path | None, after: Path | None, vpg_log: Path | None = None, iteration: int | None = None
) -> tuple[Frame, Frame]:
    """I^- and I^+ from two capture folders, or from iteration N of a VPG log (and N + 1)."""
    if vpg_log is not None:
        if before is not None or after is not None:
            raise FaglError("give either --before and --after, or --vpg-log with --iteration, not both")
        if iteration is None:
            raise FaglError("--vpg-log needs --iteration N: the grasp made between frames N and N + 1")
        return read_vpg_log(vpg_log, iteration)
    if before is None or after is None:
        raise FaglError("give --before and --after (capture folders of I^- and I^+), or --vpg-log and --iteration")
    if iteration is not None:
        raise FaglError("--iteration goes with --vpg-log")
    return read_capture(before), read_capture(after)


def read_jaws(grasp: Path | str) -> Jaws:
    """The jaws of a grasp.json (`run --save-captures` writes one; a hand-written file may give
    row, col and angle_deg, with opening_m and finger_width_m) or of "ROW,COL,ANGLE"; the
    suite's gripper's opening and finger width unless the file names others."""
    text = str(grasp)
    if not Path(text).is_file():
        parts = text.split(",")
        try:
            row, col, angle = int(parts[0]), int(parts[1]), float(parts[2])
        except (ValueError, IndexError):
            raise FaglError(f"--grasp '{text}' is neither a file nor ROW,COL,ANGLE (cells, degrees)") from None
        if len(parts) != 3:
            raise FaglError(f"--grasp '{text}' is neither a file nor ROW,COL,ANGLE (cells, degrees)")
        return _jaws({"row": row, "col": col, "angle_deg": angle}, text)
    try:
        record = json.loads(Path(text).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise FaglError(f"{text}: not readable JSON ({error})") from None
    if not isinstance(record, dict):
        raise FaglError(f"{text}: expected a JSON object")
    return _jaws(record.get("jaws", record), text)


def _jaws(record: dict, where: str) -> Jaws:
    gripper = GripperConfig()
    try:
        phi = float(record["phi"]) if "phi" in record else math.radians(float(record["angle_deg"]))
        jaws = Jaws(
            int(record["row"]),
            int(record["col"]),
            phi,
            float(record.get("opening_m", gripper.max_opening_m)),
            float(record.get("finger_width_m", gripper.finger_width_m)),
        )
    except (KeyError, TypeError, ValueError):
        raise FaglError(f"{where}: a grasp needs row, col and angle_deg (or phi, radians)") from None
    if not (jaws.opening_m > 0 and jaws.finger_width_m > 0 and math.isfinite(phi)):
        raise FaglError(f"{where}: opening_m and finger_width_m must be positive, the angle finite")
    return jaws


# --- the picture -------------------------------------------------------------------------

SCALE = 2  # screen pixels per heightmap cell
FOOTER = 64  # pixels of caption under the panels: DEG on two lines, the labels on a third
JAWS_BGR, FOOTPRINT_BGR = (0, 220, 255), (60, 220, 60)


def picture(result: Assessment, path: Path) -> Path:
    """Three panels: I^- with the jaws and the footprint; both Otsu masks and the changed cells
    (red: foreground lost, blue: foreground gained; bright where no one-cell shift explains
    them); I^+ with the jaws. A caption gives DEG and the labels."""
    m = result.masks
    both = (m["before"] & m["after"]).astype(np.uint8)[..., None] * np.array([90, 90, 90], np.uint8)
    masks = both.copy()
    for which, dim, bright in (("before", (0, 0, 110), (40, 40, 255)), ("after", (110, 0, 0), (255, 60, 40))):
        lost = m["changed"] & m[which]
        masks[lost] = dim
        masks[lost & m["unexplained"]] = bright
    panels = [
        cv2.cvtColor(result.before.color, cv2.COLOR_RGB2BGR),
        masks,
        cv2.cvtColor(result.after.color, cv2.COLOR_RGB2BGR),
    ]
    titles = ("I- : jaws, footprint", "B(I-) vs B(I+): changed", "I+ : jaws")
    corners = np.round((result.jaws.corners(result.resolution_m) + 0.5) * SCALE).astype(np.int32)
    outline = cv2.dilate(m["footprint"].view(np.uint8), np.ones((3, 3), np.uint8)) - m["footprint"].view(np.uint8)
    drawn = []
    for i, (panel, title) in enumerate(zip(panels, titles)):
        big = cv2.resize(panel, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
        if i < 2:
            rim = cv2.resize(outline, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST).view(bool)
            big[rim] = FOOTPRINT_BGR
        cv2.polylines(big, [corners], True, JAWS_BGR, 1, cv2.LINE_AA)
        header = np.zeros((22, big.shape[1], 3), np.uint8)
        cv2.putText(header, title, (4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (230, 230, 230), 1, cv2.LINE_AA)
        drawn.append(np.vstack([header, big]))
    image = np.hstack(drawn)
    d, lab = result.as_dict(), result.label
    values = list(d["deg"].items())
    captions = ["DEG  " + "  ".join(f"{norm} {value:.3f}" for norm, value in values[i : i + 5]) for i in (0, 5)]
    labels = f"g={int(result.g)}  DEG[{lab.deg_norm}]={lab.deg:.3f}  A={lab.adg:.3f}  A_hat={lab.adg_hat:.3f}"
    labels += f"  R={lab.feedback:.3f}"
    footer = np.zeros((FOOTER, image.shape[1], 3), np.uint8)
    for line, text in enumerate((*captions, labels)):
        cv2.putText(footer, text, (4, 16 + 20 * line), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (230, 230, 230), 1, cv2.LINE_AA)
    from fagl_bench.protocol.store import writable_folder  # pandas, which nothing else here needs

    path = Path(path)
    writable_folder(path.parent)
    try:
        written = cv2.imwrite(str(path), np.vstack([image, footer]))
    except cv2.error:
        written = False
    if not written:
        raise FaglError(f"{path}: the picture could not be written (a .png name in a writable folder?)")
    return path
