"""A method's hyperparameters as data: the fields of its config dataclass, set by name.

`--set FIELD=VALUE` names a field of the method's config (a nested dataclass field by a dotted
path, `dqn.lr`), and the text is parsed by the field's type annotation (bool, int, float, str,
a `Literal` of choices, an optional, a tuple of numbers). A run's overrides are kept canonical:
typed, sorted by field, and only those away from the default, so a value set to its default
names the same run as no value at all. Hydra-style `key=value` checked against a typed schema,
as CleanRL's `tyro.cli(Args)` reads its dataclass (docs/design.md#plugins-and-knobs).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
import types
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from fagl_bench.errors import FaglError

Overrides = tuple[tuple[str, object], ...]  # ((field path, typed value), ...), sorted, none at its default
ID_SAFE = re.compile(r"^[A-Za-z0-9.,+-]*$")
MAX_READABLE = 40  # characters of overrides a run id spells out; longer ones end in a short hash


@dataclass(frozen=True)
class Knob:
    """One settable field: its dotted path, its type annotation and its default."""

    path: str
    type: object
    default: object

    @property
    def type_name(self) -> str:
        return type_name(self.type)


def knobs(config_class: type) -> dict[str, Knob]:
    """Every settable field of a config dataclass, nested dataclasses flattened to dotted paths."""
    out: dict[str, Knob] = {}
    hints = typing.get_type_hints(config_class)
    for f in dataclasses.fields(config_class):
        if f.default is not dataclasses.MISSING:
            value = f.default
        elif f.default_factory is not dataclasses.MISSING:
            value = f.default_factory()
        else:  # a field without a default: required, so always given (settable all the same)
            value = dataclasses.MISSING
        if dataclasses.is_dataclass(value):
            for path, knob in knobs(type(value)).items():
                out[f"{f.name}.{path}"] = knob
        else:
            out[f.name] = Knob(f.name, hints[f.name], value)
    return out


def type_name(tp) -> str:
    if typing.get_origin(tp) is typing.Literal:
        return "|".join(str(c) for c in typing.get_args(tp))
    if _optional_of(tp) is not None:
        return f"{type_name(_optional_of(tp))} or none"
    if typing.get_origin(tp) is tuple:
        return f"{type_name(typing.get_args(tp)[0])},..."
    return getattr(tp, "__name__", str(tp))


def choices(config_class: type, path: str) -> tuple:
    """The values a `Literal` field takes, its default first (an ablation's grid over it)."""
    knob = knobs(config_class)[path]
    if typing.get_origin(knob.type) is not typing.Literal:
        raise FaglError(f"field '{path}' is not a choice of named values")
    values = typing.get_args(knob.type)
    return (knob.default, *(v for v in values if v != knob.default))


def parse_assignments(items: Iterable[str], option: str = "--set") -> dict[str, str]:
    """'FIELD=VALUE' texts as {field: text}; a malformed one or a field given twice is refused."""
    out: dict[str, str] = {}
    for item in items:
        path, sep, text = item.partition("=")
        path = path.strip()
        if not sep or not path:
            raise FaglError(f"{option} takes FIELD=VALUE, got '{item}'")
        if path in out:
            raise FaglError(f"{option} sets '{path}' twice")
        out[path] = text.strip()
    return out


def resolve(
    method: str, config_class: type | None, overrides: Mapping[str, object] | Overrides, reserved: Mapping[str, str]
) -> Overrides:
    """Check overrides against a method's config class and return them canonical; texts are
    parsed by the field's type, typed values checked against it. `reserved` names the fields the
    harness sets itself, with the option that sets them."""
    items = dict(overrides)
    if not items:
        return ()
    if config_class is None:
        raise FaglError(f"'{method}' does not learn; it has no config fields to set")
    known = knobs(config_class)
    out = []
    for path, value in items.items():
        if path in reserved:
            raise FaglError(f"'{path}' is set by {reserved[path]}, not by --set")
        if path not in known:
            fields = ", ".join(p for p in known if p not in reserved)
            raise FaglError(f"'{method}' has no field '{path}'; its fields: {fields}")
        knob = known[path]
        typed = parse(value, knob.type, path) if isinstance(value, str) else check(value, knob.type, path)
        if typed != knob.default:
            out.append((path, typed))
    return tuple(sorted(out))


def parse(text: str, tp, path: str = "value"):
    """A text as a value of the type annotation `tp`; a text it cannot be is one clear error."""
    inner = _optional_of(tp)
    if inner is not None:
        return None if text.lower() in ("none", "null", "") else parse(text, inner, path)
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        for choice in typing.get_args(tp):
            if text == str(choice):
                return choice
        raise _bad(path, text, type_name(tp))
    if origin is tuple:
        element = typing.get_args(tp)[0]
        return tuple(parse(part, element, path) for part in text.split(",") if part.strip())
    if tp is bool:
        lowered = text.lower()
        if lowered in ("true", "1", "yes", "on"):
            return True
        if lowered in ("false", "0", "no", "off"):
            return False
        raise _bad(path, text, "bool (true or false)")
    if tp is int:
        try:
            return int(text)
        except ValueError:
            raise _bad(path, text, "int") from None
    if tp is float:
        try:
            value = float(text)
        except ValueError:
            raise _bad(path, text, "float") from None
        if not math.isfinite(value):
            raise _bad(path, text, "finite float")
        return value
    if tp is str:
        return text
    raise FaglError(f"field '{path}' has a type --set cannot parse ({type_name(tp)})")


def check(value, tp, path: str = "value"):
    """A typed value checked against `tp` (an int is a float where a float is asked for)."""
    inner = _optional_of(tp)
    if inner is not None:
        return None if value is None else check(value, inner, path)
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        if value in typing.get_args(tp):
            return value
        raise _bad(path, value, type_name(tp))
    if origin is tuple:
        element = typing.get_args(tp)[0]
        if not isinstance(value, (tuple, list)):
            raise _bad(path, value, type_name(tp))
        return tuple(check(v, element, path) for v in value)
    if tp is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise _bad(path, value, "finite float")
        return float(value)
    if isinstance(tp, type) and isinstance(value, tp) and not (tp is int and isinstance(value, bool)):
        return value
    raise _bad(path, value, type_name(tp))


def apply(config, overrides: Overrides):
    """The config with the overrides set (nested dataclasses replaced along the dotted path)."""
    for path, value in overrides:
        config = _set(config, path.split("."), value)
    return config


def suffix(overrides: Overrides, tags: Iterable[str], sep: str) -> str:
    """How a run's overrides name it: a tagged field by its value alone (FAGL's components, as run
    ids have named them since 0.4), in the tags' order, then every other as `field=value`; a
    long or unsafe remainder as its first fields and a short hash."""
    given = dict(overrides)
    tags = [t for t in tags if t in given]
    named = "".join(sep + format_value(given[t]) for t in tags)
    rest = [f"{path}={format_value(value)}" for path, value in overrides if path not in tags]
    text = sep.join(rest)
    if not rest:
        return named
    if len(text) > MAX_READABLE or not all(ID_SAFE.match(format_value(v)) for p, v in overrides if p not in tags):
        digest = hashlib.sha1(repr([(p, v) for p, v in overrides if p not in tags]).encode()).hexdigest()[:8]
        text = "set-" + digest
    return named + sep + text


def format_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):  # short where that is exact, every digit where it is not
        return f"{value:g}" if float(f"{value:g}") == value else repr(value)
    if isinstance(value, tuple):
        return ",".join(format_value(v) for v in value)
    return str(value)


def _set(config, names: list[str], value):
    head, rest = names[0], names[1:]
    inner = value if not rest else _set(getattr(config, head), rest, value)
    return dataclasses.replace(config, **{head: inner})


def _optional_of(tp):
    """X for `X | None` / `Optional[X]`, else None."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(tp)) == 2:
            return args[0]
    return None


def _bad(path: str, value, expected: str) -> FaglError:
    return FaglError(f"--set {path}={value}: expected {expected}")
