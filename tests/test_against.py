"""`table --against`: a user's rows beside a committed study's, only when measured the same way."""

from __future__ import annotations

import io
import json
import shutil

import pandas as pd
import pytest
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.protocol import networks

from .test_cli import assert_one_line_error

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """A user's folder (random, on single scenes) and a 'study' (oracle and random, the same cell)."""
    root = tmp_path_factory.mktemp("against")
    for method, folder in (("random", "mine"), ("oracle", "studies/mini"), ("random", "studies/mini")):
        args = ["run", "--method", method, "--scenario", "single", "--attempts", 4, "--results", root / folder]
        result = invoke(*args, "--seed", 1 if folder == "mine" else 0)  # the user's random is another seed
        assert result.exit_code == 0, result.output
    return root


@pytest.fixture
def studies(folders, monkeypatch, tmp_path):
    copy = tmp_path / "studies"
    shutil.copytree(folders / "studies", copy)
    monkeypatch.setattr(networks, "STUDIES", copy)
    return copy


def both_rows(mine, studies) -> pd.DataFrame:
    files = [*mine.glob("runs/*/*.parquet"), *studies.glob("mini/runs/*/*.parquet")]
    return pd.concat(pd.read_parquet(p) for p in files)


def csv_table(*args) -> pd.DataFrame:
    result = invoke("table", "--format", "csv", *args)
    assert result.exit_code == 0, result.output
    return pd.read_csv(io.StringIO(result.output)).set_index("method")


def test_the_table_against_a_study_pools_both_folders_rows(folders, studies):
    mine = folders / "mine"
    table = csv_table("--results", mine, "--against", "mini")
    rows = both_rows(mine, studies)
    oracle, random = rows[rows["method"] == "oracle"], rows[rows["method"] == "random"]
    assert sorted(table.index) == ["oracle", "random"]
    assert table.loc["oracle", "GSR"] == pytest.approx(oracle["g"].mean())
    assert len(random) == 8  # the user's seed 1 and the study's seed 0: one row of the table, two seeds
    assert table.loc["random", "GSR"] == pytest.approx(random["g"].mean())
    by_path = csv_table("--results", mine, "--against", studies / "mini")
    pd.testing.assert_frame_equal(by_path, table)


def test_versus_against_a_study(folders, studies):
    mine = folders / "mine"
    result = invoke("table", "--results", mine, "--against", "mini", "--versus", "random", "--format", "csv")
    assert result.exit_code == 0, result.output
    versus = pd.read_csv(io.StringIO(result.output))
    rows = both_rows(mine, studies)
    gsr = rows.groupby("method")["g"].mean()
    assert list(versus["peer"]) == ["oracle"] and list(versus["seeds"]) == ["2/1"]  # the user's seed and the study's
    assert versus["GSR"].iloc[0] == pytest.approx(gsr["random"] - gsr["oracle"])


def test_rows_measured_another_way_are_refused_in_one_line(folders, studies, tmp_path):
    mine = tmp_path / "mine"
    shutil.copytree(folders / "mine", mine)
    manifest = next(mine.glob("runs/*/manifest.json"))
    data = json.loads(manifest.read_text())
    manifest.write_text(json.dumps({**data, "version": "0.4.0"}))
    assert_one_line_error(invoke("table", "--results", mine, "--against", "mini"), "measured with another version")


def test_an_unknown_study_is_one_line(folders, studies):
    result = invoke("table", "--results", folders / "mine", "--against", "nope")
    assert_one_line_error(result, "neither a committed study (mini)")
