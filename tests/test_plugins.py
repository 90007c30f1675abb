"""A method from another package: found through the entry-point group `fagl_bench.methods` or
named `module:attr`, then listed, run, tabled and compared like a built-in (docs/design.md#plugins-and-knobs)."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest
from typer.testing import CliRunner

from fagl_bench import registry
from fagl_bench.cli import app
from fagl_bench.methods import MethodSpec

from .test_cli import assert_one_line_error


class Highest:
    """The smallest method there is: `act` alone, on the highest cell, at angle 0 (no context kept)."""

    def act(self, obs, explore=False):
        from fagl_bench.methods import MethodContext

        row, col = np.unravel_index(int(np.argmax(obs.depth)), obs.depth.shape)
        return MethodContext().grasp_at(obs, int(row), int(col), 0)


HIGHEST = MethodSpec("highest", "tests.test_plugins:Highest", "the highest cell, angle 0", "depth", "none")
NOT_A_SPEC = "a string"


def _distribution(root, name: str, entry_points: str, module: str = "", files: dict | None = None) -> None:
    """A distribution installed into `root` as pip would leave it: its modules and a dist-info
    whose entry_points.txt names `entry_points` in the group fagl_bench.methods."""
    info = root / f"{name}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[fagl_bench.methods]\n{entry_points}\n")
    for path, text in (files or {}).items():
        (root / path).write_text(textwrap.dedent(text))


PLUGIN = """
    import numpy as np
    from fagl_bench.methods import MethodSpec


    class Lowest:
        def __init__(self, context):
            self.context = context

        def act(self, obs, explore=False):
            part = obs.part_cells()
            depth = np.where(part, obs.depth, np.inf) if part.any() else obs.depth
            row, col = np.unravel_index(int(np.argmin(depth)), depth.shape)
            return self.context.grasp_at(obs, int(row), int(col), 4)


    SPEC = MethodSpec("lowest", "lowpkg:Lowest", "the lowest part cell", "depth", "none")
    CLASH = MethodSpec("oracle", "lowpkg:Lowest", "a second oracle", "depth", "none")
"""


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """A site folder on sys.path holding one good plugin, one that fails to import and one whose
    name is a built-in's; the registry reads them afresh (and forgets them afterwards)."""
    site = tmp_path / "site"
    site.mkdir()
    _distribution(site, "lowpkg", "lowest = lowpkg:SPEC", files={"lowpkg.py": PLUGIN})
    _distribution(site, "brokenpkg", "broken = brokenpkg_missing:SPEC")
    _distribution(site, "clashpkg", "clash = lowpkg:CLASH")
    monkeypatch.syspath_prepend(str(site))
    with pytest.warns(registry.PluginWarning) as caught:
        registry.read_plugins_again()
    yield [str(w.message) for w in caught]
    monkeypatch.undo()
    registry.read_plugins_again()


def test_entry_point_plugins_are_registered_with_their_distribution_and_failures_are_one_warning_each(plugins):
    assert registry.method_spec("lowest").origin == "lowpkg"
    assert len(plugins) == 2
    broken = next(m for m in plugins if "'broken'" in m)
    assert "from brokenpkg" in broken and "failed to import" in broken and "\n" not in broken
    clash = next(m for m in plugins if "'clash'" in m)
    assert "refused" in clash and "'oracle' is a built-in" in clash
    assert registry.method_spec("oracle").target == "baselines.references:OracleMethod"  # the built-in stays
    registry.forget_plugins()  # as a fresh process: the command line reads them itself
    listed = CliRunner().invoke(app, ["methods"], env={"COLUMNS": "200"})
    assert listed.exit_code == 0 and "lowest" in listed.output and "lowpkg" in listed.output
    assert "fagl" in listed.output  # the built-ins still work
    warned = [line for line in listed.output.splitlines() if line.startswith("warning:")]
    assert len(warned) == 2 and "'broken'" in warned[0] + warned[1] and "'clash'" in warned[0] + warned[1]


