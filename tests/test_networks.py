"""Published networks (protocol/networks.py): weights only, sealed, loaded without running code, and
evaluated to exactly the rows their own checkpoint gives."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pickle

import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from fagl_bench.cli import app
from fagl_bench.errors import FaglError
from fagl_bench.protocol import networks
from fagl_bench.protocol.execution import Execution
from fagl_bench.protocol.publish import publish_new
from fagl_bench.protocol.run import run_benchmark
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.protocol.train import train
from fagl_bench.types import TIMING_COLUMNS

from .test_cli import assert_one_line_error

runner = CliRunner()
ATTEMPTS = {"fagl": 3, "fcgqcnn": 2}  # FC-GQ-CNN's decisions take seconds each
# a DQN learner (online net channels-last, target net copied) and a crop classifier
# (FAGL with a replay batch of 2, so its 4 grasps make 3 updates: its weights are not its initial ones)
TRAININGS = {
    "fagl": TrainConfig.of("fagl", "smoke", grasps=2, overrides={"dqn.batch": 2}),
    "fcgqcnn": TrainConfig.of("fcgqcnn", "smoke", grasps=6),
}


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def rows_of(result) -> pd.DataFrame:
    return result.rows.drop(columns=list(TIMING_COLUMNS)).reset_index(drop=True)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """Two smoke trainings in a results folder of their own, published into a study 'mini'."""
    results = tmp_path_factory.mktemp("own")
    for config in TRAININGS.values():
        train(config, results)
    studies = tmp_path_factory.mktemp("studies")
    written, there, skipped = publish_new(results, studies / "mini")
    assert len(written) == 2 and there == [] == skipped
    for config in TRAININGS.values():  # trained: the published weights are not the initial ones
        initial = config.build().weights()
        from safetensors.torch import load_file

        stored = load_file(studies / "mini" / "networks" / f"{config.run_id}.safetensors")
        assert set(stored) == set(initial) and any(not torch.equal(stored[k], initial[k]) for k in stored)
    return results, studies


@pytest.fixture
def studies(trained, monkeypatch, tmp_path):
    """The published networks of `trained`, copied, as the only studies there are."""
    import shutil

    copy = tmp_path / "studies"
    shutil.copytree(trained[1], copy)
    monkeypatch.setattr(networks, "STUDIES", copy)
    return copy


def weights_file(studies, method: str):
    return studies / "mini" / "networks" / f"{TRAININGS[method].run_id}.safetensors"


@pytest.mark.parametrize("method", sorted(TRAININGS))
def test_a_published_network_gives_the_rows_of_its_own_checkpoint(trained, studies, tmp_path, method):
    own, _ = trained
    train_config = TRAININGS[method]
    # the run evaluated is the one trained: same run id through the evaluation's training config
    config = _with_grasps(EvalConfig.of(method, "single", attempts=ATTEMPTS[method], profile="smoke"), train_config)
    from_checkpoint = run_benchmark(config, own)
    fresh = tmp_path / "fresh"
    from_network = run_benchmark(config, fresh)
    assert not (fresh / "checkpoints").exists()  # nothing was trained
    pd.testing.assert_frame_equal(rows_of(from_network), rows_of(from_checkpoint))
    manifest = json.loads((from_network.folder / "manifest.json").read_text())
    sealed = hashlib.sha256(weights_file(studies, method).read_bytes()).hexdigest()
    assert manifest["network"] == {
        "source": "published",
        "study": "mini",
        "file": f"mini/networks/{train_config.run_id}.safetensors",
        "sha256": sealed,
        "run_id": train_config.run_id,
    }
    own_manifest = json.loads((from_checkpoint.folder / "manifest.json").read_text())
    assert own_manifest["network"] == {"source": "checkpoint"}


def _with_grasps(config: EvalConfig, train_config: TrainConfig) -> EvalConfig:
    """The evaluation of a training with a --grasps budget: the CLI has no such evaluation, so the
    tests compose one of that training."""
    return dataclasses.replace(config, training=train_config)


def test_a_card_holds_the_run_its_training_and_the_seal(studies):
    path = weights_file(studies, "fcgqcnn")
    card = json.loads(path.with_suffix(".json").read_text())
    assert card["run_id"] == "fcgqcnn__smoke_6__lite__delta1__seed0"
    assert card["train_config"]["seed"] == 0 and card["train_config"]["grasps"] == 6
    assert card["method_config"]["name"] == "fcgqcnn" and "lr" in card["method_config"]["config"]
    assert card["training"]["grasps"] == card["training"]["budget"] == 12  # 6 on blocks, 6 on seen parts
    assert card["weights"]["bytes"] == path.stat().st_size
    assert card["weights"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    # weights only: GQ-CNN's six convolutions' weight and bias, no optimizer, replay or stream
    assert card["weights"]["tensors"] == 12 and card["weights"]["dtype"] == ["float32"]


def test_networks_lists_what_is_published(studies):
    result = invoke("networks", "--json")
    assert result.exit_code == 0, result.output
    listed = {row["run_id"]: row for row in json.loads(result.output)}
    assert set(listed) == {c.run_id for c in TRAININGS.values()}
    row = listed[TRAININGS["fagl"].run_id]
    path = weights_file(studies, "fagl")
    assert (row["method"], row["study"], row["profile"], row["success"], row["camera"], row["seed"]) == (
        "fagl", "mini", "smoke", "strict", "none", 0,
    )  # fmt: skip
    assert row["bytes"] == path.stat().st_size and row["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_network_is_found_only_for_its_exact_training(studies):
    config = TRAININGS["fcgqcnn"]
    assert networks.find(config).run_id == config.run_id
    assert networks.find(TrainConfig.of("fcgqcnn", "smoke", grasps=6, checkpoint_every=7)) is not None  # not the run
    assert networks.find(TrainConfig.of("fcgqcnn", "smoke", grasps=6, seed=1)) is None
    assert networks.find(TrainConfig.of("fcgqcnn", "smoke", grasps=6, success="paper")) is None
    card = weights_file(studies, "fcgqcnn").with_suffix(".json")
    data = json.loads(card.read_text())
    card.write_text(json.dumps({**data, "version": "0.0.1"}))  # another result version: its rows would not be ours
    assert networks.find(config) is None


class Payload:
    """Unpickling this creates a file: what a malicious checkpoint would do instead."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def test_a_file_carrying_a_pickle_payload_is_refused_and_runs_nothing(studies, tmp_path):
    sentinel = tmp_path / "ran"
    evil = pickle.dumps({"online.weight": Payload(sentinel)})
    pickle.loads(evil)  # the payload is live: unpickled, it runs
    assert sentinel.exists()
    sentinel.unlink()
    path = weights_file(studies, "fcgqcnn")
    torch.save({"net.w": Payload(sentinel)}, path)  # a torch (pickle) file where the weights were
    _reseal(path)  # sealed as if published so: the seal passes, the format must refuse it
    network = networks.find(TRAININGS["fcgqcnn"])
    with pytest.raises(networks.NetworkError, match="is not a safetensors file"):
        networks.read_weights(network)
    assert not sentinel.exists()


