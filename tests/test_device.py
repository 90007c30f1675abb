"""Where the networks run: --device auto|cpu|cuda, and a study whose trainings are Ray tasks."""

from __future__ import annotations

import json
import platform

import pytest
import torch
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.errors import FaglError
from fagl_bench.learning.checkpoint import load_checkpoint
from fagl_bench.learning.device import host_cpu, precision, resolve_device
from fagl_bench.protocol.checkpoints import final_checkpoint
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import load_trained, train

from .test_cli import assert_one_line_error

NO_GPU = not torch.cuda.is_available()


@pytest.mark.skipif(not NO_GPU, reason="this machine has a GPU")
def test_auto_picks_the_cpu_and_cuda_without_a_gpu_is_one_line(tmp_path):
    assert resolve_device("auto") == "cpu" and resolve_device("cpu") == "cpu"
    with pytest.raises(FaglError, match="--device cuda: torch .* sees no GPU"):
        resolve_device("cuda")
    invoke = CliRunner().invoke
    for args in (
        ["train", "--method", "aspn", "--profile", "smoke", "--grasps", "1", "--results", str(tmp_path)],
        ["run", "--method", "aspn", "--profile", "smoke", "--results", str(tmp_path)],
        ["latency", "--method", "fagl", "--calls", "50"],
        ["reproduce", "--profile", "smoke", "--dry-run", "--results", str(tmp_path)],
    ):
        assert_one_line_error(invoke(app, [*args, "--device", "cuda"]), "--device cuda")
    assert_one_line_error(invoke(app, ["latency", "--device", "tpu"]), "unknown --device 'tpu'")
    assert not (tmp_path / "checkpoints").exists()  # refused before any training


def test_a_checkpoint_records_its_device_and_loads_on_the_cpu(tmp_path):
    config = TrainConfig.of("aspn", "smoke", stage="blocks", grasps=2)
    train(config, tmp_path, device="auto")
    meta = load_checkpoint(final_checkpoint(tmp_path, config))["meta"]
    assert meta["device"] == resolve_device("auto")
    assert meta["precision"] == precision(meta["device"])
    assert meta["cpu"] == host_cpu() != ""
    method = load_trained(tmp_path, config, device="cpu")
    assert method.device == "cpu" and next(method.dqn.online.parameters()).device.type == "cpu"


@pytest.mark.slow
def test_reproduce_on_ray_gives_the_tables_of_local_workers(tmp_path):
    pytest.importorskip("ray")
    args = ["reproduce", "--profile", "smoke", "--seeds", "1", "--attempts", "2", "--workers", "2"]
    args += ["--method", "aspn", "--method", "fcgqcnn"]
    local = CliRunner().invoke(app, [*args, "--results", str(tmp_path / "local")])
    assert local.exit_code == 0, local.output
    try:
        on_ray = CliRunner().invoke(app, [*args, "--ray", "local", "--results", str(tmp_path / "ray")])
    finally:
        import ray

        ray.shutdown()
    assert on_ray.exit_code == 0, on_ray.output
    for name in ("table_I.csv", "table_II.csv"):
        ours = (tmp_path / "ray" / "studies" / "smoke" / name).read_text()
        assert ours == (tmp_path / "local" / "studies" / "smoke" / name).read_text(), name
        assert "aspn-lite-smoke-d1" in ours and "fcgqcnn-lite-smoke-d1" in ours


@pytest.mark.parametrize(
    ("choice", "native", "asked", "expected"),
    [
        ("native", True, True, True),
        ("native", False, True, False),  # an AVX2 CPU emulates bf16 far slower than float32
        ("native", True, False, False),  # a config's bf16=false is float32 everywhere
        ("always", False, True, True),
        ("always", True, False, False),
        ("never", True, True, False),
    ],
)
def test_bf16_only_where_native_unless_told(monkeypatch, choice, native, asked, expected):
    from fagl_bench.learning import device

    monkeypatch.setenv("FAGL_BENCH_BF16", choice)
    monkeypatch.setattr(device, "native_bf16", lambda _: native)
    with device.autocast("cpu", asked):
        assert torch.is_autocast_enabled("cpu") is expected
        assert (torch.ones(2, 2) @ torch.ones(2, 2)).dtype == (torch.bfloat16 if expected else torch.float32)
    assert device.precision("cpu") == ("bf16" if choice == "always" or (choice == "native" and native) else "float32")


def test_a_bad_bf16_choice_is_one_line_and_manifests_record_the_precision(monkeypatch, tmp_path):
    monkeypatch.setenv("FAGL_BENCH_BF16", "sometimes")
    args = ["run", "--method", "random", "--attempts", "1", "--results", str(tmp_path)]
    assert_one_line_error(CliRunner().invoke(app, args), "FAGL_BENCH_BF16='sometimes': choose native, always, never")
    assert not (tmp_path / "runs").exists()
    monkeypatch.setenv("FAGL_BENCH_BF16", "never")
    assert CliRunner().invoke(app, args).exit_code == 0
    (manifest,) = (tmp_path / "runs").glob("*/manifest.json")
    record = json.loads(manifest.read_text())
    assert record["precision"] == "float32" and record["cpu"] == host_cpu()


def test_the_host_cpu_is_the_first_model_name_of_cpuinfo(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text(
        "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel\t\t: 1\nmodel name\t: AMD EPYC 7B13 64-Core Processor\n"
        "\nprocessor\t: 1\nmodel name\t: another\n"
    )
    assert host_cpu(info) == "AMD EPYC 7B13 64-Core Processor"  # not 'model' (1), not the second core's
    assert host_cpu(tmp_path / "absent") == (platform.processor() or "unknown")