def test_a_plugin_from_an_entry_point_runs_tables_and_compares(plugins, tmp_path):
    results = tmp_path / "results"
    for method in ("lowest", "random"):
        args = ["run", "--method", method, "--scenario", "single", "--attempts", "4", "--results", str(results)]
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 0, result.output
    manifest = json.loads((results / "runs" / "lowest__single__seen__seed0__local-tol" / "manifest.json").read_text())
    assert manifest["method"] == {"name": "lowest", "target": "lowpkg:Lowest", "origin": "lowpkg"}
    table = CliRunner().invoke(app, ["table", "--results", str(results), "--format", "csv"])
    assert table.exit_code == 0 and "lowest,single" in table.output and "random,single" in table.output
    versus = CliRunner().invoke(app, ["table", "--results", str(results), "--versus", "lowest", "--format", "csv"])
    assert versus.exit_code == 0, versus.output
    import io

    import pandas as pd

    verdicts = pd.read_csv(io.StringIO(versus.output)).filter(like="verdict")
    assert len(verdicts) == 1 and set(verdicts.columns) >= {"GSR verdict", "AADG verdict"}  # random, single
    # one seed: never a finding, at most a direction with its seed count
    assert set(verdicts.stack()) <= {"within noise", "better? (1 seed)", "worse? (1 seed)"}


def test_a_method_named_module_attr_is_registered_under_its_own_name_and_run(tmp_path):
    results = tmp_path / "results"
    args = ["run", "--method", "tests.test_plugins:HIGHEST", "--scenario", "single", "--attempts", "3"]
    try:
        result = CliRunner().invoke(app, [*args, "--results", str(results)])
        assert result.exit_code == 0, result.output
        runs = [p.name for p in (results / "runs").iterdir()]
        assert runs == ["highest__single__seen__seed0__local-tol"]
        assert registry.method_spec("highest").origin == "tests.test_plugins:HIGHEST"
        table = CliRunner().invoke(app, ["table", "--results", str(results), "--format", "csv"])
        assert "highest,single" in table.output
        listed = CliRunner().invoke(app, ["methods"], env={"COLUMNS": "200"})
        assert "highest" in listed.output and "tests.test_plugins:HIGHEST" in listed.output
        run = ["run", "--method", "random", "--scenario", "single", "--attempts", "3", "--results", str(results)]
        assert CliRunner().invoke(app, run).exit_code == 0
        versus = CliRunner().invoke(app, ["table", "--results", str(results), "--versus", "highest", "--format", "csv"])
        assert versus.exit_code == 0 and "highest,random,single" in versus.output
    finally:
        registry.REGISTRY.pop("highest", None)


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("tests.no_such_module:SPEC", "no module 'tests.no_such_module'"),
        ("tests.test_plugins:MISSING", "has no 'MISSING'"),
        ("tests.test_plugins:NOT_A_SPEC", "is a str, not a fagl_bench.methods.MethodSpec"),
    ],
)
def test_a_bad_module_attr_is_one_line(tmp_path, target, message):
    result = CliRunner().invoke(app, ["run", "--method", target, "--results", str(tmp_path)])
    assert_one_line_error(result, message)
    assert not (tmp_path / "runs").exists()


def test_a_module_attr_with_a_built_in_name_is_refused(tmp_path, monkeypatch):
    import tests.test_plugins as here

    fake = MethodSpec("fagl", "tests.test_plugins:Highest", "x", "depth", "none")
    monkeypatch.setattr(here, "FAKE", fake, raising=False)
    result = CliRunner().invoke(app, ["run", "--method", "tests.test_plugins:FAKE", "--results", str(tmp_path)])
    assert_one_line_error(result, "its name 'fagl' is a built-in method's")
    assert registry.method_spec("fagl").target == "fagl_bench.fagl:FaglMethod"


def test_a_study_takes_a_module_attr_method_first_time(tmp_path):
    try:
        specs = registry.resolve_methods(["vgl", "tests.test_plugins:HIGHEST"])
        assert [s.name for s in specs] == ["vgl", "highest"]
    finally:
        registry.REGISTRY.pop("highest", None)
    assert [s.name for s in registry.resolve_methods([])] == [
        "random",
        "fagl",
        "vgl",
        "ain",
        "aspn",
        "fcgqcnn",
        "oracle",
    ]  # the study's default: the built-ins, whatever plugins are installed


def test_a_spec_whose_target_is_not_module_attr_is_refused():
    bad = MethodSpec("bad_target", "tests.test_plugins.Highest", "x", "depth", "none")
    assert "not of the form module:attr" in registry._refusal(bad, "here")
    assert "not ASCII letters" in registry._refusal(MethodSpec("my-method", "a:B", "x", "d", "n"), "here")