def _reseal(path):
    card = path.with_suffix(".json")
    data = json.loads(card.read_text())
    data["weights"].update(bytes=path.stat().st_size, sha256=hashlib.sha256(path.read_bytes()).hexdigest())
    card.write_text(json.dumps(data))


def test_a_tampered_or_truncated_network_is_refused_in_one_line(studies, tmp_path):
    path = weights_file(studies, "fagl")
    data = bytearray(path.read_bytes())
    network = networks.find(TRAININGS["fagl"])
    data[-1] ^= 0x01  # one bit of one weight
    path.write_bytes(bytes(data))
    with pytest.raises(networks.NetworkError, match="its SHA-256 is not its card's"):
        networks.read_weights(network)
    path.write_bytes(bytes(data[:-100]))
    with pytest.raises(networks.NetworkError, match=f"{len(data) - 100} bytes, its card says {len(data)}"):
        networks.read_weights(network)
    # through the command line, for a run the CLI can name (the smoke profile's own budget): one
    # line, before anything is said of evaluating it, and nothing trained or stored
    _publish_as(path, TrainConfig.of("fagl", "smoke"))
    results = tmp_path / "r"
    assert_one_line_error(invoke(*CLI_RUN, "--results", results), f"is damaged ({len(data) - 100} bytes")
    assert not (results / "checkpoints").exists() and not (results / "runs").exists()


