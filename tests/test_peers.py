"""The defining mechanism of each peer (VGL, AIN-style, FC-GQ-CNN-style) and its harness wiring."""

import math
from dataclasses import replace

import numpy as np
import pytest
import torch
from torch import nn

from baselines.ain import BACKGROUND, GRASPABLE, IGNORE, UNGRASPABLE, AinMethod, line_targets
from baselines.fcgqcnn import CROP_PX, depth_bins
from baselines.gqcnn import GQCNN
from baselines.vgl import VGL_NETS, VglMethod, VglNet
from fagl_bench.errors import FaglError
from fagl_bench.learning.rotations import crop, rotate_pixel
from fagl_bench.methods import MethodContext
from fagl_bench.protocol.runs import TrainConfig
from fagl_bench.protocol.train import load_trained, train
from fagl_bench.registry import REGISTRY, make_method, method_spec
from fagl_bench.sim.antipodal import AnalyticLabeller
from fagl_bench.types import Attempt, Observation
from tests.helpers import make_attempt


def attempt(g: bool, pixel=(100, 120, 3)) -> Attempt:
    return make_attempt(g, deg_union=0.1, deg_hw=0.0, pixel=pixel)


def scene_obs(row=60, col=150, size=40, height=0.03) -> Observation:
    color = np.full((224, 224, 3), 30, np.uint8)
    depth = np.zeros((224, 224), np.float32)
    color[row - size // 2 : row + size // 2, col - size // 2 : col + size // 2] = 160
    depth[row - size // 2 : row + size // 2, col - size // 2 : col + size // 2] = height
    return Observation(color, depth)


# --- VGL -------------------------------------------------------------------------------------


class _Pick(nn.Module):
    """Stands in for a trunk: stride-16 average of one input channel (so the test sees the pipeline)."""

    def __init__(self, channel: int, stride: int):
        super().__init__()
        self.channel, self.pool = channel, nn.AvgPool2d(stride)

    def forward(self, x):
        return self.pool(x[:, self.channel : self.channel + 1])


@pytest.mark.parametrize("net", ["lite", "paper"])
def test_vgl_rotation_round_trip_maps_a_pixel_back_to_where_it_came_from(net):
    model = VglNet(VGL_NETS[net]).eval()
    stride = model.config.output_stride
    model.color_trunk, model.depth_trunk = _Pick(0, stride), _Pick(0, stride)  # both: the depth channel
    model.head = nn.Identity()
    obs = scene_obs()
    color = torch.zeros(16, 3, 224, 224)
    depth = torch.as_tensor(obs.depth)[None, None].expand(16, -1, -1, -1)
    phi = torch.arange(16) * (2 * math.pi / 16)
    with torch.no_grad():
        out = model(color, depth, phi)
    assert out.shape == (16, 2, 224, 224)
    for k in range(16):
        row, col = np.unravel_index(int(out[k, 1].argmax()), (224, 224))
        assert np.hypot(row - 60, col - 150) <= 12, k  # the bump at (60, 150) comes back to (60, 150)


def test_vgl_scores_16_rotations_and_trains_the_executed_and_symmetric_rotation():
    method = make_method("vgl", MethodContext(seed=1), method_spec("vgl").make_config())
    assert isinstance(method, VglMethod) and method.n_angles == 16
    obs = scene_obs()
    q = method.affordance(obs)
    assert q.shape == (16, 224, 224)
    grasp = method.act(obs)
    assert grasp.phi == pytest.approx(2 * math.pi * grasp.pixel[2] / 16)
    assert method.label(attempt(True)) == 1.0 and method.label(attempt(False)) == 0.0  # no ADG
    for g in (True, False, False, True):
        method.record(attempt(g, (60, 150, 3)), obs, obs)
    idx = method.replay_indices()
    newest = 3
    assert idx[0] == newest and all(method.replay.reward[i] == 0.0 for i in idx[1:])  # the opposite label
    fed = []  # the angles each update's forward pass is given
    forward = method._forward
    method._forward = lambda color, depth, phi: fed.append(phi.cpu().numpy()) or forward(color, depth, phi)
    before = method.affordance(obs)
    fed.clear()
    for _ in range(3):
        stats = method.update()
    assert np.isfinite(stats["loss"]) and len(fed) == 3
    n = len(idx)  # every sample was executed at rotation 3 (67.5 deg); its symmetric one is 11 (247.5 deg)
    assert all(np.allclose(phi[:n], math.radians(67.5)) and np.allclose(phi[n:], math.radians(247.5)) for phi in fed)
    assert np.abs(method.affordance(obs) - before)[[3, 11], 40:80, 130:170].mean() > 0


# --- AIN -------------------------------------------------------------------------------------


def test_ain_corrective_relabelling_stores_the_post_release_image_with_the_executed_pose():
    method = make_method("ain", MethodContext(seed=3), method_spec("ain").make_config())
    assert isinstance(method, AinMethod)
    before, after = scene_obs(60, 150), scene_obs(62, 146)  # the part turned into the jaws and was put back
    method.record(attempt(True, (60, 150, 5)), before, after)
    method.record(attempt(False, (60, 150, 5)), before, after)
    assert np.array_equal(method.replay.color[0], after.color)  # success: labelled on the new image
    assert tuple(method.replay.action[0]) == (60, 150, 5) and method.replay.reward[0] == 1.0
    assert np.array_equal(method.replay.color[1], before.color)  # failure: on the image it was chosen from
    assert method.replay.reward[1] == 0.0


def test_ain_targets_are_the_turned_grasp_line_and_the_background():
    obs = scene_obs(60, 150)
    color = torch.as_tensor(obs.color).permute(2, 0, 1)[None].float() / 255
    phi = torch.tensor([math.radians(45.0)])
    images, target = line_targets(color, torch.tensor([60]), torch.tensor([150]), phi, torch.tensor([1]), 4)
    side = images.shape[-1]
    r, c = (int(round(float(v))) for v in rotate_pixel(torch.tensor(60.0 + 48), torch.tensor(150.0 + 48), -phi, side))
    assert side == 320
    assert (target[0, r, c - 4 : c + 5] == GRASPABLE).all()  # the grasp line, horizontal in the turned image
    assert (target[0] == GRASPABLE).sum() == 9 and not (target[0] == UNGRASPABLE).any()
    assert (target[0] == BACKGROUND).float().mean() > 0.9  # the tray and the padding
    assert (target[0] == IGNORE).sum() > 1000  # the part's other pixels carry no label
    part = images[0].mean(dim=0) > 0.4  # the 40 x 40 square (gray 160), turned with the scene
    assert images[0, :, r, c].min() > 0.6 and abs(int(part.sum()) - 1600) < 160
    rows, cols = torch.nonzero(part, as_tuple=True)
    assert abs(float(rows.float().mean()) - r) <= 1.5 and abs(float(cols.float().mean()) - c) <= 1.5


def test_ain_scores_the_grasp_line_of_each_turned_image_along_its_angle(monkeypatch):
    # a net that calls the centre rows of whatever it is shown graspable: the scene turned by
    # -phi closes along its columns, so turned back, channel k marks the line through the centre
    # along world (cos phi_k, sin phi_k), i.e. image (d_row, d_col) = (-sin, cos)
    method = make_method("ain", MethodContext(seed=3), method_spec("ain").make_config())

    def centre_rows(color):
        logits = torch.zeros(color.shape[0], 3, *color.shape[-2:])
        middle = color.shape[-2] // 2
        logits[:, BACKGROUND] = 20.0
        logits[:, BACKGROUND, middle - 2 : middle + 2], logits[:, GRASPABLE, middle - 2 : middle + 2] = 0.0, 20.0
        return logits

    monkeypatch.setattr(method, "_logits", centre_rows)
    q = method.affordance(scene_obs())
    assert q.shape == (16, 224, 224) and q.min() >= 0.0 and q.max() <= 1.0
    on, off = 0.99, 0.01  # softmax of 20 against two zeros, and of 0 against 20 and 0
    assert q[0, 110:114, 5:219].min() > on and q[0, 100, :].max() < off  # 0 deg: along the row
    assert q[4, 5:219, 110:114].min() > on and q[4, :, 100].max() < off  # 90 deg: along the column
    t = 60 / math.sqrt(2)  # 45 deg: up and to the right (row 111.5 - t, col 111.5 + t), not down
    assert q[2, round(111.5 - t), round(111.5 + t)] > on and q[2, round(111.5 + t), round(111.5 - t)] > on
    assert q[2, round(111.5 - t), round(111.5 - t)] < off and q[2, round(111.5 + t), round(111.5 + t)] < off
    assert q[6, round(111.5 - t), round(111.5 - t)] > on  # 135 deg: up and to the left


def test_ain_learns_its_label_one_update_at_a_time():
    method = make_method("ain", MethodContext(seed=3), method_spec("ain").make_config())
    method.record(attempt(True, (60, 150, 5)), scene_obs(), scene_obs())  # one sample: every batch is it
    losses = [method.update()["loss"] for _ in range(3)]
    assert all(np.isfinite(losses)) and losses[0] > losses[1] > losses[2]


# --- FC-GQ-CNN -------------------------------------------------------------------------------


def test_fcgqcnn_analytic_labels_accept_the_short_side_and_reject_the_long_side(world):
    from fagl_bench.sim.bullet import p
    from fagl_bench.sim.objects import load_object_set

    c = world.client
    half = [0.05, 0.015, 0.015]  # a 100 mm x 30 mm bar: wider than the 85 mm jaws along X
    body = c.createMultiBody(0.1, c.createCollisionShape(p.GEOM_BOX, halfExtents=half), -1, [0, 0, 0.015])
    world.parts[body] = load_object_set("blocks").kinds[0]
    method = make_method("fcgqcnn", MethodContext(seed=0), method_spec("fcgqcnn").make_config())
    labeller = AnalyticLabeller(world)
    row, col = method.context.workspace.pixel_of(0.0, 0.0)
    across_short = method.grasp(int(row), int(col), 8, 0.008)  # bin 8 of 16 over 180 deg: 90 deg
    across_long = method.grasp(int(row), int(col), 0, 0.008)
    assert across_short.phi == pytest.approx(math.pi / 2)
    assert labeller(across_short) and not labeller(across_long)
    assert not labeller(method.grasp(int(row), int(col), 8, 0.045))  # above the bar: nothing between the jaws


def test_fcgqcnn_depth_bins_share_the_first_layer_exactly():
    net = GQCNN().eval()
    heights = torch.rand(1, 1, CROP_PX + 8, CROP_PX + 8) * 0.03
    depths = torch.tensor([0.002, 0.01, 0.02])
    with torch.no_grad():
        shared = net.forward_depths(heights, depths)
        direct = torch.cat([net(heights - z) for z in depths], 1)
    assert shared.shape == (1, 3, 3, 3)  # stride 4: 8 more pixels, 2 more cells
    assert torch.allclose(shared, direct, atol=1e-5)


def test_fcgqcnn_crop_is_the_window_its_grid_cell_sees(monkeypatch):
    """A grid cell of the fully convolutional evaluation scores exactly the training crop centred
    where its window's centre lies: cell (i, j) of angle bin a is the padded turned frame's
    window from (4i, 4j), whose 46 pixels run from 4i - 23, so its centre is 4i - 0.5 (a crop's
    centre lies between its pixels 22 and 23), turned back by phi_a to the heightmap."""
    monkeypatch.setenv("FAGL_BENCH_BF16", "never")  # the geometry, in one precision on every CPU (a
    # CPU with native bf16 would score the grid in bf16 and the crops below in float32)
    method = make_method("fcgqcnn", MethodContext(seed=0), method_spec("fcgqcnn").make_config())
    generator = torch.Generator().manual_seed(0)
    with torch.no_grad():  # weights large enough that a pixel's shift or a wrong turn shows (an
        for weight in method.net.parameters():  # untrained net is nearly flat: logits within 1e-3)
            weight.copy_(torch.randn(weight.shape, generator=generator) * 2 / max(1, weight[0].numel()) ** 0.5)
    obs = scene_obs(112, 100, size=30, height=0.025)
    depths = depth_bins(obs.depth, 0.002)
    logits, cells, _ = method.quality(obs)
    assert tuple(cells.shape) == (16, 56, 56, 2)  # 16 angle bins over 180 deg, stride 4 over 224 px
    heights = torch.as_tensor(obs.depth)[None, None]
    a, phi = 4, math.pi * 4 / 16
    ij = [(i, j) for i in range(20, 36, 3) for j in range(17, 33, 3)]  # cells over the part and its edge

    def scores(shift: float, turn: float) -> np.ndarray:
        rows, cols = rotate_pixel(torch.tensor([4.0 * i + shift for i, _ in ij]),
                                  torch.tensor([4.0 * j + shift for _, j in ij]), torch.tensor(phi), 224)  # fmt: skip
        windows = crop(heights.expand(len(ij), -1, -1, -1), rows, cols, torch.full((len(ij),), turn), CROP_PX)
        with torch.no_grad():
            return method.net(windows - float(depths[5])).reshape(-1).numpy()

    grid = np.array([logits[a, 5, i, j] for i, j in ij])
    assert grid.std() > 1.0  # the cells differ: a match below is not a flat net's
    assert np.abs(scores(-0.5, -phi) - grid).max() < 1e-3
    for shift, turn in ((0.0, -phi), (-1.0, -phi), (-0.5, phi), (-0.5, 0.0), (-0.5, -phi - math.pi / 8)):
        assert np.abs(scores(shift, turn) - grid).mean() > 0.2, (shift, turn)  # half a pixel off, or turned wrong


def test_fcgqcnn_learns_from_labelled_candidates_only():
    method = make_method("fcgqcnn", MethodContext(seed=0), method_spec("fcgqcnn").make_config())
    obs, rng = scene_obs(), np.random.default_rng(0)
    crops, labels = method.labelled_sample(obs, lambda g: g.pixel[0] < 112, rng)  # a stand-in labeller
    assert crops.shape == (method.config.candidates_per_grasp, CROP_PX, CROP_PX) and 0 < labels.mean() < 1
    method.learn_from((crops, labels))
    assert len(method) == method.config.candidates_per_grasp and method.grasps_seen == 1
    with pytest.raises(TypeError, match="analytic labels"):
        method.record(attempt(True), obs, obs)  # executed outcomes are not labels
    method.learn_from(method.labelled_sample(obs, lambda g: g.pixel[0] < 112, rng))
    assert np.isfinite(method.update()["loss"])
    grasp = method.act(obs)
    assert 0.002 <= grasp.z <= 0.03 and 0 <= grasp.phi < math.pi


# --- every learned method through the same harness -------------------------------------------


def test_methods_are_all_registered_with_inputs_and_feedback():
    assert list(REGISTRY)[:7] == ["random", "fagl", "vgl", "ain", "aspn", "fcgqcnn", "oracle"]  # then any plugins
    assert REGISTRY["vgl"].inputs == "RGB-D" and REGISTRY["ain"].inputs == "RGB"
    assert REGISTRY["fcgqcnn"].inputs == "depth" and "analytic" in REGISTRY["fcgqcnn"].feedback
    with pytest.raises(FaglError, match="'vgl' has no field 'delta'"):
        TrainConfig.of("vgl", "smoke", overrides={"delta": 0.5})


@pytest.mark.parametrize("name", ["vgl", "ain", "fcgqcnn"])
def test_each_peer_trains_checkpoints_and_reloads_through_the_harness(tmp_path, name):
    config = TrainConfig.of(name, "smoke", stage="blocks", grasps=3, checkpoint_every=2)
    result = train(config, tmp_path)
    assert result.grasps == 3 and result.checkpoint.name == "final.pt"
    assert len(result.log) == 3 and set(result.log["stage"]) == {"blocks"}
    method = load_trained(tmp_path, config)
    assert method.grasps_seen == 3
    # the reload restores the trained weights: a method built with the same seed holds the
    # initial ones, and 3 grasps' updates moved them
    trained, initial = method.weights(), config.build().weights()
    assert trained.keys() == initial.keys()
    assert any(not torch.equal(trained[k], initial[k]) for k in trained if trained[k].is_floating_point())
    grasp = method.act(scene_obs())
    assert grasp.pixel is not None and 0 <= grasp.pixel[0] < 224


# --- the grasp space (docs/design.md#grasp-space) -----------------------------------------------


def depth_only(obs: Observation) -> Observation:
    """The same scene with a blank colour image: the part shows in the depth heightmap alone."""
    return Observation(np.full_like(obs.color, 30), obs.depth)


class _OffPart:
    """An affordance whose best grasp is on the empty tray at (200, 20)."""

    def __init__(self, inner):
        self.inner = inner

    def __call__(self, obs: Observation) -> np.ndarray:
        q = np.zeros_like(self.inner(obs))
        q[:, 200, 20] = 10.0
        q[3, 60, 150] = 1.0  # the best grasp on the part
        return q


@pytest.mark.parametrize("name", ["fagl", "aspn", "vgl", "ain"])
@pytest.mark.parametrize("explore", ["parts", "workspace"])
def test_greedy_grasps_land_on_parts_unless_the_workspace_is_the_grasp_space(name, explore):
    spec = method_spec(name)
    greedy = replace(spec.make_config(net="lite", explore=explore), epsilon_start=0.0, epsilon_min=0.0)
    method = spec.make(seed=0, config=greedy)
    method.affordance = _OffPart(method.affordance)
    obs = depth_only(scene_obs())
    for training in (False, True):  # an evaluation grasp and a greedy training grasp
        row, col, _ = method.act(obs, explore=training).pixel
        assert (row, col) == ((60, 150) if explore == "parts" else (200, 20))
    if explore == "parts":  # that grasp failed on an unchanged scene: another cell of the part, not the tray
        row, col, _ = method.act(obs).pixel
        assert obs.depth[row, col] > 0.003 and max(abs(row - 60), abs(col - 150)) > method.memory.radius


def test_the_part_rule_leaves_the_map_whole_on_an_empty_tray():
    method = method_spec("fagl").make(seed=0, config=method_spec("fagl").make_config(net="lite", explore="parts"))
    method.affordance = _OffPart(method.affordance)
    empty = Observation(np.full((224, 224, 3), 30, np.uint8), np.zeros((224, 224), np.float32))
    assert method.act(empty).pixel[:2] == (200, 20)


def test_fcgqcnn_greedy_grasps_land_on_parts_as_gqcnn_masks_to_the_segmask():
    method = make_method("fcgqcnn", MethodContext(seed=0))
    obs = depth_only(scene_obs())
    logits, cells, depths = method.quality(obs)
    on_part = obs.depth[cells[..., 0].clip(0, 223), cells[..., 1].clip(0, 223)] > 0.003
    inside = ((cells >= 0) & (cells < 224)).all(-1)
    tray, part = np.argwhere(inside & ~on_part)[0], np.argwhere(on_part)[0]
    forced = np.zeros_like(logits)
    forced[tray[0], :, tray[1], tray[2]] = 10.0  # the best grasp is on the tray ...
    forced[part[0], :, part[1], part[2]] = 1.0  # ... the best on the part is this one
    method.quality = lambda _: (forced, cells, depths)
    assert method.act(obs).pixel[:2] == tuple(cells[tuple(part)])
