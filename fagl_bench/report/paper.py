"""The paper's Tables I-III (Section V), to print beside the measured values (`table --paper`).

The numbers are data, in `paper_tables.csv` beside this module (table, method, scenario, GSR,
AADG, F, as printed in the paper): the harness names no method, and a reader checks them against
the paper in one file.
"""

from __future__ import annotations

import csv
from pathlib import Path

_CELLS = Path(__file__).with_name("paper_tables.csv")
_METRICS = ("GSR", "AADG", "F")


def _tables() -> dict[str, dict[tuple[str, str], dict[str, float]]]:
    out: dict[str, dict] = {}
    with open(_CELLS, newline="") as file:
        for row in csv.DictReader(file):
            out.setdefault(row["table"], {})[(row["method"], row["scenario"])] = {m: float(row[m]) for m in _METRICS}
    return out


_TABLES = _tables()
TABLE_I = _TABLES["I"]  # seen workpieces
TABLE_II = _TABLES["II"]  # unseen workpieces
TABLE_III = _TABLES["III"]  # FAGL trained under C scaled by delta, evaluated under C (seen workpieces)
# The order of a table's rows: the paper's (Table I's), then the references (the floor and the ceiling).
PAPER_METHODS = tuple(dict.fromkeys(method for method, _ in TABLE_I))
ROW_ORDER = (*PAPER_METHODS, "random", "oracle")


def paper_cells(objects: str, ablation: bool = False) -> dict[tuple[str, str], dict[str, float]]:
    """The paper's cells for an object set (Table I or II), or Table III."""
    if ablation:
        return TABLE_III
    return {"seen": TABLE_I, "unseen": TABLE_II}.get(objects, {})