CLI_RUN = ["run", "--method", "fagl", "--profile", "smoke", "--attempts", 1]


def _publish_as(path, config: TrainConfig) -> None:
    """Copy a network and its card under another run id, one the CLI reaches."""
    card = json.loads(path.with_suffix(".json").read_text())
    card.update(run_id=config.run_id, train_config=json.loads(json.dumps(config.identity())))
    card["method_config"]["config"] = json.loads(json.dumps(dataclasses.asdict(config.method_config)))
    target = path.with_name(f"{config.run_id}.safetensors")
    target.write_bytes(path.read_bytes())
    target.with_suffix(".json").write_text(json.dumps(card))


def test_run_says_which_network_it_evaluates(studies, tmp_path):
    config = TrainConfig.of("fagl", "smoke")
    _publish_as(weights_file(studies, "fagl"), config)
    results = tmp_path / "r"
    result = invoke(*CLI_RUN, "--results", results)
    assert result.exit_code == 0, result.output
    line = f"evaluating the published network mini/networks/{config.run_id}.safetensors (trained in study 'mini')"
    assert result.output.splitlines()[0] == f"{line}; run --retrain (or train) trains your own"
    assert not (results / "checkpoints").exists()
    again = invoke(*CLI_RUN, "--results", results)  # stored already: nothing is evaluated, nothing said of it
    assert again.exit_code == 0 and "already stored" in again.output and "published" not in again.output


def test_retrain_trains_its_own_where_a_network_is_published(studies, tmp_path):
    train_config = TRAININGS["fagl"]
    config = _with_grasps(EvalConfig.of("fagl", "single", attempts=1, profile="smoke"), train_config)
    result = run_benchmark(config, tmp_path, Execution(retrain=True))
    assert (tmp_path / "checkpoints" / train_config.run_id / "final.pt").exists()
    assert json.loads((result.folder / "manifest.json").read_text())["network"] == {"source": "checkpoint"}


def test_a_published_network_is_never_replaced(trained, studies):
    own, _ = trained
    with pytest.raises(networks.NetworkError, match="is published already"):
        from fagl_bench.protocol.publish import publish_trained

        publish_trained(own, TRAININGS["fagl"], studies / "mini")


def test_a_published_network_under_another_camera_says_so(studies, tmp_path):
    train_config = TRAININGS["fagl"]
    config = EvalConfig.of("fagl", "single", attempts=1, profile="smoke", camera_noise="kinect")
    result = run_benchmark(_with_grasps(config, train_config), tmp_path)
    network = json.loads((result.folder / "manifest.json").read_text())["network"]
    assert network["source"] == "published" and network["run_id"] == train_config.run_id  # the clean training
    assert network["conditions_differ"] == {"camera_noise": {"trained": "none", "evaluated": "kinect"}}


def test_a_strict_network_scored_under_the_papers_rule_is_a_run_of_its_own_that_says_so(studies, tmp_path):
    train_config = TRAININGS["fagl"]  # published, trained under the strict rule
    config = EvalConfig.of("fagl", "single", attempts=1, profile="smoke", success="paper", train_success="strict")
    assert config.training.success == "strict" and config.label == "fagl-lite-smoke-d1^paper"
    config = _with_grasps(config, train_config)
    result = run_benchmark(config, tmp_path)
    network = json.loads((result.folder / "manifest.json").read_text())["network"]
    assert network["source"] == "published" and network["run_id"] == train_config.run_id
    assert network["conditions_differ"] == {"success": {"trained": "strict", "evaluated": "paper"}}
    rows = pd.read_parquet(result.folder / "attempts.parquet")
    assert set(rows["success_rule"]) == {"paper"} and set(rows["label"]) == {config.label}
    assert not (tmp_path / "checkpoints").exists()  # nothing trained


