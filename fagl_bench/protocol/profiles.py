"""Training profiles and the configuration of one training run (docs/design.md#training-protocol).

A profile is a list of stages (object set, scenario, grasps): `paper` is 2500 grasps on blocks
then 500 on seen workpieces; `quick` a budget that finishes in about 10 minutes on 2 cores;
`smoke` one that finishes in under a minute (for tests). Training scenes are fresh draws from
training seeds, below the test seeds, so training and evaluation never share a scene.
"""

from __future__ import annotations

from dataclasses import dataclass

from fagl_bench.config import TEST_SEED_BASE
from fagl_bench.errors import FaglError
from fagl_bench.methods import NETS, MethodSpec
from fagl_bench.names import SCENARIOS, SUCCESS_RULES


@dataclass(frozen=True)
class Stage:
    objects: str
    scenario: str  # a scenario name, or "mixed": single, scattered and cluttered scenes in turn
    grasps: int

    def scenario_of(self, scene_index: int) -> str:
        """The scenario of the stage's training scene `scene_index`."""
        return SCENARIOS[scene_index % len(SCENARIOS)] if self.scenario == "mixed" else self.scenario


PROFILES: dict[str, tuple[Stage, ...]] = {
    "smoke": (Stage("blocks", "mixed", 24), Stage("seen", "mixed", 16)),
    "quick": (Stage("blocks", "mixed", 500), Stage("seen", "mixed", 400)),
    "paper": (Stage("blocks", "mixed", 2500), Stage("seen", "mixed", 500)),
}
STAGES = ("blocks", "seen")
# Where the grasps of the methods that explore land (docs/design.md#exploration-on-parts and
# docs/design.md#grasp-space): on the cells that show a part (the default: exploration uniform over
# them, the greedy argmax restricted to them), or anywhere in the workspace (the paper's wording).
EXPLORE = ("parts", "workspace")
# The config fields the harness sets itself from the protocol, with the option that sets them:
# --set refuses them (a run's label names the net, profile and grasp space). The last two only for
# a method that explores (MethodSpec.explores): the others keep their own.
PROTOCOL_FIELDS = {
    "net": "--net",
    "epsilon_decay": "--profile (its exploration schedule)",
    "grasp_on_parts": "--explore",
}
# The exploration schedule max(0.5 * decay^t, 0.1) of the methods that explore, per profile: the
# paper's 0.9998 over 3000 grasps; a short budget reaches the 0.1 floor within its first 60 %
# instead of spending half of it on random grasps (docs/design.md#exploration-schedule).
EPSILON_DECAY = {"smoke": 0.9998, "quick": 0.997, "paper": 0.9998}


def training_scene_seed(seed: int, index: int) -> int:
    """The scene seed of training scene `index` of training seed `seed` (below the test seeds)."""
    return (seed * 100_003 + index) % TEST_SEED_BASE


def check_profile(profile: str) -> None:
    if profile not in PROFILES:
        raise FaglError(f"unknown --profile '{profile}': choose {', '.join(PROFILES)}")


def check_net(net: str) -> None:
    if net not in NETS:
        raise FaglError(f"unknown --net '{net}': choose {' or '.join(NETS)}")


def check_explore(explore: str, spec: MethodSpec | None = None) -> None:
    if explore not in EXPLORE:
        raise FaglError(f"unknown --explore '{explore}': choose {' or '.join(EXPLORE)}")
    if spec is not None and explore != "parts" and not spec.explores:
        raise FaglError(
            f"'{spec.name}' samples its own training grasps (it does not explore); --explore does not apply"
        )


def check_success(rule: str) -> None:
    if rule not in SUCCESS_RULES:
        raise FaglError(f"unknown --success '{rule}': choose {' or '.join(SUCCESS_RULES)}")


def protocol_fields(spec: MethodSpec) -> dict[str, str]:
    """The fields of this method's config the harness sets, with the option that sets each."""
    return {k: v for k, v in PROTOCOL_FIELDS.items() if k == "net" or spec.explores}
