"""Adding a method is one module and one registry line: a throw-away learned method, registered
here, is trained, checkpointed, evaluated and listed by the harness like the built-in ones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.learning.agent import AffordanceAgent
from fagl_bench.methods import MethodSpec
from fagl_bench.protocol.checkpoints import checkpoint_dir
from fagl_bench.protocol.profiles import EPSILON_DECAY
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.protocol.store import ResultStore
from fagl_bench.protocol.train import load_trained
from fagl_bench.registry import REGISTRY, register

from .test_cli import assert_one_line_error


@dataclass(frozen=True)
class TallestConfig:
    net: str = "lite"
    epsilon_start: float = 0.5
    epsilon_decay: float = 0.9998
    epsilon_min: float = 0.1
    grasp_on_parts: bool = False  # an exploring method takes its grasp space from the harness
    step: float = 0.5  # how far each outcome moves its angle's value


class TallestMethod(AffordanceAgent):
    """Grasps the tallest cell at the angle whose grasps have succeeded most (a table, no network)."""

    name = "tallest"

    def __init__(self, context, config: TallestConfig | None = None):
        super().__init__(context, config or TallestConfig())
        self.value = np.zeros(self.n_angles)

    def affordance(self, obs):
        return obs.depth[None] + 1e-4 * self.value[:, None, None]

    def label(self, attempt) -> float:
        return float(attempt.g)

    def record(self, attempt, obs, obs_after) -> None:
        angle = attempt.grasp.pixel[2]
        self.value[angle] += self.config.step * (self.label(attempt) - self.value[angle])
        self.grasps_seen += 1

    def update(self) -> dict[str, float]:
        return {"loss": float(np.abs(self.value).mean())}

    def learner_state(self) -> dict:
        return {"value": torch.from_numpy(self.value.copy())}

    def restore_learner(self, state: dict) -> None:
        self.value = state["value"].numpy().copy()


SPEC = MethodSpec(
    "tallest", "tests.test_registry:TallestMethod", "the tallest cell, a value per angle", "depth", "binary (success)",
    config="tests.test_registry:TallestConfig", explores=True,
)  # fmt: skip


@pytest.fixture
def registered(monkeypatch):
    monkeypatch.setitem(REGISTRY, SPEC.name, SPEC)
    return SPEC


def test_a_method_registered_in_one_line_trains_evaluates_and_is_listed(registered, tmp_path):
    result = run_benchmark(EvalConfig.of("tallest", "single", attempts=3, profile="smoke"), tmp_path)
    rows = result.rows
    assert len(rows) == 3 and (rows["label"] == "tallest-lite-smoke-d1").all() and (rows["profile"] == "smoke").all()
    train_config = TrainConfig.of("tallest", "smoke")
    log = pd.read_parquet(checkpoint_dir(tmp_path, train_config) / "log.parquet")
    assert len(log) == train_config.budget and set(log["stage"]) == {"blocks", "seen"}
    trained = load_trained(tmp_path, train_config)
    assert trained.config.epsilon_decay == EPSILON_DECAY["smoke"]  # its entry says it explores on schedule
    assert TrainConfig.of("tallest", "quick").build().config.epsilon_decay == EPSILON_DECAY["quick"] != 0.9998
    assert trained.grasps_seen == train_config.budget and np.abs(trained.value).sum() > 0
    stored = ResultStore.open(tmp_path).read_rows(result.run_id)  # what `table` will read is what ran
    assert list(stored["g"]) == list(rows["g"]) and list(stored["adg"]) == list(rows["adg"])
    listed = CliRunner().invoke(app, ["methods"], env={"COLUMNS": "200"})
    assert "tallest" in listed.output and listed.exit_code == 0


def test_its_entry_decides_what_training_accepts(registered, tmp_path):
    result = CliRunner().invoke(app, ["train", "--method", "tallest", "--delta", "2", "--results", str(tmp_path)])
    assert_one_line_error(result, "'tallest' has no field 'delta'; its fields: epsilon_start, epsilon_min, step")
    assert SPEC.training_workers(4) == 1  # it learns from its own grasps
    with pytest.raises(ValueError, match="already registered"):
        register(SPEC)


def test_a_methods_declared_variants_are_its_configs_choices_the_published_value_first():
    from fagl_bench.knobs import choices
    from fagl_bench.registry import method_spec, variant_columns

    fagl = method_spec("fagl")
    assert [(v.field, v.column, v.choices) for v in fagl.variants] == [
        ("inputs", "inputs", ("rgbd", "rgb")),
        ("feedback", "feedback_kind", ("adg", "binary")),
        ("angles", "angles", ("channels", "turned")),
    ]
    for v in fagl.variants:  # the spec's declaration cannot drift from the config it describes
        assert choices(fagl.config_class, v.field) == v.choices
    assert variant_columns() == ("inputs", "feedback_kind", "angles")  # every row's schema, as since 0.4


def test_only_a_variant_value_other_than_the_published_one_leaves_a_row_out_of_tables_i_to_iii():
    import pandas as pd

    from fagl_bench.report.labels import published

    rows = pd.DataFrame({
        "method": ["fagl", "fagl", "fagl", "fagl", "vgl", "fagl"],
        "inputs": ["rgbd", "rgb", "rgbd", "rgbd", "", None],
        "feedback_kind": ["adg", "adg", "binary", "adg", "", None],
        "angles": ["channels", "channels", "channels", "turned", "", None],
    })  # fmt: skip
    assert published(rows).tolist() == [True, False, False, False, True, True]
