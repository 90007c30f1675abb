import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app

from .test_cli import assert_one_line_error

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    results = tmp_path_factory.mktemp("results")
    for method in ("random", "oracle"):
        result = invoke("run", "--method", method, "--scenario", "single", "--attempts", 6, "--results", results)
        assert result.exit_code == 0, result.output
    return results


def test_run_stores_rows_and_a_manifest(stored):
    run = stored / "runs" / "oracle__single__seen__seed0__local-tol"
    rows = pd.read_parquet(run / "attempts.parquet")
    assert len(rows) == 6 and set(rows["method"]) == {"oracle"}
    assert {"g", "outcome", "deg_hw", "deg_union", "adg", "adg_hat", "feedback", "disturbance_max_mm"} <= set(rows)
    manifest = json.loads((run / "manifest.json").read_text())
    assert manifest["complete"] and manifest["attempts_done"] == 6
    assert manifest["physics"]["time_step_s"] == pytest.approx(1 / 240) and manifest["versions"]["pybullet"]


def test_table_in_three_formats(stored):
    rich = invoke("table", "--results", stored)
    assert rich.exit_code == 0 and "oracle" in rich.output and "random" in rich.output and "GSR" in rich.output
    markdown = invoke("table", "--results", stored, "--format", "markdown")
    assert markdown.output.startswith("| method | single GSR | single AADG | single F | single AADG\\|g=1 |")
    csv = invoke("table", "--results", stored, "--format", "csv")
    frame = pd.read_csv(__import__("io").StringIO(csv.output))
    rows = pd.concat(pd.read_parquet(p) for p in stored.glob("runs/*/attempts.parquet"))
    oracle = rows[rows["method"] == "oracle"]
    expected_gsr = oracle["g"].mean()
    assert frame.set_index("method").loc["oracle", "GSR"] == pytest.approx(expected_gsr)
    assert frame.set_index("method").loc["oracle", "AADG"] == pytest.approx((oracle["adg"] * oracle["g"]).mean())


def test_a_stored_run_is_not_run_again(stored):
    before = (stored / "runs" / "random__single__seen__seed0__local-tol" / "attempts.parquet").read_bytes()
    result = invoke("run", "--method", "random", "--scenario", "single", "--attempts", 6, "--results", stored)
    assert result.exit_code == 0 and "already stored" in result.output
    assert (stored / "runs" / "random__single__seen__seed0__local-tol" / "attempts.parquet").read_bytes() == before


@pytest.mark.parametrize(
    "args,fragment",
    [
        (("--method", "magic"), "unknown method 'magic'"),
        (("--attempts", "-3"), "--attempts must be a positive number"),
        (("--scenario", "heap"), "unknown scenario 'heap'"),
        (("--deg-norm", "area"), "unknown --deg-norm 'area'"),
    ],
)
def test_bad_run_input(tmp_path, args, fragment):
    assert_one_line_error(invoke("run", *args, "--results", tmp_path / "r"), fragment)
    assert not (tmp_path / "r").exists()  # nothing created for a refused run


def test_a_results_folder_that_is_not_ours_is_refused_and_left_alone(tmp_path):
    (tmp_path / "thesis.tex").write_text("precious")
    assert_one_line_error(invoke("run", "--attempts", 2, "--results", tmp_path), "not written by fagl-bench")
    assert_one_line_error(invoke("table", "--results", tmp_path), "not written by fagl-bench")
    assert (tmp_path / "thesis.tex").read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis.tex"]


def test_the_shipped_results_folder_opens_and_foreign_files_in_studies_do_not(tmp_path):
    import shutil
    from pathlib import Path

    from fagl_bench.protocol.store import MARKER, ResultsError, ResultStore

    shipped = Path(__file__).resolve().parents[1] / "results"
    shipped_kinds = (".md", ".csv", ".json", ".parquet", ".safetensors")  # tables, rows, marker, networks
    studies = sorted(f for f in (shipped / "studies").rglob("*") if f.is_file() and f.suffix in shipped_kinds)
    tracked = [shipped / "README.md", *studies]
    assert any(f.suffix == ".md" for f in studies)  # the README's study tables ship in results/studies/
    assert any(f.suffix == ".parquet" for f in studies)  # and the noise study's rows
    for path in tracked:
        target = tmp_path / "ok" / path.relative_to(shipped)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(path, target)
    for lock in (".lock", ".lock.pid"):  # a run's writer lock, left by `share` or a run in a study
        (tmp_path / "ok" / "studies" / "quick" / lock).write_text("")
    ResultStore.open(tmp_path / "ok")
    assert (tmp_path / "ok" / MARKER).exists()
    odd = tmp_path / "odd" / "studies" / "quick" / "thesis.tex"
    odd.parent.mkdir(parents=True)
    odd.write_text("precious")
    with pytest.raises(ResultsError, match="not written by fagl-bench"):
        ResultStore.open(tmp_path / "odd")
    assert odd.read_text() == "precious" and not (tmp_path / "odd" / MARKER).exists()


def test_table_of_an_empty_store(tmp_path):
    assert_one_line_error(invoke("table", "--results", tmp_path / "none"), "holds no fagl-bench results")


def test_table_of_a_folder_that_holds_only_shipped_studies_names_them(tmp_path):
    # a fresh clone's results/: its README and studies/, no runs of its own yet
    (tmp_path / "README.md").write_text("# results/\n")
    for name in ("quick", "paper"):
        (tmp_path / "studies" / name).mkdir(parents=True)
        (tmp_path / "studies" / name / ".fagl-bench.json").write_text('{"suite": "fagl-bench", "format": 1}\n')
    (tmp_path / "studies" / "notes").mkdir()  # no marker: not a study
    result = invoke("table", "--results", tmp_path)
    assert_one_line_error(result, "holds no fagl-bench results yet")
    assert result.output.strip().endswith(f"--results {tmp_path / 'studies'}/NAME: paper, quick")


def test_methods_lists_every_built_in_method_with_its_inputs_and_whether_it_learns():
    result = invoke("methods")
    assert result.exit_code == 0, result.output
    rows = {cells[0]: cells[1:4] for line in result.output.splitlines()
            if len(cells := [c.strip() for c in line.strip("│").split("│")]) > 4 and cells[0]}  # fmt: skip
    assert rows["random"] == ["depth", "none", "no"] and rows["oracle"] == ["simulator state", "none", "no"]
    assert rows["fagl"] == ["RGB-D", "ADG-augmented (Eq. 9)", "yes"] and rows["aspn"][0] == rows["ain"][0] == "RGB"
    assert rows["fcgqcnn"][::2] == ["depth", "yes"] and rows["vgl"] == ["RGB-D", "binary (success)", "yes"]
