"""`fagl-bench share`: a results folder's complete runs, and nothing else, copied into another one;
nothing the other folder already holds complete is replaced."""

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app

from .test_cli import assert_one_line_error

runner = CliRunner()
ORACLE, RANDOM = "oracle__single__seen__seed0__local-tol", "random__single__seen__seed0__local-tol"


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """Two complete runs, one run cut off after its first attempts, and a checkpoint file."""
    results = tmp_path_factory.mktemp("source")
    for method, scenario in (("random", "single"), ("oracle", "single"), ("random", "scattered")):
        result = invoke("run", "--method", method, "--scenario", scenario, "--attempts", 3, "--results", results)
        assert result.exit_code == 0, result.output
    cut = results / "runs" / "random__scattered__seen__seed0__local-tol" / "manifest.json"
    cut.write_text(json.dumps({**json.loads(cut.read_text()), "complete": False, "attempts_done": 1}))
    (results / "checkpoints" / "fagl__quick").mkdir(parents=True)
    (results / "checkpoints" / "fagl__quick" / "latest.pt").write_bytes(b"weights")
    return results


def files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_complete_runs_are_copied_and_nothing_else(source, tmp_path):
    into = tmp_path / "shipped"
    result = invoke("share", "--results", source, "--into", into)
    assert result.exit_code == 0, result.output
    assert "2 runs copied" in result.output and "1 incomplete runs left out: random__scattered" in result.output
    copied = {name: data for name, data in files(into).items() if not name.split("/")[-1].startswith(".lock")}
    wanted = [f"runs/{run}/{f}" for run in (ORACLE, RANDOM) for f in ("attempts.parquet", "manifest.json")]
    assert sorted(copied) == sorted([".fagl-bench.json", *wanted])  # no checkpoint, no cut-off run
    assert all(copied[name] == (source / name).read_bytes() for name in wanted)  # byte for byte
    table = invoke("table", "--results", into, "--format", "csv")
    frame = pd.read_csv(__import__("io").StringIO(table.output)).set_index("method")
    oracle = pd.read_parquet(source / "runs" / ORACLE / "attempts.parquet")
    assert sorted(frame.index) == ["oracle", "random"]
    assert frame.loc["oracle", "GSR"] == pytest.approx(oracle["g"].mean())


def test_sharing_again_copies_nothing_and_a_differing_run_is_kept(source, tmp_path):
    into = tmp_path / "shipped"
    assert invoke("share", "--results", source, "--into", into).exit_code == 0
    again = invoke("share", "--results", source, "--into", into)
    assert again.exit_code == 0 and "0 runs copied" in again.output and "2 there already" in again.output
    theirs = into / "runs" / ORACLE / "attempts.parquet"
    pd.read_parquet(theirs).iloc[:1].to_parquet(theirs, index=False)  # another machine's rows
    kept = theirs.read_bytes()
    (into / "runs" / RANDOM / "attempts.parquet").unlink()
    manifest = into / "runs" / RANDOM / "manifest.json"
    manifest.write_text(json.dumps({**json.loads(manifest.read_text()), "complete": False}))  # cut off there
    result = invoke("share", "--results", source, "--into", into)
    lines = result.output.strip().splitlines()
    assert result.exit_code == 1 and lines[0].startswith("1 runs copied") and "Traceback" not in result.output
    assert lines[-1] == f"error: 1 runs in {into} hold other rows than {source} and were kept as they were: {ORACLE}"
    assert theirs.read_bytes() == kept
    # the run that was cut off there was completed from here
    completed = f"runs/{RANDOM}/attempts.parquet"
    assert (into / completed).read_bytes() == (source / completed).read_bytes()
    assert json.loads(manifest.read_text())["complete"] is True


def test_a_run_played_again_is_there_already_but_one_changed_row_is_not(source, tmp_path):
    # an evaluation played again gives its rows to the bit and other wall-clock timings
    into = tmp_path / "shipped"
    assert invoke("share", "--results", source, "--into", into).exit_code == 0
    theirs = into / "runs" / ORACLE / "attempts.parquet"
    rows = pd.read_parquet(theirs)
    rows.assign(total_s=rows["total_s"] + 1.5, physics_s=rows["physics_s"] * 2).to_parquet(theirs, index=False)
    again = invoke("share", "--results", source, "--into", into)
    assert again.exit_code == 0 and "2 there already" in again.output, again.output
    changed = rows.copy()
    changed.loc[len(changed) - 1, "deg_union"] += 1e-9  # one DEG of one attempt
    changed.to_parquet(theirs, index=False)
    result = invoke("share", "--results", source, "--into", into)
    assert result.exit_code == 1 and f"were kept as they were: {ORACLE}" in result.output


def test_bad_share_input_changes_nothing(source, tmp_path):
    before = files(source)
    assert_one_line_error(invoke("share", "--results", source, "--into", source), "is the results folder itself")
    (tmp_path / "thesis.tex").write_text("precious")
    assert_one_line_error(invoke("share", "--results", source, "--into", tmp_path), "not written by fagl-bench")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis.tex"]
    missing = tmp_path / "none"
    refused = invoke("share", "--results", missing, "--into", tmp_path / "x")
    assert_one_line_error(refused, "holds no fagl-bench results")
    assert not (tmp_path / "x").exists() and not missing.exists()
    assert files(source) == before
