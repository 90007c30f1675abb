"""Training profiles and the configuration of one training run (docs/design.md 4.3).

A profile is a list of stages (object set, scenario, grasps): `paper` is 2500 grasps on blocks
then 500 on seen workpieces; `quick` a budget that finishes in about 10 minutes on 2 cores;
`smoke` one that finishes in under a minute (for tests). Training scenes are fresh draws from
training seeds, below the test seeds, so training and evaluation never share a scene.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from fagl_bench import knobs
from fagl_bench.config import TEST_SEED_BASE
from fagl_bench.errors import FaglError
from fagl_bench.methods import NETS, MethodSpec
from fagl_bench.registry import method_spec
from fagl_bench.sim.noise import check_noise
from fagl_bench.sim.rss import SUCCESS_RULES, RssConfig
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


class MethodRun:
    """What a training and an evaluation share: the method resolved once, when the config is
    made (`method` a registered name or `module:attr`; `spec` the MethodSpec itself, which the
    harness passes on so nothing below looks a name up again), and its config fields set away
    from their defaults (`overrides`, canonical: see `knobs.resolve`)."""

    method: str
    net: str
    profile: str
    explore: str
    overrides: knobs.Overrides
    success: str
    camera_noise: str  # the depth noise of the camera this run's frames come from (sim/noise.py)
    spec: MethodSpec | None

    def __post_init__(self) -> None:
        given = self.spec
        spec = given if given is not None and self.method in (given.name, given.origin) else method_spec(self.method)
        overrides = knobs.resolve(spec.name, spec.config_class, self.overrides, protocol_fields(spec))
        object.__setattr__(self, "spec", spec)
        object.__setattr__(self, "method", spec.name)
        object.__setattr__(self, "overrides", overrides)

    @property
    def learned(self) -> bool:
        return self.spec.learned

    @cached_property
    def method_config(self):
        """The method's config instance: its net, the profile's exploration schedule, its grasp
        space and the overrides (a learned method only)."""
        spec = self.spec
        return spec.make_config(self.net, EPSILON_DECAY.get(self.profile), self.explore, self.overrides)

    @property
    def delta(self) -> float:
        """The scale of the destruction tolerance its samples were labelled under (1: none)."""
        return float(self.method_config.delta) if self.spec.tolerance else 1.0

    def suffix(self, sep: str) -> str:
        """'' at every default; else the fields set, as run ids and labels name them."""
        overrides = tuple((p, v) for p, v in self.overrides if not (self.spec.tolerance and p == "delta"))
        return knobs.suffix(overrides, [name for name, _column in self.spec.tags], sep)

    def rule(self, sep: str) -> str:
        """'' under the strict success rule (the default); else the rule's name after `sep`."""
        return "" if self.success == "strict" else f"{sep}{self.success}"

    @property
    def trained_noise(self) -> str:
        """The camera noise a learned method's samples were seen through (a training's own)."""
        return self.camera_noise

    def noise(self, sep: str) -> str:
        """'' for a method trained with a perfect camera (the default); else its noise after `sep`."""
        return "" if not self.learned or self.trained_noise == "none" else f"{sep}{self.trained_noise}"

    @property
    def rss(self) -> RssConfig:
        """How the restorative manipulation scores its grasps for this run (its success rule)."""
        return RssConfig(success=self.success)

    @property
    def label(self) -> str:
        """The method as it appears in tables: learned ones carry their net, profile, delta, the
        fields set and the camera noise they trained under; any method its success rule when
        that is not strict."""
        if not self.learned:
            return f"{self.method}{self.rule('-')}"
        workspace = "-workspace" if self.explore == "workspace" else ""  # the default, parts, is unmarked
        trained = f"{self.suffix('-')}{self.noise('-')}{self.rule('-')}"
        return f"{self.method}-{self.net}-{self.profile}-d{self.delta:g}{workspace}{trained}"

    def validate(self) -> None:
        """Refuse bad settings (a FaglError naming the option); a config is immutable, so it is
        checked once, at the door, and the floors below that validate it again pay nothing."""
        if not self.__dict__.get("_valid"):
            self.check()
            self.__dict__["_valid"] = True

    def check(self) -> None:
        raise NotImplementedError

    def identity(self) -> dict:
        """The fields that make the run, as manifests and checkpoints store them (not the spec)."""
        return {f: getattr(self, f) for f in self.__dataclass_fields__ if f != "spec"}

    def check_method(self) -> None:
        check_success(self.success)
        check_noise(self.camera_noise)
        check_net(self.net)
        check_explore(self.explore, self.spec if self.learned else None)
        if self.learned:
            self.method_config  # noqa: B018 - built once here, so a value its config refuses is refused now


@dataclass(frozen=True)
class TrainConfig(MethodRun):
    method: str = "fagl"
    profile: str = "quick"
    stage: str | None = None  # train only this stage of the profile
    grasps: int | None = None  # override the stage budgets (with --stage: that stage's budget)
    net: str = "lite"
    seed: int = 0
    checkpoint_every: int = 50
    explore: str = "parts"
    overrides: knobs.Overrides = ()  # the method's config fields set away from their defaults
    success: str = "strict"  # the success rule that labels its samples (sim/rss.py)
    camera_noise: str = "none"  # the depth noise of the camera it trains through (sim/noise.py)
    spec: MethodSpec | None = field(default=None, compare=False, repr=False)

    def check(self) -> None:
        if not self.learned:
            raise FaglError(f"'{self.method}' does not learn; nothing to train")
        check_profile(self.profile)
        if self.stage is not None and self.stage not in STAGES:
            raise FaglError(f"unknown --stage '{self.stage}': choose {', '.join(STAGES)}")
        if self.grasps is not None and self.grasps <= 0:
            raise FaglError(f"--grasps must be a positive number, got {self.grasps}")
        self.check_method()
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
        explore = f"__{self.explore}" if self.spec.explores else ""
        budget = f"{self.profile}{stage}{grasps}"
        fields = f"{self.suffix('__')}{self.noise('__')}{self.rule('__')}"
        return f"{self.method}__{budget}__{self.net}__delta{self.delta:g}{explore}{fields}__seed{self.seed}"

    def build(self, world=None, device: str = "cpu"):
        """The method as this run trains it: its config for the net, profile and fields set; its
        networks on `device` (an execution setting, like the thread count: not part of the run)."""
        return self.spec.make(self.seed, self.method_config, world, device)
