"""The methods by name: the built-ins, other packages' plugins, and `module:attr` (docs/design.md#plugins-and-knobs).

A package adds a method without touching this one in either of two ways, as Gymnasium and the
Python packaging guide's plugin pattern do:

- an entry point in the group `fagl_bench.methods` naming a `MethodSpec` (in its pyproject.toml:
  `[project.entry-points."fagl_bench.methods"] mine = "mypkg.method:SPEC"`), read once, when the
  registry is first used; `fagl-bench methods` lists it with the distribution it comes from;
- `--method mypkg.method:SPEC`, which imports the module and registers the spec it names.

A plugin that fails to import is one warning naming it, and the built-ins still work; a plugin
whose name is a built-in's is refused.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import replace

from fagl_bench.errors import FaglError, PluginWarning
from fagl_bench.methods import Cost, Method, MethodContext, MethodSpec, Variant, load_target

ENTRY_POINTS = "fagl_bench.methods"
NAME = re.compile(r"[A-Za-z0-9]+(_[A-Za-z0-9]+)*")
TARGET = re.compile(r"[\w.]+:\w+")
REGISTRY: dict[str, MethodSpec] = {}
BUILT_IN: set[str] = set()
_plugins_read = False


def register(spec: MethodSpec) -> MethodSpec:
    """Add a method to the registry."""
    if spec.name in REGISTRY:
        raise ValueError(f"a method named '{spec.name}' is already registered")
    REGISTRY[spec.name] = spec
    return spec


def _built_in(spec: MethodSpec) -> None:
    BUILT_IN.add(register(spec).name)


# Costs (methods.Cost): training seconds a grasp as the 0.5.0 quick study measured them (bf16 on an
# AMX CPU), float32_x from the float32 trainings of 2026-12-18 to 21 (docs/performance.md),
# decisions from the shipped quick rows' decide_s (float32, AVX2)


_built_in(
    MethodSpec(
        "random",
        "baselines.references:RandomMethod",
        "uniform over object pixels and the 18 angles (the floor)",
        "depth",
        "none",
    )
)
_built_in(
    MethodSpec(
        "fagl",
        "fagl_bench.fagl:FaglMethod",
        "RA-Net + ADG-augmented Double DQN + restorative sampling (this paper)",
        "RGB-D",
        "ADG-augmented (Eq. 9)",
        config="fagl_bench.fagl:FaglConfig",
        tolerance=True,
        explores=True,
        variants=(  # its components and a control (docs/design.md#fagl-components)
            Variant("inputs", "inputs", ("rgbd", "rgb")),  # RA-Net's depth encoder, or none
            Variant("feedback", "feedback_kind", ("adg", "binary")),  # Eq. 9, or success alone
            Variant("angles", "angles", ("channels", "turned")),  # 18 angle channels, or one on turned inputs
        ),
        study_variants=(
            (("delta", 0.5),),
            (("delta", 2.0),),  # Table III
            (("feedback", "binary"),),
            (("inputs", "rgb"),),
            (("inputs", "rgb"), ("feedback", "binary")),
            (("angles", "turned"),),
        ),
        cost=Cost(0.51, 0.87, 0.12, 2.4),
    )
)
_built_in(
    MethodSpec(
        "vgl",
        "baselines.vgl:VglMethod",
        "VPG grasping-only: twin dense trunks, 16 turned inputs, Huber + SGD",
        "RGB-D",
        "binary (success)",
        config="baselines.vgl:VglConfig",
        explores=True,
        cost=Cost(1.1, 1.05, 1.3, 1.2),
    )
)
_built_in(
    MethodSpec(
        "ain",
        "baselines.ain:AinMethod",
        "MetaGrasp AIN: 3-class per-pixel interpreter, 16 turned images, corrective labels",
        "RGB",
        "binary, corrective relabelling",
        config="baselines.ain:AinConfig",
        explores=True,
        cost=Cost(1.1, 1.1, 1.4, 2.3),
    )
)
_built_in(
    MethodSpec(
        "aspn",
        "baselines.aspn:AspnMethod",
        "ASPN-style: one pass from RGB to an affordance over (position, angle)",
        "RGB",
        "binary (success)",
        config="baselines.aspn:AspnConfig",
        explores=True,
        cost=Cost(0.43, 0.71, 0.06, 1.5),
    )
)
_built_in(
    MethodSpec(
        "fcgqcnn",
        "baselines.fcgqcnn:FcGqcnnMethod",
        "FC-GQ-CNN-style: depth minus grasp depth, 16 angles x 16 depths, stride 4",
        "depth",
        "analytic antipodal labels",
        config="baselines.fcgqcnn:FcGqcnnConfig",
        offline_data=True,
        cost=Cost(0.45, 0.5, 9.0, 1.3),
    )
)
_built_in(
    MethodSpec(
        "oracle",
        "baselines.references:OracleMethod",
        "analytic antipodal choice on the true geometry (the ceiling)",
        "simulator state",
        "none",
        privileged=True,
        cost=Cost(decide_s=0.4),
    )
)


def methods() -> dict[str, MethodSpec]:
    """Every registered method by name, the plugins read."""
    _read_plugins()
    return REGISTRY


def method_spec(name: str) -> MethodSpec:
    """The method a name means: a registered name, or `module:attr` naming a MethodSpec."""
    if ":" in name:
        return _from_target(name)
    registry = methods()
    if name not in registry:
        raise FaglError(f"unknown method '{name}': choose one of {', '.join(registry)}, or give module:attr")
    return registry[name]


def variant_columns() -> tuple[str, ...]:
    """The rows' variant columns: every built-in method's, in registration order (a row of a
    method without them holds ''), so the schema does not change with the plugins installed."""
    return tuple(dict.fromkeys(v.column for spec in REGISTRY.values() if spec.name in BUILT_IN for v in spec.variants))


def variant_defaults() -> dict[str, dict[str, str]]:
    """Per method (plugins included), each variant column and its value as the method is published."""
    return {name: {v.column: v.default for v in spec.variants} for name, spec in methods().items() if spec.variants}


def variant_values() -> set[str]:
    """Every value of a variant that is not the method as published (`rgb`, `binary`, `turned`):
    a label naming one is a component ablation's or a control's."""
    return {value for spec in methods().values() for v in spec.variants for value in v.choices[1:]}


def make_method(name: str, context: MethodContext, config: object | None = None) -> Method:
    """Build a method by name; only a privileged method keeps the world in its context."""
    return method_spec(name).build(context, config)


def forget_plugins() -> None:
    """Forget every method but the built-ins; the entry points are read again when next used (tests)."""
    global _plugins_read
    for name in [n for n in REGISTRY if n not in BUILT_IN]:
        del REGISTRY[name]
    _plugins_read = False


def read_plugins_again() -> None:
    """Forget the plugins read so far and read the entry points afresh (tests)."""
    forget_plugins()
    _read_plugins()


def _read_plugins() -> None:
    global _plugins_read
    if _plugins_read:
        return
    _plugins_read = True
    from importlib.metadata import entry_points

    for point in entry_points(group=ENTRY_POINTS):
        origin = point.dist.name if point.dist is not None else point.value
        what = f"method plugin '{point.name}' ({point.value}, from {origin})"
        try:
            spec = point.load()
        except Exception as exc:  # noqa: BLE001 - any failure of someone else's import is theirs
            warnings.warn(f"{what} failed to import: {type(exc).__name__}: {exc}", PluginWarning, stacklevel=2)
            continue
        problem = _refusal(spec, point.value)
        if problem is None and spec.name in REGISTRY:
            problem = f"its name '{spec.name}' is already registered"
        if problem is not None:
            warnings.warn(f"{what} is refused: {problem}", PluginWarning, stacklevel=2)
            continue
        register(replace(spec, origin=origin))


def _from_target(target: str) -> MethodSpec:
    try:
        spec = load_target(target)
    except FaglError as exc:
        raise FaglError(f"--method {exc}") from None
    problem = _refusal(spec, target)
    if problem is not None:
        raise FaglError(f"--method {target}: {problem}")
    known = methods().get(spec.name)
    if known is not None and known.target != spec.target:
        raise FaglError(f"--method {target}: its name '{spec.name}' is already registered ({known.origin})")
    if known is None:
        register(replace(spec, origin=target))
    return REGISTRY[spec.name]


def _refusal(spec, where: str) -> str | None:
    """Why a plugin's object cannot be registered, or None."""
    if not isinstance(spec, MethodSpec):
        return f"{where} is a {type(spec).__name__}, not a fagl_bench.methods.MethodSpec"
    if spec.name in BUILT_IN:
        return f"its name '{spec.name}' is a built-in method's"
    if not NAME.fullmatch(spec.name):  # labels and run ids join their parts with '-' and '__'
        return f"its name '{spec.name}' is not ASCII letters, digits and single '_'"
    for what, target in (("target", spec.target), ("config", spec.config)):
        if target is not None and not TARGET.fullmatch(target):
            return f"its {what} '{target}' is not of the form module:attr"
    return None


def resolve_methods(names: list[str]) -> list[MethodSpec]:
    """The methods these names mean, in registration order (built-ins first); none: the built-ins
    (the paper's study does not change with the plugins installed)."""
    specs = {spec.name: spec for spec in (method_spec(name) for name in names)}  # module:attr registers here
    order = list(methods())
    chosen = specs.values() if names else [spec for spec in methods().values() if spec.name in BUILT_IN]
    return sorted(chosen, key=lambda spec: order.index(spec.name))
