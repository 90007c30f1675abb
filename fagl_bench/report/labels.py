"""How a table names a row and which table it belongs to: the label of a method as tabled (its
run's label without the evaluation noise, `@model` kept), its rank in the paper's order, the
paper's row it stands for, the camera noise it names, the success rule of its rows, and whether
rows are of the method as published (no variant switched: `MethodSpec.variants`).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from fagl_bench.names import NOISE_MODELS
from fagl_bench.norms import DEFAULT_DEG_NORM
from fagl_bench.registry import variant_defaults, variant_values
from fagl_bench.report.paper import ROW_ORDER


def table_label(rows: pd.DataFrame) -> pd.Series:
    """The row of a table each attempt belongs to: its label, with its DEG normalization beside it
    when that is not the default (ADG under two normalizations never pools into one cell)."""
    labels = rows["label"] if "label" in rows else rows["method"]
    if "deg_norm" not in rows:
        return labels
    other = rows["deg_norm"].fillna(DEFAULT_DEG_NORM) != DEFAULT_DEG_NORM
    return labels.where(~other, labels + " (" + rows["deg_norm"].astype(str) + ")")


def row_rules(rows: pd.DataFrame) -> pd.Series:
    """The rule that set each row's g (docs/design.md#success-rules); rows stored before the column read 'strict'."""
    return rows["success_rule"].fillna("strict") if "success_rule" in rows else pd.Series("strict", index=rows.index)


def success_rule(rows: pd.DataFrame) -> str:
    """The rule of a cell's rows: one, since the rule is in the label a cell is keyed by."""
    return "/".join(sorted(row_rules(rows).unique()))


def published(rows: pd.DataFrame) -> pd.Series:
    """Rows of no component ablation (docs/design.md#fagl-components): what Tables I-III and the verdict read."""
    switched = pd.Series(False, index=rows.index)
    for method, defaults in variant_defaults().items():
        mine = rows["method"] == method
        for column, default in defaults.items():
            if column in rows:  # '' or missing: rows stored before the column, of the default
                value = rows[column]
                switched |= mine & value.notna() & (value != "") & (value != default)
    return ~switched


def method_rank(label: str) -> int:
    """Position of a method (or a learned method's label, 'fagl-lite-quick-d1') in the paper's order."""
    name = label.split("-")[0].split("@")[0]
    return ROW_ORDER.index(name) if name in ROW_ORDER else len(ROW_ORDER)


def paper_label(label: str) -> str | None:
    """The paper's Table I/II row a label stands for: 'fagl-lite-quick-d1' -> 'fagl'; None for a
    label trained under another tolerance ('fagl-lite-quick-d0.5' belongs to Table III)."""
    if "^" in label:  # a network scored under another success rule than it trained under
        return None
    parts = label.split(" (")[0].split("-")  # ' (union)': a row under another normalization
    if variant_values() & set(parts):  # a component ablation's row, or a control's (docs/design.md#fagl-components)
        return None
    if "set" in parts or any("=" in p for p in parts):  # fields set with --set (docs/design.md#plugins-and-knobs)
        return None
    if "@" in label or set(parts) & set(
        NOISE_MODELS
    ):  # a noisy camera, in training or evaluation (docs/design.md#camera-noise)
        return None
    tolerance = [p for p in parts[1:] if p.startswith("d") and p[1:2].isdigit()]
    if tolerance and tolerance[0] != "d1":
        return None
    return parts[0]


def noise_of(label: str) -> tuple[str, str]:
    """The camera noise a label names: (its training's, its evaluation's), '' for none (docs/design.md#camera-noise)."""
    base, _, camera = label.split(" (")[0].partition("@")
    return next((p for p in base.split("-")[1:] if p in NOISE_MODELS), ""), camera


def without_noise(label: str) -> str:
    """The label with its camera noise taken out: 'ain-lite-quick-d1-dex@dex' -> 'ain-lite-quick-d1'."""
    label, _, norm = label.partition(" (")
    base = label.partition("@")[0]
    clean = "-".join(p for i, p in enumerate(base.split("-")) if i == 0 or p not in NOISE_MODELS)
    return clean + (f" ({norm}" if norm else "")


def ablation_label(label: str) -> str:
    """The paper's Table III row of a FAGL label: 'fagl-lite-quick-d0.5' -> 'fagl-d0.5' (the
    fields after the tolerance, if any, kept: 'fagl-lite-quick-d1-dqn.lr=0.0003' -> 'fagl-d1-dqn.lr=0.0003')."""
    parts = label.split("-")
    at = next((i for i, p in enumerate(parts[1:], 1) if p.startswith("d") and p[1:2].isdigit()), len(parts) - 1)
    return "-".join([parts[0], *parts[at:]])


def object_set_name(objects: str) -> str:
    """How rows name an object set: a built-in set by name, a user's folder by its last part."""
    return Path(objects).name if "/" in objects else objects
