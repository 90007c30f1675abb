"""`run --save-captures`: each attempt's two camera frames, as capture folders, under its run.

`<run folder>/captures/<attempt>/before/` and `after/` are capture folders (fagl_bench/captures.py)
of O^- and O^+, the frames the row's DEG was measured on, and `grasp.json` holds the grasp, its
jaws on the heightmap grid and what the harness measured. Nothing here enters a row.

A scene's frames are written while it is played, by whichever process plays it, under
`captures/.scenes/<scene seed>/<k>/` (the k-th attempt of the scene); the run moves them to
their attempt number when it keeps the row (a parallel run numbers its rows only then) and, at
the end, removes the frames of scenes played past the planned attempts.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np

from fagl_bench.captures import write_capture
from fagl_bench.config import WorkspaceConfig
from fagl_bench.norms import DEG_NORMS
from fagl_bench.quality import Jaws
from fagl_bench.sim.camera import Pinhole
from fagl_bench.sim.rss import Outcome

FOLDER = "captures"
STAGING = ".scenes"


def staged(root: Path, scene_seed: int, scene_attempt: int) -> Path:
    return root / STAGING / str(scene_seed) / str(scene_attempt)


def begin_scene(root: Path, scene_seed: int) -> None:
    """Forget the frames of an earlier, unfinished play of the scene."""
    shutil.rmtree(root / STAGING / str(scene_seed), ignore_errors=True)


def write_attempt(
    folder: Path, outcome: Outcome, camera: Pinhole, workspace: WorkspaceConfig, jaws: Jaws, scene_seed: int, k: int
) -> None:
    """One attempt's before/ and after/ capture folders and its grasp.json."""
    for name, maps in (("before", outcome.before), ("after", outcome.after)):
        write_capture(folder / name, maps.capture, camera, workspace)
    record = {"scene_seed": scene_seed, "scene_attempt": k, **grasp_record(outcome, jaws, workspace)}
    (folder / "grasp.json").write_text(json.dumps(record, indent=1) + "\n")


def grasp_record(outcome: Outcome, jaws: Jaws, workspace: WorkspaceConfig) -> dict:
    """grasp.json: the pixel and angle a method chose, the grasp pose, the jaws' closing rectangle
    (cells and world metres) and what the harness measured."""
    attempt, grasp = outcome.attempt, outcome.attempt.grasp
    cos, sin = math.cos(grasp.phi), math.sin(grasp.phi)
    tcp = [[cos, -sin, 0.0, grasp.x], [sin, cos, 0.0, grasp.y], [0.0, 0.0, 1.0, grasp.z], [0.0, 0.0, 0.0, 1.0]]
    corners = jaws.corners(workspace.resolution_m)
    x, y = workspace.position_of(corners[:, 1], corners[:, 0])  # cell coordinates are cell centres
    return {
        "pixel": None if grasp.pixel is None else [int(v) for v in grasp.pixel],
        "angle_deg": math.degrees(grasp.phi),
        "pose": {"x": grasp.x, "y": grasp.y, "z": grasp.z, "phi": grasp.phi, "omega": grasp.omega},
        "tcp_pose": tcp,
        "jaws": {
            "row": jaws.row,
            "col": jaws.col,
            "phi": jaws.phi,
            "opening_m": jaws.opening_m,
            "finger_width_m": jaws.finger_width_m,
            "corners_cell": corners.tolist(),
            "corners_xy": np.stack([x, y], axis=1).tolist(),
        },
        "measured": {
            "g": attempt.g,
            "outcome": attempt.outcome,
            "deg": {norm: attempt.deg.value(norm) for norm in DEG_NORMS},
        },
    }


def keep(root: Path, row: dict) -> None:
    """Move a kept row's frames to captures/<attempt>/ (replacing those of an earlier play)."""
    source = staged(root, int(row["scene_seed"]), int(row["scene_attempt"]))
    if not source.exists():
        return
    target = root / f"{int(row['attempt']):04d}"
    shutil.rmtree(target, ignore_errors=True)
    source.rename(target)


def finish(root: Path) -> None:
    """Remove the frames of scenes played but not kept."""
    shutil.rmtree(root / STAGING, ignore_errors=True)
