"""Resolved once, at the door: the command line's names and texts turned into run configurations.

A method name (or `module:attr`) becomes its MethodSpec here, `--set FIELD=VALUE` texts and the
shorthand `--delta` become the overrides of the method's config fields (its components and
controls are fields like any other: `--set inputs=rgb`), and the configurations made from them
are validated before anything is trained, drawn or written. Everything below receives these
objects and looks no name up again.
"""

from __future__ import annotations

from fagl_bench import knobs
from fagl_bench.errors import FaglError
from fagl_bench.names import check_seeds
from fagl_bench.protocol.runs import EvalConfig, TrainConfig
from fagl_bench.registry import method_spec


def overrides(sets: list[str], **shorthands) -> dict[str, object]:
    """`--set` texts as {field: text}, with the shorthand options that were given (not None)."""
    out: dict[str, object] = knobs.parse_assignments(sets)
    for name, value in shorthands.items():
        if value is None:
            continue
        if name in out:
            raise FaglError(f"--{name} and --set {name}=... both given; give one")
        out[name] = value
    return out


def evaluations(method: str, scenario: str, objects: str, attempts: int, seed: int, seeds: int, sets: dict,
                **options) -> list[EvalConfig]:  # fmt: skip
    """One evaluation per seed from `seed` on, validated; `options` are EvalConfig's protocol fields."""
    check_seeds(seeds)
    spec = method_spec(method)
    return [
        EvalConfig.of(spec.name, scenario, objects, attempts, k, overrides=sets, spec=spec, **options)
        for k in range(seed, seed + seeds)
    ]


def training(method: str, sets: dict, **options) -> TrainConfig:
    """The training run, validated (`TrainConfig.of` resolves the method); `options` are its protocol fields."""
    return TrainConfig.of(method, overrides=sets, **options)
