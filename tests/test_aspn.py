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


def test_aspn_labels_are_binary_and_it_acts_by_argmax():
    method = make_method("aspn", MethodContext(seed=2), method_spec("aspn").make_config())
    assert isinstance(method, AspnMethod) and method.dqn.config.loss == "mse"

    def attempt(g, p):
        return make_attempt(g, deg_union=p, pixel=(1, 2, 3), outcome="success" if g else "collision")

    assert method.label(attempt(True, 0.9)) == 1.0  # however destructive: no ADG in its feedback
    assert method.label(attempt(False, 0.0)) == 0.0
    rng = np.random.default_rng(0)
    obs = Observation(rng.integers(0, 255, (224, 224, 3), dtype=np.uint8), np.zeros((224, 224), np.float32))
    q = method.affordance(obs)
    grasp = method.act(obs)
    assert grasp.pixel == tuple(int(v) for v in np.unravel_index(np.argmax(q), q.shape)[1:]) + (
        int(np.unravel_index(np.argmax(q), q.shape)[0]),
    )
    assert REGISTRY["aspn"].inputs == "RGB" and REGISTRY["aspn"].learned
