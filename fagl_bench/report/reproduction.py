"""The reproduction table (`table --by reproduction`): every cell of the paper's Tables I and II
(GSR and AADG; single, scattered and cluttered; seen and unseen) beside the suite's figure for the
same method with its 95 % interval (report/stats.py), and whether the paper's number lies inside.

AADG is set beside the paper's on two scales: the suite's default DEG (the rows' `adg`) and Eq. 1
read literally, the changed cells over the whole heightmap (`deg_hw`; ADG = 1 - DEG, Eq. 2, and a
failed grasp counting 0 as always). Read it on the rows of a study at the paper's setting (its
budget and its rule); on other rows it says how far that setting is from the paper's.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from fagl_bench.names import SCENARIOS
from fagl_bench.report.labels import method_rank, paper_label, published, success_rule, table_label
from fagl_bench.report.paper import paper_cells
from fagl_bench.report.stats import Attempts, interval, pooled, scenes
from fagl_bench.report.tables import cell_strata, md

COLUMNS = ("GSR", "AADG", "AADG (Eq. 1)")


def literal(strata: list[Attempts], group: pd.DataFrame) -> list[Attempts]:
    """The same attempts with ADG read off Eq. 1 literally: 1 - deg_hw."""
    seeds = group["seed"].to_numpy()
    adg = 1.0 - group["deg_hw"].fillna(1.0).to_numpy(float)  # a row without it has no held ADG to count
    return [Attempts(s.g, adg[seeds == s.seed], s.scene, s.seed) for s in strata]


def reproduction(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per (object set, method of the paper's tables, scenario): the paper's GSR and AADG,
    the suite's with their intervals on both ADG scales, seeds, scenes and `inside` flags."""
    rows = rows[published(rows) & rows["objects"].isin(["seen", "unseen"])]
    rows = rows.assign(label=table_label(rows))
    out = []
    for (objects, label, scenario), group in rows.groupby(["objects", "label", "scenario"]):
        paper = paper_cells(objects).get((paper_label(label), scenario))
        if paper is None:  # a reference, a Table III delta, a component: not in the paper's Tables I-II
            continue
        strata = cell_strata(group)
        entry = {"objects": objects, "method": label, "scenario": scenario, "rule": success_rule(group)}
        entry.update({"seeds": len(strata), "scenes": scenes(strata), "n": len(group)})
        for column, metric, cells in (
            ("GSR", "GSR", strata),
            ("AADG", "AADG", strata),
            ("AADG (Eq. 1)", "AADG", literal(strata, group)),
        ):
            value, (lo, hi) = pooled(metric, cells), interval(metric, cells)
            said = paper[metric]
            entry.update({f"paper {column}": said, column: value, f"{column}_lo": lo, f"{column}_hi": hi})
            entry[f"{column} inside"] = bool(lo <= said <= hi)
        out.append(entry)
    table = pd.DataFrame(out)
    if table.empty:
        return table
    order = {s: k for k, s in enumerate(SCENARIOS)}
    keys = (table["objects"], table["method"].map(method_rank), table["method"], table["scenario"].map(order))
    return table.iloc[np.lexsort(keys[::-1])].reset_index(drop=True)


def to_markdown(table: pd.DataFrame) -> str:
    """The table as Markdown: 'paper / suite [95 %] in|out' per column."""
    if table.empty:
        return "(no rows of a method in the paper's Tables I and II)"
    head = "| objects | method | scenario | seeds | scenes | " + " | ".join(md(c) for c in COLUMNS) + " |"
    lines = [
        "paper / suite [95 %]: **in** when the paper's number lies inside the suite's interval",
        "",
        head,
        "|---|---|---|---|---|" + "---|" * len(COLUMNS),
    ]
    for _, r in table.iterrows():
        cells = [
            f"{r[f'paper {c}']:.2f} / {r[c]:.2f} [{r[f'{c}_lo']:.2f}, {r[f'{c}_hi']:.2f}] "
            + ("**in**" if r[f"{c} inside"] else "out")
            for c in COLUMNS
        ]
        key = f"| {r['objects']} | {r['method']} | {r['scenario']} | {r['seeds']} | {r['scenes']} | "
        lines.append(key + " | ".join(cells) + " |")
    return "\n".join(lines)
