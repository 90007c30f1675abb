"""What a run is: one training (`TrainConfig`), and one evaluation (`EvalConfig`) of a training.

An evaluation is composed of the training it evaluates (`EvalConfig.training`: the method, its
net, profile, fields set, success rule and camera) and what is its own (scenario, object set,
attempts, DEG normalization, its success rule and its camera); nothing is declared twice, and
`camera_noise` and `success` always mean the run's own. Both are made by `of(...)`, the door: a
method name (or `module:attr`) resolved once to its spec, the fields set made canonical, every
setting checked (a FaglError naming the option). A config that exists is valid; everything below
reads them and never builds one by name again.
"""

from __future__ import annotations

from dataclasses import dataclass, field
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


def _resolved(method: str, spec: MethodSpec | None) -> MethodSpec:
    """The method's spec: the one given when it is that method's, else looked up by name."""
    return spec if spec is not None and method in (spec.name, spec.origin) else method_spec(method)


@dataclass(frozen=True)
class TrainConfig:
    """One training: a learned method (`spec`, resolved), its net, profile and exploration, its
    config fields set away from their defaults (`overrides`, canonical: see `knobs.resolve`), the
    success rule that labels its samples and the camera noise it trains through. Made by `of`."""

    method: str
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

    @classmethod
    def of(cls, method: str = SUBJECT, profile: str = "quick", *, overrides=(), spec=None, **fields) -> TrainConfig:
        """The training of `method` (a name or `module:attr`), resolved and checked."""
        config = cls._part(method, profile, overrides, spec, **fields)
        config.check()
        return config

    @classmethod
    def _part(cls, method: str, profile: str, overrides, spec: MethodSpec | None, **fields) -> TrainConfig:
        """Resolved but unchecked: the method part of an evaluation (which may not learn)."""
        spec = _resolved(method, spec)
        canonical = knobs.resolve(spec.name, spec.config_class, overrides, protocol_fields(spec))
        return cls(spec.name, profile, overrides=canonical, spec=spec, **fields)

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

    def check_method(self) -> None:
        """What the method part of any run must satisfy, learned or not."""
        check_success(self.success)
        check_noise(self.camera_noise)
        check_net(self.net)
        check_explore(self.explore, self.spec if self.learned else None)
        if self.learned:
            self.method_config  # noqa: B018 - built once here, so a value its config refuses is refused now

    @property
    def learned(self) -> bool:
        return self.spec.learned

    @cached_property
    def method_config(self):
        """The method's config instance: its net, the profile's exploration schedule, its grasp
        space and the overrides (a learned method only)."""
        return self.spec.make_config(self.net, EPSILON_DECAY.get(self.profile), self.explore, self.overrides)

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

    def noise(self, sep: str) -> str:
        """'' for a method trained with a perfect camera (the default); else its noise after `sep`."""
        return "" if not self.learned or self.camera_noise == "none" else f"{sep}{self.camera_noise}"

    @property
    def rss(self) -> RssConfig:
        """How the restorative manipulation scores its grasps (its success rule)."""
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

    def identity(self) -> dict:
        """The fields that make the run, as manifests and checkpoints store them (not the spec)."""
        return {f: getattr(self, f) for f in self.__dataclass_fields__ if f != "spec"}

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


class _Trained:
    """An attribute of an evaluation that is its training's (`EvalConfig.training`), read through it."""

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, config, owner=None):
        return self if config is None else getattr(config.training, self.name)


