"""FAGL's components: --set inputs=rgbd|rgb, feedback=adg|binary and the angles control
(docs/design.md#fagl-components)."""

import json
import re

import pytest
import torch
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.errors import FaglError
from fagl_bench.learning.ranet import NETS, RANet
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.registry import method_spec
from fagl_bench.report.ablation import component_grid, field_effects, variants

from .helpers import make_attempt
from .test_cli import assert_one_line_error


def test_rgb_inputs_feed_ranet_no_depth():
    torch.manual_seed(0)
    color, depth = torch.rand(1, 3, 64, 64), torch.rand(1, 1, 64, 64) * 0.05
    rgb = RANet(NETS["lite"], use_depth=False).eval()
    with torch.no_grad():
        assert torch.equal(rgb(color, depth), rgb(color, depth * 3 + 0.01))
        assert rgb.depth_encoder is None
        rgbd = RANet(NETS["lite"]).eval()
        assert not torch.equal(rgbd(color, depth), rgbd(color, depth * 3 + 0.01))


def test_binary_feedback_labels_success_alone():
    grid = [(v["inputs"], v["feedback"]) for v in variants(component_grid(method_spec("fagl"), ["feedback", "inputs"]))]
    assert grid == [("rgbd", "adg"), ("rgbd", "binary"), ("rgb", "adg"), ("rgb", "binary")]  # FAGL's first
    adg = TrainConfig.of("fagl", "smoke").build()
    binary = TrainConfig.of("fagl", "smoke", overrides={"feedback": "binary"}).build()
    clean, sloppy = make_attempt(True, deg_union=0.0), make_attempt(True, deg_union=0.8)
    assert adg.label(clean) == 2.0 and adg.label(sloppy) == 0.5  # Eq. 9
    assert binary.label(clean) == binary.label(sloppy) == 1.0 and binary.label(make_attempt(False)) == 0.0


def test_components_are_fagls_alone_and_named_in_ids_and_labels():
    assert TrainConfig.of("fagl").run_id == "fagl__quick__lite__delta1__parts__seed0"  # unchanged as published
    both = TrainConfig.of("fagl", overrides={"feedback": "binary", "inputs": "rgb"})  # named in FAGL's order
    assert both.run_id == "fagl__quick__lite__delta1__parts__rgb__binary__seed0"
    assert EvalConfig.of("fagl", "single", overrides={"inputs": "rgb"}).label == "fagl-lite-quick-d1-rgb"
    assert EvalConfig.of("fagl", "single", overrides={"inputs": "rgbd"}).overrides == ()  # a default names nothing
    with pytest.raises(FaglError, match="'aspn' has no field 'feedback'"):
        TrainConfig.of("aspn", overrides={"feedback": "binary"})
    with pytest.raises(FaglError, match=re.escape("inputs=depth: expected rgbd|rgb")):
        TrainConfig.of("fagl", overrides={"inputs": "depth"})
    with pytest.raises(FaglError, match="unknown --component"):
        component_grid(method_spec("fagl"), ["depth"])


@pytest.mark.slow
def test_the_two_by_two_grid_trains_four_distinct_configurations(tmp_path):
    args = ["ablate", "--component", "inputs", "--component", "feedback", "--profile", "smoke"]
    result = CliRunner().invoke(app, [*args, "--scenario", "single", "--attempts", "2", "--results", str(tmp_path)])
    assert result.exit_code == 0, result.output
    trained = sorted(p.name for p in (tmp_path / "checkpoints").iterdir() if p.is_dir())
    assert len(trained) == 4 and len(set(trained)) == 4
    recorded = set()
    for run in (tmp_path / "runs").iterdir():
        config = json.loads((run / "manifest.json").read_text())["method"]["config"]
        recorded.add((config["inputs"], config["feedback"]))
    assert recorded == {("rgbd", "adg"), ("rgb", "adg"), ("rgbd", "binary"), ("rgb", "binary")}
    assert trained == [  # the run ids FAGL's component grid has always had
        "fagl__smoke__lite__delta1__parts__binary__seed0",
        "fagl__smoke__lite__delta1__parts__rgb__binary__seed0",
        "fagl__smoke__lite__delta1__parts__rgb__seed0",
        "fagl__smoke__lite__delta1__parts__seed0",
    ]
    assert "inputs: rgbd - rgb" in result.output and "feedback: adg - binary" in result.output


def test_ablate_wants_deltas_or_components():
    assert_one_line_error(CliRunner().invoke(app, ["ablate"]), "needs --delta")
    assert_one_line_error(CliRunner().invoke(app, ["ablate", "--grid", "dqn.lr=0.001"]), "two values or more")
    twice = ["ablate", "--delta", "0.5", "--grid", "delta=1,2"]
    assert_one_line_error(CliRunner().invoke(app, twice), "'delta' is in the grid twice")


