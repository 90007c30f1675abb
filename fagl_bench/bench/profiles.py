"""Training profiles and the configuration of one training run (docs/design.md 4.3).

A profile is a list of stages (object set, scenario, grasps): `paper` is 2500 grasps on blocks
then 500 on seen workpieces; `quick` a budget that finishes in about 10 minutes on 2 cores;
`smoke` one that finishes in under a minute (for tests). Training scenes are fresh draws from
training seeds, below the test seeds, so training and evaluation never share a scene.
"""

from __future__ import annotations

from dataclasses import dataclass

from fagl_bench.config import TEST_SEED_BASE
from fagl_bench.errors import FaglError
from fagl_bench.methods import NETS, method_spec
from fagl_bench.sim.scenes import SCENARIOS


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
# Where the grasps of the methods that explore land (docs/design.md 7.7, 7.20): on the cells that
# show a part (the default: exploration uniform over them, the greedy argmax restricted to them),
# or anywhere in the workspace (the paper's wording).
EXPLORE = ("parts", "workspace")
INPUTS = ("rgbd", "rgb")  # FAGL's components (docs/design.md 7.19): RA-Net's inputs, ...
FEEDBACKS = ("adg", "binary")  # ... its samples' labels ...
ANGLES = ("channels", "turned")  # ... and its angle head; the first of each is FAGL as published
# The exploration schedule max(0.5 * decay^t, 0.1) of the methods that explore, per profile: the
# paper's 0.9998 over 3000 grasps; a short budget reaches the 0.1 floor within its first 60 %
# instead of spending half of it on random grasps (docs/design.md 7.6).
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


def check_explore(explore: str, method: str | None = None) -> None:
    if explore not in EXPLORE:
        raise FaglError(f"unknown --explore '{explore}': choose {' or '.join(EXPLORE)}")
    if method is not None and explore != "parts" and not method_spec(method).explores:
        raise FaglError(f"'{method}' samples its own training grasps (it does not explore); --explore does not apply")


def check_components(inputs: str, feedback: str, method: str | None = None, angles: str = ANGLES[0]) -> None:
    chosen = (("inputs", inputs, INPUTS), ("feedback", feedback, FEEDBACKS), ("angles", angles, ANGLES))
    for name, value, values in chosen:
        if value not in values:
            raise FaglError(f"unknown --{name} '{value}': choose {' or '.join(values)}")
    published = (inputs, feedback, angles) == (INPUTS[0], FEEDBACKS[0], ANGLES[0])
    if method is not None and not published and not method_spec(method).components:
        raise FaglError(f"--inputs, --feedback and --angles switch FAGL's components; '{method}' has none")


def components_suffix(inputs: str, feedback: str, sep: str, angles: str = ANGLES[0]) -> str:
    """'' for FAGL as published; else the switched components, as run ids and labels name them."""
    pairs = ((inputs, INPUTS[0]), (feedback, FEEDBACKS[0]), (angles, ANGLES[0]))
    return "".join(sep + value for value, default in pairs if value != default)


@dataclass(frozen=True)
class TrainConfig:
    method: str = "fagl"
    profile: str = "quick"
    stage: str | None = None  # train only this stage of the profile
    grasps: int | None = None  # override the stage budgets (with --stage: that stage's budget)
    delta: float = 1.0
    net: str = "lite"
    seed: int = 0
    checkpoint_every: int = 50
    explore: str = "parts"
    inputs: str = "rgbd"
    feedback: str = "adg"
    angles: str = "channels"

    def validate(self) -> None:
        spec = method_spec(self.method)
        if not spec.learned:
            raise FaglError(f"'{self.method}' does not learn; nothing to train")
        check_profile(self.profile)
        if self.stage is not None and self.stage not in STAGES:
            raise FaglError(f"unknown --stage '{self.stage}': choose {', '.join(STAGES)}")
        if self.grasps is not None and self.grasps <= 0:
            raise FaglError(f"--grasps must be a positive number, got {self.grasps}")
        if not self.delta > 0:
            raise FaglError(f"--delta must be a positive number, got {self.delta}")
        if self.delta != 1.0 and not spec.tolerance:
            raise FaglError(f"--delta scales a destruction tolerance; '{self.method}' has none")
        check_net(self.net)
        check_explore(self.explore, self.method)
        check_components(self.inputs, self.feedback, self.method, self.angles)
        if self.seed < 0:
            raise FaglError(f"--seed must not be negative, got {self.seed}")
        if self.checkpoint_every < 1:
            raise FaglError(f"--checkpoint-every must be at least 1, got {self.checkpoint_every}")

    @property
    def stages(self) -> tuple[Stage, ...]:
        stages = PROFILES[self.profile]
        if self.stage is not None:
            stages = tuple(s for s in stages if s.objects == self.stage)
        if self.grasps is not None:
            stages = tuple(Stage(s.objects, s.scenario, self.grasps) for s in stages)
        return stages

    @property
    def budget(self) -> int:
        return sum(s.grasps for s in self.stages)

    @property
    def run_id(self) -> str:
        stage = f"_{self.stage}" if self.stage else ""
        grasps = f"_{self.grasps}" if self.grasps else ""
        explore = f"__{self.explore}" if method_spec(self.method).explores else ""
        budget = f"{self.profile}{stage}{grasps}"
        parts = components_suffix(self.inputs, self.feedback, "__", self.angles)
        return f"{self.method}__{budget}__{self.net}__delta{self.delta:g}{explore}{parts}__seed{self.seed}"

    def build(self, world=None, device: str = "cpu"):
        """The method as this run trains it: its config for the net, delta and profile; its
        networks on `device` (an execution setting, like the thread count: not part of the run)."""
        spec = method_spec(self.method)
        config = spec.make_config(
            self.net, self.delta, EPSILON_DECAY[self.profile], self.explore, self.inputs, self.feedback, self.angles
        )
        return spec.make(self.seed, config, world, device)
