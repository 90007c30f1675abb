"""Captures in, ADG out: capture folders, `run --save-captures`, `quality` and its bad input."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.assess import assess
from fagl_bench.cli import app
from fagl_bench.norms import DEG_NORMS
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig
from tests.test_cli import assert_one_line_error

runner = CliRunner()
CELL, N = 0.002, 224  # the hand-made grid: 224 x 224 cells of 2 mm around the origin
HEIGHT = 0.5  # the hand-made camera looks straight down from 0.5 m


def column(norm: str) -> str:
    return "deg_" + norm.replace("-", "_")


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> dict[str, tuple[Path, pd.DataFrame]]:
    """Two oracle attempts on a scattered and a cluttered scene, their frames saved."""
    root = tmp_path_factory.mktemp("captures")
    out = {}
    for scenario in ("scattered", "cluttered"):
        result = run_benchmark(EvalConfig.of("oracle", scenario, attempts=2), root, Execution(captures=True))
        out[scenario] = (result.folder / "captures", result.rows)
    return out


@pytest.mark.parametrize("scenario", ["scattered", "cluttered"])
def test_quality_on_saved_captures_gives_the_rows_deg_exactly(saved, scenario):
    captures, rows = saved[scenario]
    assert sorted(p.name for p in captures.iterdir()) == ["0000", "0001"]  # no staging left behind
    for _, row in rows.iterrows():
        folder = captures / f"{int(row['attempt']):04d}"
        result = assess(folder / "before", folder / "after", folder / "grasp.json", g=bool(row["g"]))
        for norm, value in result.as_dict()["deg"].items():
            assert value == row[column(norm)], (scenario, norm)
        assert (result.label.adg, result.label.feedback) == (row["adg"], row["feedback"])
        record = json.loads((folder / "grasp.json").read_text())
        assert record["pixel"] == [row["row"], row["col"], row["angle"]]
        assert record["measured"]["outcome"] == row["outcome"]


def test_saving_captures_leaves_the_rows_as_they_are(saved, tmp_path):
    _, rows = saved["cluttered"]
    plain = run_benchmark(EvalConfig.of("oracle", "cluttered", attempts=2), tmp_path).rows
    timing = ["decide_s", "physics_s", "render_s", "total_s"]
    pd.testing.assert_frame_equal(plain.drop(columns=timing), rows.drop(columns=timing))
    assert not (run_benchmark(EvalConfig.of("oracle", "cluttered", attempts=2), tmp_path).folder / "captures").exists()


def test_quality_json_and_picture(saved, tmp_path):
    captures, rows = saved["scattered"]
    folder, picture = captures / "0000", tmp_path / "pic" / "q.png"
    args = ["quality", "--before", str(folder / "before"), "--after", str(folder / "after")]
    result = runner.invoke(app, [*args, "--grasp", str(folder / "grasp.json"), "--json", "--out", str(picture)])
    assert result.exit_code == 0, result.output
    printed = json.loads(result.output)
    assert set(printed["deg"]) == set(DEG_NORMS)
    assert printed["deg"]["local-tol"] == rows.iloc[0]["deg_local_tol"]
    assert {"adg", "adg_hat", "feedback"} <= set(printed)
    image = cv2.imread(str(picture))
    assert image.shape == (22 + 2 * N + 64, 3 * 2 * N, 3)  # three panels of 2 px a cell, title, caption


# --- a capture made by hand: a camera straight down over one square -------------------------


def write_hand_capture(folder: Path, square: tuple[int, int] | None, depth_scale: float = 0.001, floor: float = 0.0):
    """A 224 x 224 frame whose pixel (v, u) sees cell (v, u) of the floor, written with the test's
    own code: a dark tray, and a 20 x 20 red square at (row, col) if given; depth in mm."""
    folder.mkdir(parents=True, exist_ok=True)
    rgb = np.full((N, N, 3), (30, 30, 35), np.uint8)
    if square is not None:
        r, c = square
        rgb[r : r + 20, c : c + 20] = (200, 30, 30)  # gray 81 in RGB; 49 if read as BGR
    cv2.imwrite(str(folder / "color.png"), rgb[..., ::-1])
    cv2.imwrite(str(folder / "depth.png"), np.full((N, N), round(HEIGHT / depth_scale), np.uint16))
    f = HEIGHT / CELL  # one pixel is one 2 mm cell at the floor
    pose = [[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, HEIGHT + floor], [0, 0, 0, 1]]  # x right, y down, looking down
    record = {
        "intrinsics": [[f, 0, N / 2], [0, f, N / 2], [0, 0, 1]],
        "pose": pose,
        "depth_scale": depth_scale,
        "workspace": {"bounds": [[-0.224, 0.224], [-0.224, 0.224], [floor, floor + 0.25]], "cell_m": CELL},
    }
    (folder / "camera.json").write_text(json.dumps(record))


def test_a_part_taken_away_reads_as_worked_out_by_hand(tmp_path):
    write_hand_capture(tmp_path / "before", (100, 100))
    write_hand_capture(tmp_path / "after", None)
    result = assess(tmp_path / "before", tmp_path / "after", "110,110,0")  # jaws on the square
    deg = result.as_dict()["deg"]
    # 400 cells turn background; the union is those 400, the footprint the whole square (the depth
    # images are flat, so the median-filtered frames are the same frames)
    hw = 400 / N**2
    assert deg == {"union": 1.0, "hw": hw, "local": 1.0, "union-tol": 1.0, "hw-tol": hw, "local-tol": 1.0,
                   "union-tol2": 1.0, "hw-tol2": hw, "local-tol2": 1.0,
                   "union-tol2-med": 1.0, "hw-tol2-med": hw, "local-tol2-med": 1.0}  # fmt: skip
    assert (result.label.adg, result.label.adg_hat, result.label.feedback) == (0.0, 0.0, 0.5)  # g = 1, A <= 1 - c_3


def test_a_part_moved_one_cell_is_explained_by_the_tolerance(tmp_path):
    write_hand_capture(tmp_path / "before", (100, 100), depth_scale=0.0001, floor=0.3)  # a table 30 cm up
    write_hand_capture(tmp_path / "after", (100, 101), depth_scale=0.0001, floor=0.3)
    deg = assess(tmp_path / "before", tmp_path / "after", "110,110,90").as_dict()["deg"]
    # a column of 20 lost on the left, 20 gained on the right; each is one cell from the other's edge
    assert (deg["union"], deg["local"], deg["hw"]) == (40 / 420, 40 / 400, 40 / N**2)
    assert deg["union-tol"] == deg["local-tol"] == deg["local-tol2"] == 0.0
    unchanged = assess(tmp_path / "before", tmp_path / "before", "110,110,90")
    assert unchanged.as_dict()["deg"] == dict.fromkeys(DEG_NORMS, 0.0) and unchanged.label.feedback == 2.0
    assert assess(tmp_path / "before", tmp_path / "before", "110,110,90", g=False).label.feedback == 0.0


def test_a_part_moved_two_cells_is_explained_by_the_wide_tolerance_only(tmp_path):
    write_hand_capture(tmp_path / "before", (100, 100))
    write_hand_capture(tmp_path / "after", (100, 102))
    deg = assess(tmp_path / "before", tmp_path / "after", "110,110,0").as_dict()["deg"]
    # columns 100-101 lost, 120-121 gained (80 cells); of them, 100 and 121 lie two cells from the
    # other image's square: 40 no one-cell shift explains, none that a two-cell shift leaves
    assert (deg["union"], deg["union-tol"], deg["local-tol"]) == (80 / 440, 40 / 440, 40 / 400)
    assert deg["union-tol2"] == deg["local-tol2"] == deg["hw-tol2"] == 0.0


def test_a_vpg_log_reads_as_the_capture_folder_of_the_same_images(saved, tmp_path):
    captures, _ = saved["cluttered"]
    source = captures / "0001"
    folders = {}
    for name in ("before", "after"):  # capture folders holding only the 16-bit depth (0.1 mm)
        folders[name] = tmp_path / "plain" / name
        shutil.copytree(source / name, folders[name])
        (folders[name] / "depth.npy").unlink()
    camera = json.loads((source / "before" / "camera.json").read_text())
    log = tmp_path / "vpg"
    for sub in ("info", "data/color-images", "data/depth-images"):
        (log / sub).mkdir(parents=True)
    np.savetxt(log / "info" / "camera-intrinsics.txt", camera["intrinsics"])
    np.savetxt(log / "info" / "camera-pose.txt", camera["pose"])
    np.savetxt(log / "info" / "camera-depth-scale.txt", [1.0])
    np.savetxt(log / "info" / "heightmap-boundaries.txt", camera["workspace"]["bounds"])
    np.savetxt(log / "info" / "heightmap-resolution.txt", [camera["workspace"]["cell_m"]])
    for iteration, name in ((41, "before"), (42, "after")):
        shutil.copy(source / name / "color.png", log / "data" / "color-images" / f"{iteration:06d}.0.color.png")
        shutil.copy(source / name / "depth.png", log / "data" / "depth-images" / f"{iteration:06d}.0.depth.png")
    grasp = str(source / "grasp.json")
    args = ["quality", "--grasp", grasp, "--json"]
    from_folders = runner.invoke(app, [*args, "--before", str(folders["before"]), "--after", str(folders["after"])])
    from_log = runner.invoke(app, [*args, "--vpg-log", str(log), "--iteration", "41"])
    assert from_folders.exit_code == 0 and from_log.exit_code == 0, from_folders.output + from_log.output
    assert json.loads(from_log.output)["deg"] == json.loads(from_folders.output)["deg"]


# --- bad captures: one line each ------------------------------------------------------------


def broken_pair(saved, tmp_path) -> tuple[Path, Path, str]:
    captures, _ = saved["scattered"]
    before, after = tmp_path / "b", tmp_path / "a"
    shutil.copytree(captures / "0000" / "before", before)
    shutil.copytree(captures / "0000" / "after", after)
    return before, after, str(captures / "0000" / "grasp.json")


def edit_camera(folder: Path, key: str, value) -> None:
    record = json.loads((folder / "camera.json").read_text())
    record[key] = value
    (folder / "camera.json").write_text(json.dumps(record))


BREAKS = {
    "no such file": lambda b, a: (b / "color.png").unlink(),
    "must be 16-bit": lambda b, a: (
        (b / "depth.npy").unlink(),
        cv2.imwrite(str(b / "depth.png"), np.zeros((9, 9), np.uint8)),
    ),
    "2-D float array": lambda b, a: np.save(b / "depth.npy", np.zeros((5, 5), np.int32)),
    "the color image is": lambda b, a: cv2.imwrite(str(b / "color.png"), np.zeros((10, 12, 3), np.uint8)),
    "I^- and I^+ must match": lambda b, a: (
        cv2.imwrite(str(a / "color.png"), np.zeros((10, 12, 3), np.uint8)),
        np.save(a / "depth.npy", np.ones((10, 12), np.float32)),
    ),
    "intrinsics must be 3 x 3": lambda b, a: edit_camera(b, "intrinsics", [[600, 0, 320], [0, 600, 240]]),
    "not a rigid transform": lambda b, a: edit_camera(b, "pose", (2 * np.eye(4)).tolist()),
    "depth_scale must be": lambda b, a: edit_camera(b, "depth_scale", 0),
}


@pytest.mark.parametrize("fragment", list(BREAKS))
def test_a_bad_capture_is_one_line(saved, tmp_path, fragment):
    before, after, grasp = broken_pair(saved, tmp_path)
    BREAKS[fragment](before, after)
    result = runner.invoke(app, ["quality", "--before", str(before), "--after", str(after), "--grasp", grasp])
    assert_one_line_error(result, fragment)


@pytest.mark.parametrize(
    ("grasp", "fragment"),
    [("500,10,0", "outside the 224 x 224"), ("12,abc", "neither a file nor ROW,COL,ANGLE"), ("1,2,3,4", "neither")],
)
def test_a_bad_grasp_is_one_line(saved, tmp_path, grasp, fragment):
    before, after, _ = broken_pair(saved, tmp_path)
    result = runner.invoke(app, ["quality", "--before", str(before), "--after", str(after), "--grasp", grasp])
    assert_one_line_error(result, fragment)


def test_quality_needs_two_frames_from_one_place(tmp_path):
    assert_one_line_error(runner.invoke(app, ["quality", "--grasp", "1,1,0"]), "give --before and --after")
    vpg = ["quality", "--grasp", "1,1,0", "--vpg-log", str(tmp_path)]
    assert_one_line_error(runner.invoke(app, vpg), "needs --iteration")
    assert_one_line_error(runner.invoke(app, [*vpg, "--iteration", "3"]), "no such file")
