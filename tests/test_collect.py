"""Training scenes played apart from the learner (FC-GQ-CNN): workers and resumes change nothing."""

import multiprocessing

import pandas as pd
import pytest
import torch

from fagl_bench.errors import FaglError
from fagl_bench.learning.checkpoint import load_checkpoint
from fagl_bench.protocol.checkpoints import checkpoint_dir, final_checkpoint
from fagl_bench.protocol.collect import SceneCollector
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import train

# 6 blocks + 6 seen grasps: both stages, so the hand-over between stages is covered too
CONFIG = TrainConfig.of("fcgqcnn", "smoke", grasps=6, checkpoint_every=4)


def final_state(results):
    return load_checkpoint(final_checkpoint(results, CONFIG), "fcgqcnn")["state"]


def log_of(results) -> pd.DataFrame:
    return pd.read_parquet(checkpoint_dir(results, CONFIG) / "log.parquet")


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    results = tmp_path_factory.mktemp("serial")
    train(CONFIG, results)
    return results


def assert_same_training(a, b):
    pd.testing.assert_frame_equal(log_of(a).drop(columns=["loss"]), log_of(b).drop(columns=["loss"]))
    first, second = final_state(a), final_state(b)
    assert torch.equal(first["crops"], second["crops"]) and torch.equal(first["labels"], second["labels"])
    for name, weights in first["net"].items():
        assert torch.equal(weights, second["net"][name]), name  # bit for bit


def test_a_training_scene_depends_only_on_its_index():
    collector = SceneCollector(CONFIG)
    try:
        once = collector.play("blocks", "scattered", 3, cap=3)
        collector.play("seen", "cluttered", 4, cap=2)  # another scene in between
        again = collector.play("blocks", "scattered", 3, cap=2)
    finally:
        collector.close()
    assert len(once) == 3 and len(again) == 2  # the cap only cuts: a scene's first grasps are fixed
    for a, b in zip(once, again):
        assert a["g"] == b["g"] and a["deg_union"] == b["deg_union"]
        assert (a["sample"][0] == b["sample"][0]).all() and (a["sample"][1] == b["sample"][1]).all()
    crops, labels = once[0]["sample"]
    assert crops.shape == (96, 46, 46) and labels.shape == (96,) and 0 < labels.sum() < 96


def test_two_workers_train_exactly_the_serial_network(serial, tmp_path):
    result = train(CONFIG, tmp_path, workers=2)
    assert not multiprocessing.active_children()  # scenes past the budget are not played out
    assert result.grasps == 12 and list(log_of(tmp_path)["stage"]) == ["blocks"] * 6 + ["seen"] * 6
    assert_same_training(serial, tmp_path)


def test_a_resume_in_the_middle_of_a_scene_trains_the_uninterrupted_network(serial, tmp_path):
    first = train(CONFIG, tmp_path, stop_after=7)
    assert first.grasps == 7
    meta = load_checkpoint(checkpoint_dir(tmp_path, CONFIG) / "latest.pt", "fcgqcnn")["meta"]
    assert meta["grasps_done"] == 4 and meta["scene_offset"] > 0  # the checkpoint holds a scene half learned
    second = train(CONFIG, tmp_path)
    assert second.resumed_from == 4 and list(log_of(tmp_path)["grasp"]) == list(range(1, 13))
    assert_same_training(serial, tmp_path)


def test_methods_that_learn_from_their_own_grasps_refuse_training_workers(tmp_path):
    with pytest.raises(FaglError, match="learns from its own grasps"):
        train(TrainConfig.of("fagl", "smoke", grasps=2), tmp_path, workers=2)
    with pytest.raises(FaglError, match="at least 1"):
        train(CONFIG, tmp_path, workers=0)
