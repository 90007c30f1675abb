"""Objects nobody here made: pybullet_data's random_urdfs, 9-15 cm blobs at their own URDF scale.
A scene that cannot be built says which part and why; --fit-gripper scales URDF kinds too."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import pybullet_data
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.config import DEFAULT_WORLD
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.world import World

BLOBS = ("006", "012", "015", "019")  # 31 x 150 x 91, 92 x 93 x 92, 30 x 123 x 91, 93 x 122 x 91 mm


@pytest.fixture
def blobs(tmp_path) -> Path:
    folder = tmp_path / "blobs"
    for name in BLOBS:
        shutil.copytree(Path(pybullet_data.getDataPath()) / "random_urdfs" / name, folder / name)
    return folder


def test_a_blob_no_jaw_closes_on_is_one_warning_line_naming_it(blobs):
    result = CliRunner().invoke(app, ["objects", "--objects", str(blobs)])
    assert result.exit_code == 0, result.output
    warned = [line for line in result.output.splitlines() if line.startswith("warning:")]
    # every side of 012 (92 x 93 x 92 mm) and of 019 (93 x 122 x 91) is wider than the 85 mm jaws;
    # 006 and 015 rest on a 31 mm and a 30 mm side
    assert [line.split("'")[1] for line in warned] == ["012", "019"]
    assert "no 85 mm jaw closes on it in any resting pose; --fit-gripper" in warned[0]


def test_a_scene_that_cannot_be_built_names_a_part_and_the_reason(blobs, tmp_path):
    args = ["scenes", "--scenario", "scattered", "--objects", str(blobs), "--seed", "5", "--no-preview"]
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "out")])
    errors = [line for line in result.output.splitlines() if not line.startswith("warning:")]
    assert result.exit_code == 1 and len(errors) == 1, result.output
    assert errors[0].startswith("error: could not build a valid 'scattered' scene of 'blobs' for seed 5")
    assert "no room for '015' (156 mm across at any yaw) apart from the others" in errors[0]
    assert "try --fit-gripper" in errors[0]


def test_fit_gripper_scales_a_urdf_kind_its_mass_and_its_inertia(blobs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        own = load_object_set(str(blobs)).kind("006")
    fitted = load_object_set(str(blobs), fit_gripper=True).kind("006")
    s = 0.080 / 0.150  # the longest side, 150 mm, becomes 80 mm
    assert fitted.scale == pytest.approx(s, rel=0.01)
    assert fitted.extent_m.max() == pytest.approx(0.080, abs=1e-9)
    assert fitted.extent_m == pytest.approx(own.extent_m * fitted.scale, abs=1e-9)
    assert own.mass_kg == pytest.approx(0.1) and fitted.mass_kg == pytest.approx(0.1 * fitted.scale**3)
    with World(DEFAULT_WORLD) as world:
        big, small = world.add_part(own, (0.0, 0.1, 0.1)), world.add_part(fitted, (0.0, -0.1, 0.1))
        info_big, info_small = world.client.getDynamicsInfo(big, -1), world.client.getDynamicsInfo(small, -1)
        assert info_small[0] == pytest.approx(0.1 * fitted.scale**3)
        assert info_small[2] == pytest.approx([i * fitted.scale**5 for i in info_big[2]], rel=1e-6)
        world.settle()
        lo, hi = world.bounds(small)  # tight bounds from the kind's points, on the tray
        assert lo[2] == pytest.approx(0.0, abs=0.003) and hi[2] - lo[2] < 0.081


@pytest.mark.parametrize("scenario", ["single", "scattered", "cluttered"])
def test_fitted_blobs_build_every_scenario_and_the_oracle_grasps_them(blobs, tmp_path, scenario):
    args = ["run", "--method", "oracle", "--objects", str(blobs), "--fit-gripper", "--scenario", scenario]
    result = CliRunner().invoke(app, [*args, "--attempts", "3", "--results", str(tmp_path / "results")])
    assert result.exit_code == 0, result.output
    # the oracle reads the true geometry: every fitted blob (80 mm at its longest) is a part an
    # 85 mm jaw closes on, so each of its 3 grasps lifts one (1.00); unfitted, 012 and 019 cannot be
    assert "3 attempts" in result.output and "GSR 1.00" in result.output, result.output


def test_a_blob_set_at_its_own_scale_is_refused_in_one_line_by_run(blobs, tmp_path):
    args = ["run", "--method", "oracle", "--objects", str(blobs), "--scenario", "scattered", "--attempts", "2"]
    result = CliRunner().invoke(app, [*args, "--results", str(tmp_path / "results")])
    lines = [line for line in result.output.splitlines() if line.strip() and not line.startswith("warning:")]
    assert result.exit_code == 1 and len(lines) == 1 and "Traceback" not in result.output, result.output
    assert lines[0].startswith("error: could not build a valid 'scattered' scene") and "no room for" in lines[0]


def test_a_study_evaluates_a_user_set_beside_seen_and_unseen(blobs, tmp_path):
    from fagl_bench.report import study

    jobs = study.plan("smoke", 1, 1, methods=None, objects=(str(blobs),), fit_gripper=True)
    held_out = [j.config for j in jobs if j.kind == "evaluate" and j.config.objects == str(blobs.resolve())]
    assert len(held_out) == 7 * 3 and all(c.fit_gripper for c in held_out)  # every method, every scenario
    assert not any(j.config.fit_gripper for j in jobs if j.kind == "evaluate" and j.config.objects == "seen")
    args = ["reproduce", "--profile", "smoke", "--seeds", "1", "--attempts", "1", "--method", "random", "--objects",
            str(blobs), "--fit-gripper", "--results", str(tmp_path / "results")]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    table = (tmp_path / "results" / "studies" / "smoke" / "table_blobs.csv").read_text()
    assert [line.split(",")[:3] for line in table.splitlines()[1:]] == [
        ["blobs", "random", s] for s in ("cluttered", "scattered", "single")
    ]
