"""The paper's Tables I-III (Section V), to print beside the measured values (`table --paper`)."""

from __future__ import annotations

# The paper's methods are named here, in its own tables: data, not dispatch.
# The order of a table's rows: the paper's, then the references (the floor and the ceiling).
ROW_ORDER = ("vgl", "fcgqcnn", "ain", "aspn", "fagl", "random", "oracle")
# The methods whose ADG per success (AADG / GSR) the DEG validation sets beside the measured ones.
ADG_PER_SUCCESS = ("fagl", "vgl")
# (method, scenario) -> (GSR, AADG, F), as printed
_SCENARIOS = ("single", "scattered", "cluttered")


def _rows(values: dict[str, tuple[float, ...]]) -> dict[tuple[str, str], dict[str, float]]:
    out = {}
    for method, numbers in values.items():
        for k, scenario in enumerate(_SCENARIOS):
            gsr, aadg, f = numbers[3 * k : 3 * k + 3]
            out[(method, scenario)] = {"GSR": gsr, "AADG": aadg, "F": f}
    return out


TABLE_I = _rows(  # seen workpieces
    {
        "vgl": (0.89, 0.48, 0.69, 0.85, 0.21, 0.53, 0.72, 0.09, 0.41),
        "fcgqcnn": (0.95, 0.88, 0.92, 0.88, 0.64, 0.76, 0.81, 0.37, 0.59),
        "ain": (0.91, 0.82, 0.87, 0.86, 0.48, 0.67, 0.79, 0.21, 0.50),
        "aspn": (0.94, 0.66, 0.80, 0.85, 0.37, 0.61, 0.77, 0.15, 0.46),
        "fagl": (0.93, 0.89, 0.91, 0.87, 0.66, 0.77, 0.82, 0.56, 0.69),
    }
)
TABLE_II = _rows(  # unseen workpieces
    {
        "vgl": (0.90, 0.38, 0.64, 0.78, 0.19, 0.49, 0.69, 0.09, 0.39),
        "fcgqcnn": (0.94, 0.78, 0.86, 0.83, 0.54, 0.69, 0.75, 0.39, 0.57),
        "ain": (0.93, 0.78, 0.86, 0.78, 0.51, 0.65, 0.74, 0.17, 0.46),
        "aspn": (0.91, 0.61, 0.76, 0.81, 0.32, 0.57, 0.69, 0.13, 0.41),
        "fagl": (0.93, 0.81, 0.87, 0.82, 0.62, 0.72, 0.78, 0.48, 0.63),
    }
)
TABLE_III = _rows(  # FAGL trained under C scaled by delta, evaluated under C (seen workpieces)
    {
        "fagl-d0.5": (0.93, 0.66, 0.80, 0.88, 0.35, 0.62, 0.84, 0.21, 0.53),
        "fagl-d1": (0.93, 0.89, 0.91, 0.87, 0.66, 0.77, 0.82, 0.56, 0.69),
        "fagl-d2": (0.91, 0.54, 0.73, 0.71, 0.44, 0.58, 0.75, 0.18, 0.47),
    }
)


def paper_cells(objects: str, ablation: bool = False) -> dict[tuple[str, str], dict[str, float]]:
    """The paper's cells for an object set (Table I or II), or Table III."""
    if ablation:
        return TABLE_III
    return {"seen": TABLE_I, "unseen": TABLE_II}.get(objects, {})
