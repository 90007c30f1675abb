import numpy as np
import pytest
import torch
from torch import nn

from fagl_bench.learning.backbones import BasicBlock, Bottleneck, resnet
from fagl_bench.learning.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from fagl_bench.learning.dqn import DoubleDQN, DQNConfig, double_dqn_target
from fagl_bench.learning.ranet import NETS, RANet
from fagl_bench.learning.replay import PrioritizedReplay


@pytest.mark.parametrize("depth,channels", [(18, 512), (34, 512), (50, 2048)])
@pytest.mark.parametrize("stride", [8, 16, 32])
def test_resnet_output_stride(depth, channels, stride):
    net = resnet(depth, in_channels=3, width=16 if depth == 50 else 64, output_stride=stride).eval()
    with torch.no_grad():
        out = net(torch.zeros(1, 3, 224, 224))
    expected = channels // 4 if depth == 50 else channels
    assert out.shape == (1, expected, 224 // stride, 224 // stride)


def test_residual_branches_start_as_identity():
    net = resnet(18, width=16)
    blocks = [m for m in net.modules() if isinstance(m, BasicBlock | Bottleneck)]
    assert blocks and all(torch.all(b.last_bn().weight == 0) for b in blocks)
    convs = [m for m in net.modules() if isinstance(m, nn.Conv2d)]
    assert all(c.weight.std() > 0 for c in convs)  # Kaiming-initialised, not zeros


@pytest.mark.parametrize("name", ["lite", "paper"])
def test_ranet_maps_rgbd_to_18_affordance_channels(name):
    net = RANet(NETS[name]).eval()
    with torch.no_grad():
        q = net(torch.rand(1, 3, 224, 224), torch.rand(1, 1, 224, 224) * 0.05)
    assert q.shape == (1, 18, 224, 224) and torch.isfinite(q).all()
    if name == "paper":
        assert net.color_encoder.out_channels == 2048 and net.fusion[0].out_channels == 2048


def test_double_dqn_target_uses_online_argmax_and_target_value():
    q_online = torch.tensor([[[0.1, 0.9], [0.3, 0.2]]])  # online net prefers index 1
    q_target = torch.tensor([[[0.8, 0.4], [0.1, 0.0]]])  # target net would prefer index 0
    y = double_dqn_target(torch.tensor([1.0]), q_online, q_target, gamma=0.5, done=torch.tensor([False]))
    assert y.item() == pytest.approx(1.0 + 0.5 * 0.4)  # evaluates the online choice, not its own max (0.8)
    y_done = double_dqn_target(torch.tensor([1.0]), q_online, q_target, gamma=0.5, done=torch.tensor([True]))
    assert y_done.item() == 1.0


class TableNet(nn.Module):
    """A Q-table over (angle, row, col): the smallest 'network' to test the update rule on."""

    def __init__(self, angles=18, size=8):
        super().__init__()
        self.q = nn.Parameter(torch.zeros(angles, size, size))

    def forward(self, color, depth):
        return self.q.unsqueeze(0).expand(color.shape[0], -1, -1, -1) + 0 * depth


def tiny_tensors(color, depth, device="cpu"):
    return torch.as_tensor(color).permute(0, 3, 1, 2).float() / 255, torch.as_tensor(depth).float().unsqueeze(1)


def test_update_moves_the_executed_and_the_opposite_angle_only():
    replay = PrioritizedReplay(capacity=4, size=8)
    replay.add(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8), np.float32), (2, 5, 3), reward=2.0)
    dqn = DoubleDQN(TableNet(), DQNConfig(lr=0.1, lr_decay=1.0, batch=4, bf16=False, augment=False))
    for _ in range(60):
        dqn.update(replay, tiny_tensors)
    q = dqn.online.q.detach()
    assert q[3, 2, 5] == pytest.approx(2.0, abs=0.05)
    assert q[12, 2, 5] == pytest.approx(2.0, abs=0.05)  # 3 + 9: phi + 180 deg
    others = q.clone()
    others[3, 2, 5] = others[12, 2, 5] = 0
    assert others.abs().max() < 1e-6
    assert dqn.updates == 60 and dqn.target.q.detach()[3, 2, 5] > 1.9  # copied every tau = 3 updates