def _fagl_rows(delta: float, successes: list[int], deg_norm: str = "local-tol"):
    """Ten attempts per seed on single scenes, `successes[k]` of them successful at seed k."""
    import pandas as pd

    rows = []
    for seed, wins in enumerate(successes):
        for i in range(10):
            g = i < wins
            rows.append(
                {
                    "method": "fagl",
                    "label": "fagl-lite-quick-d1",
                    "scenario": "single",
                    "seed": seed,
                    "delta": delta,
                    "deg_norm": deg_norm,
                    "inputs": "rgbd",
                    "feedback_kind": "adg",
                    "g": g,
                    "adg": 0.8 if g else 0.0,
                }
            )
    return pd.DataFrame(rows)


def test_tolerance_effects_are_each_delta_minus_delta_one():
    import pandas as pd

    from fagl_bench.report.ablation import effects_markdown, tolerance_effects

    rows = pd.concat(
        [
            _fagl_rows(1.0, [9, 8, 9]),
            _fagl_rows(2.0, [2, 3, 2]),  # far worse: a finding at 3 seeds
            _fagl_rows(0.5, [9, 9, 8]),  # the same: within noise
            _fagl_rows(0.5, [0, 0, 0], deg_norm="union"),  # another normalization never pools in
        ],
        ignore_index=True,
    )
    table = tolerance_effects(rows).set_index("delta")
    assert list(table.index) == ["delta 0.5 - delta 1", "delta 2 - delta 1"]
    assert table.loc["delta 2 - delta 1", "GSR"] == pytest.approx(7 / 30 - 26 / 30)
    assert table.loc["delta 2 - delta 1", "GSR verdict"] == "worse"
    assert table.loc["delta 0.5 - delta 1", "GSR"] == pytest.approx(0.0)  # 26 / 30 both
    assert table.loc["delta 0.5 - delta 1", "GSR verdict"] == "within noise"
    assert table["seeds"].eq("3/3").all()
    assert "| delta 2 - delta 1 | single | 3/3 |" in effects_markdown(tolerance_effects(rows), "delta")


def test_a_variant_trained_at_fewer_seeds_is_compared_at_the_seeds_both_hold():
    # the rebuild trains delta 2 at seed 0 alone: its effect is seed 0 against seed 0 (2/10 - 9/10),
    # not seed 0 against the baseline's three seeds pooled (2/10 - 26/30)
    import pandas as pd

    from fagl_bench.report.ablation import tolerance_effects

    rows = pd.concat([_fagl_rows(1.0, [9, 8, 9]), _fagl_rows(2.0, [2])], ignore_index=True)
    effect = tolerance_effects(rows).set_index("delta").loc["delta 2 - delta 1"]
    assert effect["seeds"] == "1/1"
    assert effect["GSR"] == pytest.approx(0.2 - 0.9)


def test_the_angle_control_is_a_component_and_rows_stored_before_it_count_as_channels():
    import pandas as pd

    from fagl_bench.report.labels import paper_label, published

    fagl = method_spec("fagl")
    grid = component_grid(fagl, ["inputs", "feedback", "angles"])
    assert grid == {"inputs": ["rgbd", "rgb"], "feedback": ["adg", "binary"], "angles": ["channels", "turned"]}
    old = _fagl_rows(1.0, [9, 8, 9])  # no `angles` column: written before the control existed
    turned = _fagl_rows(1.0, [3, 2, 3]).assign(angles="turned", label="fagl-lite-quick-d1-turned")
    rows = pd.concat([old, turned], ignore_index=True)
    table = field_effects(rows, EvalConfig.of("fagl", "single"), grid, "component").set_index("component")
    assert table.loc["angles: channels - turned", "GSR"] == pytest.approx(26 / 30 - 8 / 30)
    assert table.loc["angles: channels - turned", "GSR verdict"] == "better"
    assert "inputs: rgbd - rgb" not in table.index  # no rgb rows: nothing to compare
    assert published(rows).sum() == len(old)  # Tables I-III read FAGL as published only
    assert paper_label("fagl-lite-quick-d1-turned") is None
    with pytest.raises(FaglError, match=re.escape("angles=sideways: expected channels|turned")):
        TrainConfig.of("fagl", overrides={"angles": "sideways"})
    with pytest.raises(FaglError, match="'vgl' has no field 'angles'"):
        EvalConfig.of("vgl", "single", overrides={"angles": "turned"})
