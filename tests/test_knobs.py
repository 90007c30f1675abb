"""Every config field from the command line: `--set FIELD=VALUE`, parsed by the field's type and
checked against the method's config dataclass (docs/design.md#plugins-and-knobs)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Literal

import pytest
from typer.testing import CliRunner

from fagl_bench import knobs
from fagl_bench.cli import app
from fagl_bench.errors import FaglError
from fagl_bench.protocol.profiles import PROTOCOL_FIELDS
from fagl_bench.protocol.runs import EvalConfig, TrainConfig

from .test_cli import assert_one_line_error
from .test_registry import registered  # noqa: F401 - the throw-away learner 'tallest' as a fixture


@dataclass(frozen=True)
class Inner:
    lr: float = 1e-3
    steps: int = 3


@dataclass(frozen=True)
class Outer:
    name: str = "a"
    flag: bool = False
    mode: Literal["x", "y"] = "x"
    limit: int | None = None
    sizes: tuple[int, ...] = (1, 2)
    inner: Inner = field(default_factory=Inner)


def resolve(**given):
    return knobs.resolve("outer", Outer, {k.replace("__", "."): v for k, v in given.items()}, {})


def test_texts_are_parsed_by_the_fields_annotation_and_kept_canonical():
    assert resolve(inner__lr="3e-4", flag="true", mode="y", limit="7", sizes="4,5") == (
        ("flag", True),
        ("inner.lr", 0.0003),
        ("limit", 7),
        ("mode", "y"),
        ("sizes", (4, 5)),
    )  # sorted by field, typed
    assert resolve(inner__lr="0.001", mode="x", sizes="1,2") == ()  # at their defaults: nothing set
    assert resolve(inner__steps=5, limit=None) == (("inner.steps", 5),)  # typed values are checked, not parsed
    assert resolve(inner__lr=1) == (("inner.lr", 1.0),)  # an int where a float is asked for


@pytest.mark.parametrize(
    ("given", "message"),
    [
        ({"inner__steps": "2.5"}, "inner.steps=2.5: expected int"),
        ({"flag": "maybe"}, "flag=maybe: expected bool"),
        ({"mode": "z"}, "mode=z: expected x|y"),
        ({"inner__lr": "fast"}, "inner.lr=fast: expected float"),
        ({"inner__lr": "nan"}, "expected finite float"),
        ({"inner__steps": True}, "expected int"),  # a bool is not a count
        ({"colour": "red"}, "'outer' has no field 'colour'; its fields: name, flag, mode, limit, sizes, inner.lr"),
    ],
)
def test_a_bad_field_or_value_is_refused(given, message):
    with pytest.raises(FaglError, match=message.replace("(", r"\(").replace("|", r"\|")):
        resolve(**given)


def test_run_ids_spell_out_short_overrides_and_hash_long_ones():
    assert knobs.suffix((("lr", 0.0003), ("tau", 5)), [], "__") == "__lr=0.0003__tau=5"
    assert knobs.suffix((("feedback", "binary"), ("inputs", "rgb")), ["inputs", "feedback"], "-") == "-rgb-binary"
    long = tuple((f"field_number_{i}", i) for i in range(5))
    named = knobs.suffix(long, [], "__")
    assert named.startswith("__set-") and len(named) == len("__set-") + 8
    assert named != knobs.suffix(long[:4] + (("field_number_4", 5),), [], "__")  # another value, another id
    assert knobs.suffix((("name", "a/b"),), [], "__").startswith("__set-")  # no path separator in a folder name


def test_the_fields_the_harness_sets_are_refused_with_the_option_that_sets_them():
    for path, option in PROTOCOL_FIELDS.items():
        with pytest.raises(FaglError, match=f"'{path}' is set by {option.split(' ')[0]}"):
            TrainConfig.of("vgl", overrides={path: "1"})
    # FC-GQ-CNN does not explore on the profile's schedule: its epsilon_decay is its own
    assert TrainConfig.of("fcgqcnn", overrides={"epsilon_decay": "0.99"}).method_config.epsilon_decay == 0.99
    with pytest.raises(FaglError, match="'net' is set by --net"):
        TrainConfig.of("fcgqcnn", overrides={"net": "paper"})
    with pytest.raises(FaglError, match="'oracle' does not learn"):
        EvalConfig.of("oracle", "single", overrides={"lr": "1"})


def test_a_nested_field_reaches_the_method_config():
    config = TrainConfig.of("fagl", "smoke", overrides={"dqn.lr": "3e-4", "delta": "0.5"})
    assert config.method_config.dqn.lr == 3e-4 and config.method_config.delta == 0.5
    assert config.method_config.dqn.batch == 16  # the rest stays
    assert config.run_id == "fagl__smoke__lite__delta0.5__parts__dqn.lr=0.0003__seed0"
    with pytest.raises(FaglError, match="delta must be a positive number"):  # the config's own check
        TrainConfig.of("fagl", overrides={"delta": "-1"})


def test_set_on_the_command_line_names_bad_input_in_one_line(registered, tmp_path):  # noqa: F811
    results = ["--results", str(tmp_path)]
    unknown = CliRunner().invoke(app, ["run", "--method", "tallest", "--set", "colour=red", *results])
    assert_one_line_error(unknown, "'tallest' has no field 'colour'; its fields: epsilon_start,")
    bad = CliRunner().invoke(app, ["train", "--method", "tallest", "--set", "step=half", *results])
    assert_one_line_error(bad, "--set step=half: expected float")
    malformed = CliRunner().invoke(app, ["run", "--method", "tallest", "--set", "step", *results])
    assert_one_line_error(malformed, "--set takes FIELD=VALUE, got 'step'")
    twice = CliRunner().invoke(app, ["run", "--method", "fagl", "--delta", "2", "--set", "delta=3", *results])
    assert_one_line_error(twice, "--delta and --set delta=... both given")
    assert not (tmp_path / "runs").exists() and not (tmp_path / "checkpoints").exists()


def test_two_values_of_one_field_on_a_non_fagl_method_are_two_runs(registered, tmp_path):  # noqa: F811
    ids = []
    for step in ("0.25", "0.75"):
        args = ["run", "--method", "tallest", "--profile", "smoke", "--attempts", "2", "--set", f"step={step}"]
        result = CliRunner().invoke(app, [*args, "--results", str(tmp_path)])
        assert result.exit_code == 0, result.output
        ids.append(f"tallest-lite-smoke-d1-step={step}__single__seen__seed0__local-tol")
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ids
    for run_id, step in zip(ids, (0.25, 0.75)):
        manifest = json.loads((tmp_path / "runs" / run_id / "manifest.json").read_text())
        assert manifest["config"]["overrides"] == [["step", step]]
        assert manifest["method"]["config"]["step"] == step and manifest["method"]["overrides"] == {"step": step}
    checkpoints = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    assert checkpoints == [f"tallest__smoke__lite__delta1__parts__step={s}__seed0" for s in ("0.25", "0.75")]
    table = CliRunner().invoke(app, ["table", "--results", str(tmp_path), "--format", "csv"])
    assert "tallest-lite-smoke-d1-step=0.25,single" in table.output
    assert "tallest-lite-smoke-d1-step=0.75,single" in table.output


def test_methods_config_prints_every_field_with_its_type_and_default():
    result = CliRunner().invoke(app, ["methods", "--config", "vgl"], env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    for text in ("huber_delta", "momentum", "float", "--net", "--explore"):
        assert text in result.output
    fagl = CliRunner().invoke(app, ["methods", "--config", "fagl"], env={"COLUMNS": "200"})
    assert "dqn.lr" in fagl.output and "rgbd|rgb" in fagl.output
    assert "does not learn" in CliRunner().invoke(app, ["methods", "--config", "random"]).output


@pytest.mark.slow
def test_a_two_by_two_grid_on_a_non_fagl_method(registered, tmp_path):  # noqa: F811
    args = ["ablate", "--method", "tallest", "--grid", "step=0.25,0.75", "--grid", "epsilon_min=0.1,0.3"]
    result = CliRunner().invoke(
        app, [*args, "--profile", "smoke", "--scenario", "single", "--attempts", "2", "--results", str(tmp_path)],
        env={"COLUMNS": "200"},
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    trained = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    prefix = "tallest__smoke__lite__delta1__parts__"
    assert trained == [  # epsilon_min 0.1 is its default and names nothing; step's default is 0.5
        f"{prefix}epsilon_min=0.3__step=0.25__seed0",
        f"{prefix}epsilon_min=0.3__step=0.75__seed0",
        f"{prefix}step=0.25__seed0",
        f"{prefix}step=0.75__seed0",
    ]
    assert "step: 0.25 - 0.75" in result.output and "epsilon_min: 0.1 - 0.3" in result.output
    assert "baseline minus the variant with one field changed" in result.output


@pytest.mark.parametrize(
    "switched", [{}, {"delta": 0.5}, {"inputs": "rgb"}, {"feedback": "binary", "inputs": "rgb"}, {"angles": "turned"}]
)
def test_fagls_variants_get_the_config_they_were_built_with_before_fields(switched):
    from fagl_bench.fagl import FaglConfig

    as_before = FaglConfig(net="lite", epsilon_decay=0.997, grasp_on_parts=True, **switched)  # 0.5.0's make_config
    assert TrainConfig.of("fagl", "quick", overrides=switched).method_config == as_before


def test_fagls_named_choices_and_counts_are_checked_at_the_door():
    for given, message in (
        ({"dqn.loss": "huber"}, "dqn.loss=huber: expected mse|bce"),
        ({"adg_steps": "stairs"}, "adg_steps=stairs: expected equation|figure"),
        ({"deg_norm": "area"}, "deg_norm=area: expected union|hw|local|union-tol|hw-tol|local-tol"),
        ({"dqn.tau": "0"}, "dqn.tau must be at least 1, got 0"),
    ):
        with pytest.raises(FaglError, match=message.replace("|", r"\|")):
            TrainConfig.of("fagl", overrides=given)
    with pytest.raises(FaglError, match="finite float"):
        TrainConfig.of("fagl", overrides={"delta": float("inf")})


def test_floats_that_g_would_round_keep_every_digit_in_the_run_id():
    a = TrainConfig.of("vgl", overrides={"lr": 0.00031234567}).run_id
    b = TrainConfig.of("vgl", overrides={"lr": 0.00031234568}).run_id
    assert a != b and "lr=0.00031234567__" in a
    assert "lr=0.0003__" in TrainConfig.of("vgl", overrides={"lr": 3e-4}).run_id