@dataclass(frozen=True)
class EvalConfig:
    """One evaluation: of `training` (for a method that does not learn, its method and rule
    alone), on a scenario and object set, `attempts` attempts counted, DEG normalized by
    `deg_norm`, scored by its own success rule through its own camera. Made by `of`."""

    training: TrainConfig
    scenario: str
    objects: str = "seen"
    attempts: int = 30
    deg_norm: str = DEFAULT_DEG_NORM
    fit_gripper: bool = False
    success: str = "strict"  # the success rule of the rows
    camera_noise: str = "none"  # the depth noise of the camera the rows are measured through

    @classmethod
    def of(cls, method: str, scenario: str, objects: str = "seen", attempts: int = 30, seed: int = 0,
           deg_norm: str = DEFAULT_DEG_NORM, fit_gripper: bool = False, profile: str = "quick", net: str = "lite",
           explore: str = "parts", overrides=(), success: str = "strict", camera_noise: str = "none",
           train_noise: str = "none", train_success: str = "", spec: MethodSpec | None = None):  # fmt: skip
        """The evaluation, resolved and checked, from the command line's names (as `identity` stores
        them): `profile`, `net`, `explore` (docs/design.md#grasp-space), `overrides`, `train_noise`
        and `train_success` ('': `success`) name the training evaluated, as `seed` does."""
        trained = dict(net=net, seed=seed, explore=explore, success=train_success or success, camera_noise=train_noise)
        training = TrainConfig._part(method, profile, overrides, spec, **trained)
        user = Path(objects).expanduser()
        if objects not in BUILTIN_SETS and user.exists():  # a user's set: rows keep its whole path
            objects = str(user.resolve())
        config = cls(training, scenario, objects, attempts, deg_norm, fit_gripper, success, camera_noise)
        config.check(train_success)
        return config

    def but(self, **changes) -> EvalConfig:
        """This evaluation with some of `of`'s arguments changed, made and checked again."""
        return EvalConfig.of(**{**self.identity(), **changes}, spec=self.spec)

    def check(self, train_success: str = "") -> None:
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
        if train_success:
            check_success(train_success)
            if not self.learned:
                raise FaglError(f"'{self.method}' does not learn: --train-success names a learned method's training")
        check_success(self.success)
        check_noise(self.camera_noise)
        self.training.check_method()

    # --- the training's part, as the evaluation reads it -------------------------------------
    method = _Trained()
    spec = _Trained()
    learned = _Trained()
    seed = _Trained()  # the evaluation's seed set is its training's seed
    net = _Trained()
    profile = _Trained()
    explore = _Trained()
    overrides = _Trained()
    method_config = _Trained()
    delta = _Trained()

    @property
    def train_noise(self) -> str:
        """The camera noise of the training evaluated."""
        return self.training.camera_noise

    @property
    def trained_success(self) -> str:
        """The success rule that labelled the evaluated training's samples."""
        return self.training.success

    # --- what is the evaluation's own ---------------------------------------------------------

    @property
    def rss(self) -> RssConfig:
        """How the restorative manipulation scores this evaluation's grasps (its success rule)."""
        return RssConfig(success=self.success)

    @property
    def label(self) -> str:
        """The method as tables name it (its training's label), `^` the evaluation's success rule
        when the training had another, and `@` the camera noise of the evaluation (if any)."""
        camera = "" if self.camera_noise == "none" else f"@{self.camera_noise}"
        rule = "" if self.trained_success == self.success else f"^{self.success}"
        return f"{self.training.label}{rule}{camera}"

    @property
    def run_id(self) -> str:
        objects = Path(self.objects).name if "/" in self.objects else self.objects  # as tables name a set
        return f"{self.label}__{self.scenario}__{objects}__seed{self.seed}__{self.deg_norm}"

    @property
    def labels(self) -> FeedbackConfig:
        """How the rows are labelled: the base tolerance C, whatever C a method trained under."""
        return FeedbackConfig(deg_norm=self.deg_norm)

    def identity(self) -> dict:
        """The settings that make the run, as manifests store them: `of`'s arguments (not the spec)."""
        t = self.training
        return {
            "method": t.method, "scenario": self.scenario, "objects": self.objects, "attempts": self.attempts,
            "seed": t.seed, "deg_norm": self.deg_norm, "fit_gripper": self.fit_gripper, "profile": t.profile,
            "net": t.net, "explore": t.explore, "overrides": t.overrides, "success": self.success,
            "camera_noise": self.camera_noise, "train_noise": t.camera_noise,
            "train_success": "" if t.success == self.success else t.success,
        }  # fmt: skip
