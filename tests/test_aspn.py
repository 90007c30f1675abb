import numpy as np
import torch

from baselines.aspn import AffordanceSpaceNet, AspnMethod
from fagl_bench.methods import MethodContext
from fagl_bench.registry import REGISTRY, make_method, method_spec
from fagl_bench.types import Observation
from tests.helpers import make_attempt


def test_one_forward_pass_scores_every_angle_from_color_alone():
    net = AffordanceSpaceNet().eval()
    color = torch.rand(1, 3, 224, 224)
    with torch.no_grad():
        logits = net(color)
        with_depth = net(color, torch.rand(1, 1, 224, 224))
    assert logits.shape == (1, 18, 224, 224)
    assert torch.equal(logits, with_depth)  # RGB only: depth changes nothing


def test_aspn_labels_are_binary_and_it_acts_by_argmax_over_the_part_cells():
    method = make_method("aspn", MethodContext(seed=2), method_spec("aspn").make_config())
    assert isinstance(method, AspnMethod) and method.dqn.config.loss == "mse"

    def attempt(g, p):
        return make_attempt(g, deg_union=p, pixel=(1, 2, 3), outcome="success" if g else "collision")

    assert method.label(attempt(True, 0.9)) == 1.0  # however destructive: no ADG in its feedback
    assert method.label(attempt(False, 0.0)) == 0.0
    # greedy: the best-scored (angle, cell) among the cells that show a part, set by hand here
    depth = np.zeros((224, 224), np.float32)
    depth[50:90, 50:90] = 0.02  # a part 20 mm high: its cells are the part cells (above 3 mm)
    obs = Observation(np.zeros((224, 224, 3), np.uint8), depth)
    q = np.zeros((18, 224, 224), np.float32)
    q[4, 10, 10] = 5.0  # the best score of all, on the empty tray: never taken
    q[7, 60, 70] = 3.0  # the best on the part
    q[2, 61, 70] = 2.9
    method.affordance = lambda _obs: q.copy()
    assert method.act(obs).pixel == (60, 70, 7)
    assert REGISTRY["aspn"].inputs == "RGB" and REGISTRY["aspn"].learned
