"""`fagl-bench plot`: which figures to draw from what is stored (Fig. 5's grasp is executed by fagl_bench/fig5.py)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from fagl_bench.errors import FaglError
from fagl_bench.protocol.store import writable_folder
from fagl_bench.report import figures
from fagl_bench.report.labels import object_set_name
from fagl_bench.report.outputs import training_logs
from fagl_bench.report.tables import stored_rows, summarize

KINDS = ("bars", "fig5", "deg", "curves")


@dataclass(frozen=True)
class Figure:
    path: Path
    note: str | None = None  # a figure that measures something says so in one line


def make_plots(
    kind: str, results: Path, out: Path, objects: str = "seen", fig5: Callable[[Path], Path] | None = None
) -> list[Figure]:
    """The figures of `kind` (or all of them); `fig5(out)` executes the grasp Fig. 5 draws and
    writes the figure into `out` (fagl_bench/fig5.py), so nothing here runs the simulator."""
    if kind not in (*KINDS, "all"):
        raise FaglError(f"unknown --kind '{kind}': choose {', '.join(KINDS)} or all")
    chosen = KINDS if kind == "all" else (kind,)
    writable_folder(out)
    rows = stored_rows(results) if {"bars", "deg"} & set(chosen) else None
    name = object_set_name(objects)
    written = []
    if "bars" in chosen:
        written.append(Figure(figures.metric_bars(summarize(rows, name), out / f"metrics_{name}.png")))
    if "deg" in chosen:
        written.append(deg_figure(rows[rows["objects"] == name], out / f"deg_validation_{name}.png"))
    if "curves" in chosen:
        written += [Figure(path) for path in figures.learning_curves(training_logs(results), out)]
    if "fig5" in chosen:
        written.append(Figure(fig5(out)))
    return written


def deg_figure(rows, path: Path) -> Figure:
    """The DEG validation figure, and the normalization that tracks the truth best in one line."""
    from fagl_bench.report.deg_check import validate

    best, successes = validate(rows, path)
    return Figure(path, f"DEG validation over {successes} successes: {best} tracks the truth best")
