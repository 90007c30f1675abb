import json

import cv2
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app

runner = CliRunner()


def invoke(*args: str):
    return runner.invoke(app, list(args))


def assert_one_line_error(result, fragment: str):
    assert result.exit_code != 0
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1, result.output
    assert lines[0].startswith("error:") and fragment in lines[0], lines[0]
    assert "Traceback" not in result.output


def test_objects_json_lists_every_kind():
    result = invoke("objects", "--set", "unseen", "--json")
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)
    assert len(rows) == 6
    for row in rows:
        assert {"name", "set", "extent_mm", "mass_g"} <= set(row)
        assert row["set"] == "unseen" and len(row["extent_mm"]) == 3 and row["mass_g"] > 0


def test_objects_table():
    result = invoke("objects", "--set", "blocks")
    assert result.exit_code == 0 and "arch" in result.output and "9 kinds" in result.output


def test_scenes_writes_heightmaps_and_scene_file(tmp_path):
    result = invoke(
        "scenes", "--scenario", "scattered", "--objects", "seen", "--seed", "1000002", "--out", str(tmp_path)
    )
    assert result.exit_code == 0, result.output
    assert "committed evaluation scene" in result.output
    color, depth = cv2.imread(str(tmp_path / "color.png")), cv2.imread(str(tmp_path / "depth.png"))
    assert color.shape == (224, 224, 3) and depth.shape == (224, 224, 3)
    scene = json.loads((tmp_path / "scene.json").read_text())
    assert scene["scenario"] == "scattered" and scene["seed"] == 1000002 and 4 <= len(scene["parts"]) <= 6


def test_scenes_generates_a_fresh_scene_for_a_training_seed(tmp_path):
    result = invoke("scenes", "--scenario", "single", "--objects", "blocks", "--seed", "7", "--out", str(tmp_path))
    assert result.exit_code == 0, result.output
    assert "generated: 1 parts" in result.output


@pytest.mark.parametrize(
    "args,fragment",
    [
        (("scenes", "--scenario", "heap"), "unknown scenario 'heap'"),
        (("scenes", "--objects", "gears"), "unknown object set 'gears'"),
        (("objects", "--set", "/no/such/folder"), "unknown object set '/no/such/folder'"),
    ],
)
def test_bad_input_gets_one_clear_error_line(tmp_path, args, fragment):
    assert_one_line_error(invoke(*args, *(["--out", str(tmp_path)] if args[0] == "scenes" else [])), fragment)


@pytest.mark.parametrize(
    "command",
    [
        ("run", "--method", "random", "--scenario", "single"),
        ("table",),
        ("ablate", "--delta", "0.5"),
        ("reproduce", "--dry-run"),
    ],
)
def test_zero_seeds_is_one_error_line_on_every_command_that_takes_them(tmp_path, command):
    result = invoke(*command, "--seeds", "0", "--results", str(tmp_path / "r"))
    assert_one_line_error(result, "--seeds must be at least 1, got 0")
    assert not (tmp_path / "r" / "runs").exists()  # refused before anything ran


def test_a_file_that_is_not_a_mesh(tmp_path):
    (tmp_path / "notes.obj").write_text("shopping list: nuts, bolts\n")
    assert_one_line_error(invoke("objects", "--set", str(tmp_path)), "not a readable mesh")


def test_version():
    import tomllib
    from pathlib import Path

    project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"]
    result = invoke("--version")
    assert result.exit_code == 0 and result.output == f"fagl-bench {project['version']}\n"  # the package's own