def test_prioritized_replay_samples_high_error_samples_more_often():
    replay = PrioritizedReplay(capacity=16, size=4)
    for i in range(10):
        replay.add(np.zeros((4, 4, 3), np.uint8), np.zeros((4, 4), np.float32), (0, 0, 0), float(i))
    replay.update(np.arange(10), np.r_[np.full(9, 0.01), 10.0])
    idx, weights = replay.sample(2000, np.random.default_rng(0))
    share = np.mean(idx == 9)
    assert share > 0.5  # one sample of ten, drawn more than half of the time
    assert weights[idx == 9].max() < weights[idx != 9].min()  # and down-weighted for it
    assert replay.nbytes < 1e6


def test_replay_of_3000_heightmaps_fits_well_under_a_gigabyte():
    assert PrioritizedReplay(capacity=3000).nbytes < 0.8e9


def test_checkpoint_errors_are_clear(tmp_path):
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match="not a readable fagl-bench checkpoint"):
        load_checkpoint(tmp_path / "junk.pt")
    torch.save({"weights": torch.zeros(3)}, tmp_path / "foreign.pt")
    with pytest.raises(CheckpointError, match="not a fagl-bench checkpoint"):
        load_checkpoint(tmp_path / "foreign.pt")
    save_checkpoint(tmp_path / "vgl.pt", "vgl", {}, {}, {})
    with pytest.raises(CheckpointError, match="of 'vgl', not 'fagl'"):
        load_checkpoint(tmp_path / "vgl.pt", "fagl")
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_checkpoint(tmp_path / "missing.pt")


def test_rotation_augmentation_moves_the_grasp_pixel_with_the_scene():
    from fagl_bench.learning.dqn import rotate_samples

    color = torch.zeros(3, 3, 224, 224)
    depth = torch.zeros(3, 1, 224, 224)
    cells = [(60, 150), (120, 40), (200, 200)]
    for i, (r, c) in enumerate(cells):
        depth[i, 0, r - 2 : r + 3, c - 2 : c + 3] = 1.0  # a small part at the grasp pixel
    action = torch.tensor([[r, c, 4] for r, c in cells])
    steps = torch.tensor([0, 9, 4])  # 0, 180 and 80 degrees
    _, turned, moved = rotate_samples(color, depth, action, steps, 18)
    for i in range(3):
        row, col, angle = moved[i].tolist()
        if i < 2 or (row, col) != tuple(cells[i]):  # (the last one may leave the image and stay)
            assert turned[i, 0, row, col] > 0.5  # the part is still under the grasp pixel
            assert angle == (4 + steps[i].item()) % 18
    assert moved[1, 0].item() == 223 - 120 and moved[1, 1].item() == 223 - 40  # 180 deg is exact
    assert torch.allclose(turned[0], depth[0], atol=1e-4)  # 0 steps: unchanged


def test_bce_update_moves_the_executed_grasp_probability_towards_its_label():
    replay = PrioritizedReplay(capacity=4, size=8)
    replay.add(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8), np.float32), (1, 6, 2), reward=1.0)
    replay.add(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8), np.float32), (4, 4, 5), reward=0.0)
    dqn = DoubleDQN(TableNet(), DQNConfig(lr=0.1, lr_decay=1.0, batch=4, bf16=False, augment=False, loss="bce"))
    for _ in range(80):
        dqn.update(replay, tiny_tensors)
    p = torch.sigmoid(dqn.online.q.detach())
    assert p[2, 1, 6] > 0.9 and p[11, 1, 6] > 0.9  # success and its symmetric angle
    assert p[5, 4, 4] < 0.1 and p[14, 4, 4] < 0.1  # failure
    assert p[0, 0, 0] == pytest.approx(0.5)  # untouched grasps stay at the prior


