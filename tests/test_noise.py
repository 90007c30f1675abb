"""A camera that is not perfect: each noise model's statistics on synthetic depth images, its
seeding, and noisy runs that are as reproducible as clean ones."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.protocol.evaluate import evaluate
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.sim.noise import CameraNoise
from fagl_bench.types import TIMING_COLUMNS
from tests.test_cli import assert_one_line_error

FLAT = np.full((300, 300), 0.6, np.float32)


def error(model: str, depth=FLAT, scene=7, frame=0, **kw) -> np.ndarray:
    return CameraNoise(model, **kw).apply(depth, scene, frame).astype(np.float64) - depth


@pytest.mark.parametrize("model", ["norm", "trans"])
def test_gaussian_noise_has_sd_5_mm_and_no_bias(model):
    e = error(model)
    assert abs(e.mean()) < 2e-4 and e.std() == pytest.approx(0.005, rel=0.03)


def test_trans_reads_across_a_step_as_often_as_a_shift_rounds_over():
    step = np.full((20000, 100), 0.6, np.float32)
    step[:, 50:] = 0.5
    seen = CameraNoise("trans").apply(step, 1, 0)
    across = np.mean(seen[:, 49] < 0.55)  # the column left of the step reads the right side
    # when its column shift rounds to +1 or more: P(N(0, 1) > 0.5) = 0.3085 (rows stay on the same
    # side); over 20000 rows the share's sd is 0.0033, so 0.012 is 3.7 sd, and a jitter of 1.1 px
    # (P(N(0, 1.1) > 0.5) = 0.3247), 1.2 px (0.3385) or 0.9 px (0.2893) falls outside
    assert across == pytest.approx(0.3085, abs=0.012)


def test_dex_scales_each_scene_once_with_a_gamma_of_mean_1_and_sd_3_percent():
    scales = []
    for scene in range(400):
        frames = [CameraNoise("dex").apply(FLAT, scene, frame) for frame in range(2)]
        medians = [float(np.median(f)) / 0.6 for f in frames]
        scales.append(medians[0])
        assert medians[0] == pytest.approx(medians[1], abs=2e-3)  # one calibration for the scene's frames
    # gamma(shape 1000, scale 1/1000): mean 1, sd 1/sqrt(1000) = 0.0316
    assert np.mean(scales) == pytest.approx(1.0, abs=0.005) and np.std(scales) == pytest.approx(0.0316, rel=0.12)


def test_dex_adds_a_correlated_field_to_half_the_frames():
    fields = []
    for frame in range(300):
        seen = CameraNoise("dex").apply(FLAT, 3, frame).astype(np.float64)
        fields.append(seen - np.median(seen))
    spread = np.array([f.std() for f in fields])
    with_field = spread > 1e-4
    assert with_field.mean() == pytest.approx(0.5, abs=0.08)
    field = np.stack([f for f, on in zip(fields, with_field) if on])
    # iid N(0, 5 mm) nodes 4 px apart, interpolated bilinearly: sd 5 mm x 2/3 (E[(1-t)^2 + t^2] = 2/3 per axis)
    assert field.std() == pytest.approx(0.005 * 2 / 3, rel=0.12)
    neighbours = np.corrcoef(field[:, :, :-1].ravel(), field[:, :, 1:].ravel())[0, 1]
    assert neighbours > 0.8  # correlated, unlike per-pixel noise


@pytest.mark.parametrize(("z", "sd"), [(0.4, 0.0012), (1.0, 0.0012 + 0.0019 * 0.36)])
def test_kinect_axial_noise_follows_nguyen_et_al(z, sd):
    e = error("kinect", np.full((300, 300), z, np.float32))
    assert np.isfinite(e).all()  # a flat surface has no shadow and no step
    assert e.std() == pytest.approx(sd, rel=0.04) and abs(e.mean()) < 1e-4


def test_kinect_has_no_reading_in_the_projectors_shadow_and_at_the_step():
    step = np.full((400, 100), 0.6, np.float32)
    step[:, 50:] = 0.5  # the right half is 10 cm closer
    seen = CameraNoise("kinect", fx_px=616.0).apply(step, 2, 0)
    invalid = ~np.isfinite(seen)
    # disparity 616 x 0.075 / z: 92.4 px on the right, 77.0 px on the left, 15.4 px apart, so the
    # 15 columns left of the step are not lit; the step's first column is dropped half the time
    assert invalid[:, 35:50].all() and not invalid[:, :35].any() and not invalid[:, 51:].any()
    assert invalid[:, 50].mean() == pytest.approx(0.5, abs=0.08)


def test_draws_are_seeded_by_scene_and_frame():
    a, b = CameraNoise("norm").apply(FLAT, 5, 3), CameraNoise("norm").apply(FLAT, 5, 3)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, CameraNoise("norm").apply(FLAT, 5, 4))
    assert not np.array_equal(a, CameraNoise("norm").apply(FLAT, 6, 3))
    assert CameraNoise("none").apply(FLAT, 5, 3) is FLAT


def test_the_noise_enters_ids_and_labels_only_when_there_is_one():
    assert EvalConfig.of("oracle", "single").run_id == "oracle__single__seen__seed0__local-tol"
    assert EvalConfig.of("oracle", "single", camera_noise="dex").run_id == "oracle@dex__single__seen__seed0__local-tol"
    assert TrainConfig.of("ain").run_id == "ain__quick__lite__delta1__parts__seed0"
    trained = EvalConfig.of("ain", "single", camera_noise="dex", train_noise="dex")
    assert trained.label == "ain-lite-quick-d1-dex@dex"
    assert trained.training.run_id == "ain__quick__lite__delta1__parts__dex__seed0"
    assert EvalConfig.of("ain", "single", camera_noise="kinect").training.run_id == TrainConfig.of("ain").run_id


def comparable(rows) -> pd.DataFrame:
    frame = pd.DataFrame(rows).drop(columns=list(TIMING_COLUMNS))
    return frame.assign(**{c: frame[c].map(tuple) for c in ("others_moved_mm", "others_rotated_deg")})


def test_a_noisy_run_is_reproducible_and_resumes_exactly():
    config = EvalConfig.of("oracle", "scattered", attempts=10, camera_noise="trans")
    rows = evaluate(config)
    clean = evaluate(EvalConfig.of("oracle", "scattered", attempts=10))
    assert not comparable(rows)["deg_union"].equals(comparable(clean)["deg_union"])  # the frames were noisy
    first = [r for r in rows if r["scene_seed"] == rows[0]["scene_seed"]]
    assert 0 < len(first) < len(rows)
    resumed = evaluate(config, done=first)  # the later scenes played again, in a fresh world
    assert comparable(resumed).equals(comparable(rows))


@pytest.mark.parametrize("model", ["none", "norm", "trans", "dex", "kinect"])
def test_run_takes_every_noise_model_and_its_manifest_names_it(tmp_path, model):
    args = ["run", "--method", "oracle", "--scenario", "single", "--attempts", "2", "--results", str(tmp_path)]
    result = CliRunner().invoke(app, [*args, "--camera-noise", model])
    assert result.exit_code == 0, result.output
    (manifest,) = (tmp_path / "runs").glob("*/manifest.json")
    assert json.loads(manifest.read_text())["config"]["camera_noise"] == model
    assert ("@" in manifest.parent.name) == (model != "none")


def test_an_unknown_noise_model_is_one_line(tmp_path):
    result = CliRunner().invoke(app, ["run", "--camera-noise", "fog", "--results", str(tmp_path)])
    assert_one_line_error(result, "unknown --camera-noise 'fog'")
    assert_one_line_error(CliRunner().invoke(app, ["run", "--train-noise", "dex"]), "does not learn")


def reference_rows(label: str, moved: list[float], deg: list[float]) -> pd.DataFrame:
    """Successful attempts of one label, each reading `deg` under every normalization."""
    n = len(moved)
    rows = {"label": label, "method": label.split("@")[0].split("-")[0], "scenario": "single", "objects": "seen"}
    rows.update(seed=0, attempt=range(n), g=True, mu_min=0.5, grasped_moved_mm=moved, others_moved_mm=[[0.0]] * n)
    frame = pd.DataFrame(rows)
    for norm in ("union", "hw", "local", "union_tol", "hw_tol", "local_tol"):
        frame[f"deg_{norm}"] = deg
    return frame


def test_clean_lifts_are_read_per_noise_model():
    from fagl_bench.report.noise_check import by_model, clean_lifts

    rows = pd.concat([
        reference_rows("oracle@norm", [0.5, 0.2, 3.0, 0.9], [0.0, 0.1, 0.5, 0.3]),
        reference_rows("oracle", [0.1, 0.1], [0.0, 0.0]),
        reference_rows("ain-lite-quick-d1-dex@norm", [0.1], [0.9]),  # trained through noise: not a reference
    ])  # fmt: skip
    models = by_model(rows)
    assert sorted(models) == ["none", "norm"] and len(models["norm"]) == 4
    lifts = clean_lifts(models["norm"]).set_index("deg_norm").loc["local-tol"]
    # the three lifts under 1 mm read 0, 0.1 and 0.3: median 0.1, p90 0.1 + 0.8 x 0.2 = 0.26
    assert (lifts["n"], lifts["median"], lifts["max"]) == (3, 0.1, 0.3) and lifts["p90"] == pytest.approx(0.26)


def test_noisy_rows_are_named_apart_and_compared_only_with_rows_through_the_same_camera():
    from fagl_bench.report.labels import noise_of, paper_label, without_noise
    from fagl_bench.report.outputs import noise_of_run, study_folder
    from fagl_bench.report.versus import compare
    from tests.test_tables import study

    assert noise_of("ain-lite-quick-d1-dex@kinect") == ("dex", "kinect") and noise_of("oracle") == ("", "")
    assert without_noise("ain-lite-quick-d1-dex@kinect") == "ain-lite-quick-d1"
    assert without_noise("oracle@dex") == "oracle"
    assert paper_label("oracle@dex") is None and paper_label("fagl-lite-quick-d1-dex") is None
    assert noise_of_run("ain__quick__lite__delta1__parts__dex__paper__seed2") == "dex"
    assert noise_of_run("ain__quick__lite__delta1__parts__seed2") == "none"
    assert study_folder(Path("r"), "quick", "paper", "dex", "kinect") == Path("r/studies/quick-dex@kinect-paper")
    assert study_folder(Path("r"), "quick") == Path("r/studies/quick")
    clean = study({"fagl": [27, 28, 26], "vgl": [10, 12, 9]})
    noisy = study({"fagl": [20, 21, 19], "vgl": [5, 6, 4], "ain": [25, 26, 24]})
    noisy["label"] = noisy["label"] + "@dex"
    table = compare(pd.concat([clean, noisy]), "fagl-lite-quick-d1@dex").set_index("peer")
    assert list(table.index) == ["vgl@dex", "ain@dex"]  # the clean rows are no peers of a noisy FAGL
    assert table.loc["vgl@dex", "GSR"] == pytest.approx((60 - 15) / 90)


def test_a_training_through_noise_is_its_own_run_and_evaluated_by_name(tmp_path, monkeypatch):
    from fagl_bench.learning.checkpoint import load_checkpoint
    from fagl_bench.protocol.checkpoints import checkpoint_dir
    from fagl_bench.protocol.run import run_benchmark
    from fagl_bench.protocol.train import train
    from fagl_bench.registry import REGISTRY
    from tests.test_registry import SPEC

    monkeypatch.setitem(REGISTRY, SPEC.name, SPEC)
    noisy = TrainConfig.of("tallest", "smoke", camera_noise="dex")
    train(noisy, tmp_path)
    assert checkpoint_dir(tmp_path, noisy).name == "tallest__smoke__lite__delta1__parts__dex__seed0"
    meta = load_checkpoint(checkpoint_dir(tmp_path, noisy) / "final.pt")["meta"]
    assert meta["train_config"]["camera_noise"] == "dex"  # the checkpoint says which camera it learned through
    config = EvalConfig.of("tallest", "single", attempts=2, profile="smoke", camera_noise="dex", train_noise="dex")
    result = run_benchmark(config, tmp_path)  # finds the noisy training: nothing is trained again
    assert result.rows["label"].eq("tallest-lite-smoke-d1-dex@dex").all()
    assert not checkpoint_dir(tmp_path, TrainConfig.of("tallest", "smoke")).exists()


def test_scenes_shows_the_scene_through_the_noisy_camera(tmp_path):
    import cv2

    for model in ("none", "kinect"):
        out = tmp_path / model
        result = CliRunner().invoke(app, ["scenes", "--scenario", "single", "--camera-noise", model, "--out", str(out),
                                          "--no-preview"])  # fmt: skip
        assert result.exit_code == 0, result.output
    clean, noisy = (cv2.imread(str(tmp_path / m / "depth.png")) for m in ("none", "kinect"))
    assert clean.shape == noisy.shape and not np.array_equal(clean, noisy)


def camera_rows(label: str, g: list[int], a: list[float], seeds=3) -> pd.DataFrame:
    """The same attempts for every seed of the single scenario (ADG a for each success)."""
    n = len(g)
    frames = []
    for seed in range(seeds):
        frames.append(pd.DataFrame({"label": label, "method": label.split("-")[0].split("@")[0], "scenario": "single",
                                    "objects": "seen", "seed": seed, "attempt": range(n), "g": np.array(g, bool),
                                    "adg": np.array(a, float)}))  # fmt: skip
    return pd.concat(frames, ignore_index=True)


def test_the_drop_is_noisy_minus_clean_on_the_same_checkpoints_and_the_recovery_noisy_training_minus_clean():
    from fagl_bench.report.robustness import clean_camera, clean_training, drops, recovery

    assert clean_camera("ain-lite-quick-d1@dex") == "ain-lite-quick-d1"
    assert clean_camera("fagl-lite-quick-d1-dex@kinect (hw)") == "fagl-lite-quick-d1-dex (hw)"
    assert clean_training("fagl-lite-quick-d1-dex@dex") == "fagl-lite-quick-d1@dex"
    rows = pd.concat([
        camera_rows("fagl-lite-quick-d1", [1] * 10, [0.9] * 10),
        camera_rows("fagl-lite-quick-d1@dex", [1] * 4 + [0] * 6, [0.5] * 10),
        camera_rows("fagl-lite-quick-d1-dex@dex", [1] * 8 + [0] * 2, [0.5] * 10),
        camera_rows("ain-lite-quick-d1@kinect", [1] * 10, [0.9] * 10),  # no clean evaluation of ain: left out
    ])  # fmt: skip
    drop = drops(rows).set_index("label")
    assert list(drop.index) == ["fagl-lite-quick-d1@dex"]  # the training through dex has no clean camera here
    row = drop.loc["fagl-lite-quick-d1@dex"]
    # GSR 4/10 through dex against 10/10: -0.6; AADG 4 x 0.5 / 10 = 0.2 against 0.9: -0.7
    assert (row["GSR"], row["GSR against"], row["camera"]) == (0.4, 1.0, "dex")
    assert row["GSR change"] == pytest.approx(-0.6) and row["AADG change"] == pytest.approx(-0.7)
    assert row["GSR_hi"] < 0 and row["GSR verdict"] == "worse" and row["seeds"] == "3/3"
    back = recovery(rows).set_index("label").loc["fagl-lite-quick-d1-dex@dex"]
    # trained through dex: GSR 8/10 through dex against the clean training's 4/10
    assert back["against"] == "fagl-lite-quick-d1@dex" and back["GSR change"] == pytest.approx(0.4)
    assert back["trained through"] == "dex" and back["GSR verdict"] == "better"
    two = drops(rows[rows["seed"] < 2]).set_index("label").loc["fagl-lite-quick-d1@dex"]
    assert two["GSR verdict"] == "worse? (2 seeds)"  # a clear gap at 2 seeds is not a finding


def test_the_drop_compares_the_seeds_both_sides_have():
    from fagl_bench.report.robustness import drops

    clean = camera_rows("ain-lite-quick-d1", [1] * 10, [0.9] * 10)
    clean.loc[clean["seed"] == 1, "g"] = False  # seed 1: 0 of 10 through a perfect camera
    noisy = camera_rows("ain-lite-quick-d1@dex", [1] * 5 + [0] * 5, [0.5] * 10, seeds=1)  # seed 0 only
    row = drops(pd.concat([clean, noisy])).set_index("label").loc["ain-lite-quick-d1@dex"]
    # seed 0 alone: 5/10 against 10/10 (with seeds 0-2 pooled the clean side would read 20/30)
    assert (row["GSR"], row["GSR against"], row["seeds"]) == (0.5, 1.0, "1/1")
    assert row["GSR change"] == pytest.approx(-0.5)


def test_table_by_camera_reads_the_drop_of_stored_runs(tmp_path):
    for extra in ([], ["--camera-noise", "kinect"]):
        args = ["run", "--method", "oracle", "--scenario", "single", "--attempts", "2", "--results", str(tmp_path)]
        assert CliRunner().invoke(app, [*args, *extra]).exit_code == 0
    result = CliRunner().invoke(app, ["table", "--by", "camera", "--format", "csv", "--results", str(tmp_path)])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(io.StringIO(result.output))
    assert result.output.endswith("\n") and not result.output.endswith("\n\n")  # redirected, it is the CSV
    assert list(zip(table["table"], table["label"], table["against"])) == [("drop", "oracle@kinect", "oracle")]
    assert table.loc[0, "seeds"] == "1/1" and table.loc[0, "GSR verdict"] in ("within noise", "better? (1 seed)",
                                                                               "worse? (1 seed)")  # fmt: skip
    printed = CliRunner().invoke(app, ["table", "--by", "camera", "--results", str(tmp_path)]).output
    assert "| oracle@kinect | oracle | single | 1/1 |" in printed and "no pair of runs to compare" in printed