# --- the committed studies' networks ---------------------------------------------------------

PUBLISHED = networks.published()


@pytest.mark.parametrize("network", PUBLISHED, ids=[n.run_id for n in PUBLISHED])
def test_every_committed_network_is_sealed_and_evaluated_in_its_study(network):
    networks.check_sealed(network)
    assert network.card["version"] == __import__("fagl_bench").__version__
    from fagl_bench.protocol.store import ResultStore

    store = ResultStore.open(network.path.parent.parent, create=False)
    evaluated = []
    for run in store.runs():
        config = store.manifest(run)["config"]
        if config.get("profile") and _trained_run(config) == network.run_id:
            evaluated.append(run)
    assert evaluated, f"no rows of {network.run_id} in {network.study}"


def _trained_run(config: dict) -> str | None:
    """The training run id an evaluation's manifest config names (None for a method that does not learn)."""
    fields = ("method", "scenario", "objects", "attempts", "seed", "deg_norm", "profile", "net", "explore", "success")
    try:
        evaluation = EvalConfig.of(
            **{k: config[k] for k in fields},
            overrides=tuple(tuple(p) for p in config.get("overrides", ())),
            train_noise=config.get("train_noise", "none"),
            train_success=config.get("train_success", ""),
        )
    except FaglError:  # a plugin method not installed here
        return None
    return evaluation.training.run_id if evaluation.learned else None


@pytest.mark.parametrize("study", sorted({n.study for n in PUBLISHED}))
def test_every_learned_run_of_a_study_with_networks_has_its_network(study):
    from fagl_bench.protocol.store import ResultStore

    folder = networks.STUDIES / study
    store = ResultStore.open(folder, create=False)
    mine = {n.run_id for n in PUBLISHED if n.study == study}
    for run in store.runs():
        trained = _trained_run(store.manifest(run)["config"])
        assert trained is None or trained in mine, f"{run} stands on {trained}, which {study} does not publish"


@pytest.mark.slow
def test_the_main_job_on_a_fresh_folder_gives_the_published_rows(tmp_path):
    # the README's first run: FAGL on the cluttered scenes, evaluated from the published network
    from fagl_bench.learning.device import precision

    run = "fagl-lite-quick-d1__cluttered__seen__seed0__local-tol"
    shipped = networks.STUDIES / "quick" / "runs" / run
    stored = json.loads((shipped / "manifest.json").read_text())
    if stored["precision"] != precision("cpu"):
        pytest.skip(f"the published rows computed in {stored['precision']}, this CPU in {precision('cpu')}")
    result = invoke("run", "--method", "fagl", "--scenario", "cluttered", "--results", tmp_path)
    assert result.exit_code == 0, result.output
    assert "evaluating the published network quick/networks/fagl__quick__lite__delta1__parts__seed0" in result.output
    assert not (tmp_path / "checkpoints").exists()
    ours = pd.read_parquet(tmp_path / "runs" / run / "attempts.parquet").drop(columns=list(TIMING_COLUMNS))
    theirs = pd.read_parquet(shipped / "attempts.parquet").drop(columns=list(TIMING_COLUMNS))
    pd.testing.assert_frame_equal(ours, theirs)


def test_reproduce_counts_a_published_training_as_done(studies, tmp_path):
    from fagl_bench.protocol.jobs import Job, job_done

    published, other = TrainConfig.of("fagl", "smoke"), TrainConfig.of("fagl", "smoke", seed=1)
    _publish_as(weights_file(studies, "fagl"), published)
    assert job_done(Job("train", published), tmp_path)
    assert not job_done(Job("train", other), tmp_path)  # seed 1 is not published: it trains
    assert not job_done(Job("train", published), tmp_path, retrain=True)  # --retrain: one's own