def test_q_at_the_executed_pixels_is_the_upsampled_map_there():
    from fagl_bench.learning.ranet import at_pixels, upsample

    coarse = torch.randn(5, 18, 28, 28)
    rows, cols = torch.tensor([0, 223, 17, 100, 223]), torch.tensor([0, 223, 200, 3, 0])
    full = upsample(coarse, 224)
    expected = full[torch.arange(5), :, rows, cols]  # (5, 18)
    assert torch.allclose(at_pixels(coarse, rows, cols, 224), expected, atol=1e-5)
    net = RANet(NETS["lite"]).eval()
    color, depth = torch.rand(1, 3, 224, 224), torch.rand(1, 1, 224, 224) * 0.05
    with torch.no_grad():
        assert torch.allclose(net(color, depth), upsample(net.coarse(color, depth), 224))


def test_the_target_net_is_the_online_net_of_every_third_update():
    replay = PrioritizedReplay(capacity=4, size=8)
    replay.add(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8), np.float32), (2, 5, 3), reward=2.0)
    dqn = DoubleDQN(TableNet(), DQNConfig(lr=0.1, lr_decay=1.0, batch=4, bf16=False, augment=False))
    online, target = [], []
    for _ in range(7):
        dqn.update(replay, tiny_tensors)
        online.append(float(dqn.online.q.detach()[3, 2, 5]))
        target.append(float(dqn.target.q[3, 2, 5]))
    # the value climbs at every update; the target holds the copy of updates 3 and 6 (tau = 3)
    assert len(set(online)) == 7
    assert target == [0.0, 0.0, online[2], online[2], online[2], online[5], online[5]]


def test_the_learning_rate_decays_by_0_9995_per_update_to_its_floor():
    replay = PrioritizedReplay(capacity=4, size=8)
    replay.add(np.zeros((8, 8, 3), np.uint8), np.zeros((8, 8), np.float32), (2, 5, 3), reward=1.0)
    dqn = DoubleDQN(TableNet(), DQNConfig(batch=4, bf16=False, augment=False))  # lr 1e-3, decay, floor 1e-4
    dqn.update(replay, tiny_tensors)
    assert dqn.lr == pytest.approx(1e-3 * 0.9995, rel=1e-12)
    dqn.update(replay, tiny_tensors)
    assert dqn.lr == pytest.approx(1e-3 * 0.9995**2, rel=1e-12)
    dqn.optimizer.param_groups[0]["lr"] = 1.0002e-4  # one update above the floor: 0.99970 e-4 is below it
    dqn.update(replay, tiny_tensors)
    assert dqn.lr == 1e-4


def test_epsilon_follows_half_times_0_9998_to_the_t_with_a_floor_of_0_1():
    from fagl_bench.learning.dqn_agent import DqnAgentConfig

    cfg = DqnAgentConfig()
    assert (cfg.epsilon_start, cfg.epsilon_decay, cfg.epsilon_min) == (0.5, 0.9998, 0.1)
    from fagl_bench.learning.agent import AffordanceAgent

    agent = AffordanceAgent.__new__(AffordanceAgent)  # epsilon reads the config and the grasp count only
    agent.config = cfg
    for t, expected in ((0, 0.5), (1000, 0.5 * 0.9998**1000), (3000, 0.5 * 0.9998**3000), (9000, 0.1)):
        agent.grasps_seen = t
        assert agent.epsilon == pytest.approx(expected, rel=1e-12), t
    assert 0.409 < 0.5 * 0.9998**1000 < 0.410 and 0.274 < 0.5 * 0.9998**3000 < 0.275  # by hand: e^-0.2, e^-0.6


def test_training_scenes_cycle_single_scattered_cluttered():
    from fagl_bench.protocol.profiles import PROFILES, Stage

    mixed = Stage("blocks", "mixed", 9)
    assert [mixed.scenario_of(i) for i in range(5)] == ["single", "scattered", "cluttered", "single", "scattered"]
    assert Stage("seen", "cluttered", 9).scenario_of(4) == "cluttered"
    assert PROFILES["paper"] == (Stage("blocks", "mixed", 2500), Stage("seen", "mixed", 500))
    assert PROFILES["quick"] == (Stage("blocks", "mixed", 500), Stage("seen", "mixed", 400))
