"""What a run is: the configuration of one training (`TrainConfig`) and of one evaluation
(`EvalConfig`), and what they share (`MethodRun`). Built at the door from the command line and
validated once there; everything below reads them and never builds one by name again.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

from fagl_bench import knobs
from fagl_bench.config import RssConfig
from fagl_bench.errors import FaglError
from fagl_bench.methods import MethodSpec
from fagl_bench.names import BUILTIN_SETS, SUBJECT, check_noise
from fagl_bench.norms import DEFAULT_DEG_NORM, DEG_NORMS
from fagl_bench.protocol.profiles import (
    EPSILON_DECAY,
    PROFILES,
    STAGES,
    Stage,
    check_explore,
    check_net,
    check_profile,
    check_success,
    protocol_fields,
)
from fagl_bench.quality import FeedbackConfig
from fagl_bench.registry import method_spec
from fagl_bench.scenario import load_scenario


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
        return knobs.suffix(overrides, [v.field for v in self.spec.variants], sep)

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
    method: str = SUBJECT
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


@dataclass(frozen=True)
class EvalConfig(MethodRun):
    method: str
    scenario: str
    objects: str = "seen"
    attempts: int = 30
    seed: int = 0
    deg_norm: str = DEFAULT_DEG_NORM
    fit_gripper: bool = False
    profile: str = "quick"  # learned methods: the training profile of the checkpoint evaluated
    net: str = "lite"
    explore: str = "parts"  # learned methods that explore: where their grasps land (docs/design.md#grasp-space)
    overrides: knobs.Overrides = ()  # learned methods: their config fields set away from the defaults
    success: str = "strict"  # the success rule of the rows, and of the training they evaluate
    camera_noise: str = "none"  # the depth noise of the camera the rows are measured through
    train_noise: str = "none"  # learned methods: the camera noise of the training evaluated
    train_success: str = ""  # learned methods: the success rule of the training evaluated ('': `success`)
    spec: MethodSpec | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        user = Path(self.objects).expanduser()
        if self.objects not in BUILTIN_SETS and user.exists():  # a user's set: rows keep its whole path
            object.__setattr__(self, "objects", str(user.resolve()))

    def check(self) -> None:
        load_scenario(self.scenario)
        if self.attempts <= 0:
            raise FaglError(f"--attempts must be a positive number, got {self.attempts}")
        if self.seed < 0:
            raise FaglError(f"--seed must not be negative, got {self.seed}")
        if self.deg_norm not in DEG_NORMS:
            raise FaglError(f"unknown --deg-norm '{self.deg_norm}': choose {', '.join(DEG_NORMS)}")
        check_noise(self.train_noise)
        if self.train_noise != "none" and not self.learned:
            raise FaglError(f"'{self.method}' does not learn: --train-noise names a learned method's training")
        if self.train_success:
            check_success(self.train_success)
            if not self.learned:
                raise FaglError(f"'{self.method}' does not learn: --train-success names a learned method's training")
        self.check_method()

    @property
    def trained_noise(self) -> str:
        return self.train_noise

    @property
    def trained_success(self) -> str:
        """The success rule that labelled the evaluated training's samples."""
        return self.train_success or self.success

    @property
    def label(self) -> str:
        """The method as tables name it (its training's label), `^` the evaluation's success rule
        when the training had another, and `@` the camera noise of the evaluation (if any)."""
        camera = "" if self.camera_noise == "none" else f"@{self.camera_noise}"
        if self.trained_success == self.success:
            return f"{super().label}{camera}"
        trained = MethodRun.label.fget(replace(self, success=self.trained_success, train_success=""))
        return f"{trained}^{self.success}{camera}"

    @property
    def run_id(self) -> str:
        objects = Path(self.objects).name if "/" in self.objects else self.objects  # as tables name a set
        return f"{self.label}__{self.scenario}__{objects}__seed{self.seed}__{self.deg_norm}"

    @property
    def labels(self) -> FeedbackConfig:
        """How the rows are labelled: the base tolerance C, whatever C a method trained under."""
        return FeedbackConfig(deg_norm=self.deg_norm)

    def train_config(self) -> TrainConfig:
        c = self
        return TrainConfig(
            c.method, c.profile, net=c.net, seed=c.seed, explore=c.explore, overrides=c.overrides,
            success=c.trained_success, camera_noise=c.train_noise, spec=c.spec,
        )  # fmt: skip