def test_reproduce_plans_a_published_training_as_done_unless_retrain(tmp_path):
    # the committed quick study publishes FC-GQ-CNN's seed 0: one training and six evaluations
    args = ["reproduce", "--method", "fcgqcnn", "--seeds", "1", "--no-ablations", "--dry-run", "--results", tmp_path]
    assert "7 jobs, 6 to run" in invoke(*args).output
    assert "7 jobs, 7 to run" in invoke(*args, "--retrain").output


def test_a_card_missing_its_seal_is_one_error(studies):
    card = weights_file(studies, "fcgqcnn").with_suffix(".json")
    data = json.loads(card.read_text())
    del data["weights"]["sha256"]
    card.write_text(json.dumps(data))
    with pytest.raises(networks.NetworkError, match="is not a whole network card"):
        networks.published()


def test_a_training_of_ones_own_under_way_comes_before_a_published_network(studies, tmp_path):
    from fagl_bench.protocol.checkpoints import checkpoint_dir, published_source

    config = TRAININGS["fcgqcnn"]
    assert published_source(tmp_path, config) is not None
    (checkpoint_dir(tmp_path, config)).mkdir(parents=True)
    (checkpoint_dir(tmp_path, config) / "latest.pt").write_bytes(b"")  # interrupted: it resumes, not replaced
    assert published_source(tmp_path, config) is None


def test_a_run_begun_from_other_weights_is_not_resumed_from_these(trained, studies, tmp_path):
    # a run half played from the published network, then its own training: the rows would mix
    own, _ = trained
    train_config = TRAININGS["fagl"]
    config = _with_grasps(EvalConfig.of("fagl", "scattered", attempts=4, profile="smoke"), train_config)
    first = run_benchmark(config, tmp_path)
    manifest = json.loads((first.folder / "manifest.json").read_text())
    scene = int(first.rows["scene_seed"].iloc[0])
    (first.folder / "manifest.json").write_text(json.dumps({**manifest, "complete": False, "scenes_done": [scene]}))
    import shutil

    shutil.copytree(own / "checkpoints", tmp_path / "checkpoints")
    with pytest.raises(FaglError, match="was begun with other networks"):
        run_benchmark(config, tmp_path)


def test_fig5_draws_the_published_network_where_the_folder_has_none(tmp_path):
    # the quick study's FAGL (committed): `plot --kind fig5` trains nothing and needs no checkpoint
    out = tmp_path / "figures"
    result = invoke("plot", "--kind", "fig5", "--method", "fagl", "--scenario", "single", "--results", tmp_path / "r",
                    "--out", out)  # fmt: skip
    assert result.exit_code == 0, result.output
    assert [p.name for p in out.glob("*.png")] == ["fig5_fagl-lite-quick-d1_single_1000000.png"]
    assert not (tmp_path / "r" / "checkpoints").exists()
    missing = invoke("plot", "--kind", "fig5", "--method", "vgl", "--profile", "smoke", "--results", tmp_path / "r",
                     "--out", out)  # fmt: skip
    assert_one_line_error(missing, "no trained vgl-lite-smoke-d1 in")


@pytest.mark.parametrize("study", ["quick", "paper-setting"])
def test_a_longer_evaluation_of_a_published_network_begins_with_its_shipped_rows(study):
    # results/studies/<study>-90: the same networks, 90 attempts; the protocol is the same, so the
    # first 30 attempts must be the 30-attempt run of the same id, every column but the timings
    from fagl_bench.protocol.store import same_values

    longer = networks.STUDIES / f"{study}-90" / "runs"
    runs = sorted(p.name for p in longer.iterdir())
    assert runs, f"{study}-90 holds no run"
    for run in runs:
        new = pd.read_parquet(longer / run / "attempts.parquet").drop(columns=list(TIMING_COLUMNS))
        old = pd.read_parquet(networks.STUDIES / study / "runs" / run / "attempts.parquet")
        old = old.drop(columns=list(TIMING_COLUMNS))
        assert len(new) == 90 and len(old) == 30, run
        head = new.iloc[: len(old)]
        for column in old.columns:
            assert same_values(head[column].to_list(), old[column].to_list()), (run, column)
