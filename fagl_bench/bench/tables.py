"""Tables I / II from stored rows: GSR, AADG, F and AADG|g=1 per method and scenario."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from fagl_bench.metrics import aadg, aadg_success, f_score, gsr
from fagl_bench.sim.scenes import SCENARIOS

METHOD_ORDER = ("vgl", "fcgqcnn", "ain", "aspn", "fagl", "random", "oracle")  # the paper's rows, then references
METRICS = ("GSR", "AADG", "F", "AADG|g=1", "n")


@dataclass(frozen=True)
class SummaryTable:
    """Metrics per (method, scenario): `cells[(method, scenario)] = {metric: value}`."""

    objects: str
    deg_norms: tuple[str, ...]
    methods: tuple[str, ...]
    scenarios: tuple[str, ...]
    cells: dict[tuple[str, str], dict[str, float]]
    alpha: float


def summarize(rows: pd.DataFrame, objects: str = "seen", alpha: float = 0.5) -> SummaryTable:
    chosen = rows[rows["objects"] == objects] if len(rows) else rows
    cells: dict[tuple[str, str], dict[str, float]] = {}
    key = "label" if "label" in chosen else "method"
    for (method, scenario), group in chosen.groupby([key, "scenario"]) if len(chosen) else []:
        g, a = group["g"].to_numpy(bool), group["adg"].to_numpy(float)
        gsr_v, aadg_v = gsr(g), aadg(g, a)
        cells[(method, scenario)] = {
            "GSR": gsr_v,
            "AADG": aadg_v,
            "F": f_score(gsr_v, aadg_v, alpha),
            "AADG|g=1": aadg_success(g, a),
            "n": float(len(group)),
        }
    present = {m for m, _ in cells}
    methods = tuple(sorted(present, key=lambda m: (_rank(m), m)))
    scenarios = tuple(s for s in SCENARIOS if any(sc == s for _, sc in cells))
    norms = tuple(sorted(chosen["deg_norm"].unique())) if len(chosen) else ()
    return SummaryTable(objects, norms, methods, scenarios, cells, alpha)


def _rank(label: str) -> int:
    """Position of a method (or a learned method's label, 'fagl-lite-quick-d1') in the paper's order."""
    name = label.split("-")[0]
    return METHOD_ORDER.index(name) if name in METHOD_ORDER else len(METHOD_ORDER)


def to_markdown(table: SummaryTable) -> str:
    header = "| method | " + " | ".join(f"{s} {m}" for s in table.scenarios for m in METRICS[:4]) + " |"
    rule = "|---|" + "---:|" * (4 * len(table.scenarios))
    lines = [header, rule]
    for method in table.methods:
        cells = []
        for s in table.scenarios:
            values = table.cells.get((method, s))
            cells += [format_cell(values, m) for m in METRICS[:4]]
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def to_csv(table: SummaryTable) -> str:
    records = []
    for (method, scenario), values in sorted(table.cells.items()):
        records.append(
            {
                "objects": table.objects,
                "method": method,
                "scenario": scenario,
                "deg_norm": "/".join(table.deg_norms),
                **values,
            }
        )
    return pd.DataFrame(records).to_csv(index=False)


def format_cell(values: dict | None, metric: str) -> str:
    if not values or pd.isna(values.get(metric, float("nan"))):
        return "-"
    return f"{values[metric]:.2f}"
