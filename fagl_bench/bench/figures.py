"""Figures (`fagl-bench plot`): metric bars with interval whiskers, the paper's Fig. 5 for any
method and scene, DEG against the true displacement, and learning curves side by side.

Every figure is drawn from stored rows, stored training logs, or (Fig. 5) one grasp executed
for the purpose in a fresh world; nothing is typed in.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from fagl_bench.bench.tables import SummaryTable


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def metric_bars(table: SummaryTable, path: Path) -> Path:
    """Grouped bars of GSR, AADG and F per scenario and method, whiskers at the 95 % interval."""
    plt = _pyplot()
    metrics = ("GSR", "AADG", "F")
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.8), dpi=110, sharey=True)
    width = 0.8 / max(len(table.methods), 1)
    x = np.arange(len(table.scenarios))
    for ax, metric in zip(np.atleast_1d(axes), metrics):
        for i, method in enumerate(table.methods):
            cells = [table.cells.get((method, s), {}) for s in table.scenarios]
            value = np.array([c.get(metric, np.nan) for c in cells])
            lo = np.array([c.get(f"{metric}_lo", np.nan) for c in cells])
            hi = np.array([c.get(f"{metric}_hi", np.nan) for c in cells])
            errors = np.vstack([value - lo, hi - value])
            ax.bar(x + (i - (len(table.methods) - 1) / 2) * width, value, width, yerr=errors, capsize=2, label=method)
        ax.set_xticks(x, table.scenarios)
        ax.set_title(metric)
        ax.set_ylim(0, 1.05)
        ax.grid(axis="y", alpha=0.3)
    if table.methods:
        handles, labels = np.atleast_1d(axes)[0].get_legend_handles_labels()
        fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=min(len(labels), 7), frameon=False)
    else:
        np.atleast_1d(axes)[0].text(0.5, 0.5, "no stored runs", ha="center", transform=np.atleast_1d(axes)[0].transAxes)
    fig.suptitle(f"{table.objects} objects, DEG {'/'.join(table.deg_norms)}; whiskers: 95 % bootstrap interval")
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return _save(fig, path)


def deg_vs_displacement(rows: pd.DataFrame, path: Path) -> tuple[Path, float]:
    """DEG (union) of every attempt against the true motion of the scene between O- and O+ (the
    largest corner motion of every part, the grasped one included, summed), with Spearman's rank
    correlation: does the image metric rank attempts as the simulator does?"""
    from scipy.stats import spearmanr

    plt = _pyplot()
    column = "scene_motion_mm" if "scene_motion_mm" in rows else "disturbance_mean_mm"
    chosen = rows.dropna(subset=[column])
    rho = float(spearmanr(chosen["deg_union"], chosen[column]).statistic) if len(chosen) > 2 else np.nan
    fig, ax = plt.subplots(figsize=(5.5, 4.2), dpi=110)
    for method, group in chosen.groupby("method"):
        ax.scatter(group[column], group["deg_union"], s=9, alpha=0.6, label=method)
    ax.set_xscale("symlog", linthresh=1.0)
    what = "scene motion" if column == "scene_motion_mm" else "mean displacement of the other parts"
    ax.set_xlabel(f"{what} (mm, simulator)")
    ax.set_ylabel("DEG (union, image)")
    ax.set_title(f"DEG vs true motion, Spearman rho = {rho:.2f} (n = {len(chosen)})")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path), rho


def learning_curves(logs: dict[str, pd.DataFrame], path: Path, window: int = 50) -> Path:
    """Running GSR of the training grasps, one line per trained method."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    for name, log in sorted(logs.items()):
        if log.empty:
            continue
        ax.plot(log["grasp"], log["g"].astype(float).rolling(window, min_periods=1).mean(), label=name)
    ax.set_xlabel("training grasp")
    ax.set_ylabel(f"GSR (running {window})")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no training logs", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    return _save(fig, path)


def training_curve(log: pd.DataFrame, path: Path, title: str, window: int = 50) -> Path | None:
    """One training run: running GSR of all and of the greedy training grasps, mean feedback, epsilon."""
    if log.empty:
        return None
    plt = _pyplot()
    w = max(1, min(window, len(log) // 5 or 1))
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    ax.plot(log["grasp"], log["g"].astype(float).rolling(w, min_periods=1).mean(), label=f"GSR (running {w})")
    if "explored" in log:
        greedy = log[~log["explored"].astype(bool)]
        ax.plot(
            greedy["grasp"], greedy["g"].astype(float).rolling(w, min_periods=1).mean(), label="GSR of greedy grasps"
        )
    ax.plot(log["grasp"], log["feedback"].rolling(w, min_periods=1).mean(), label="mean feedback R")
    ax.plot(log["grasp"], log["epsilon"], label="epsilon", linestyle=":")
    boundary = log.index[log["stage"] != log["stage"].iloc[0]]
    if len(boundary):
        ax.axvline(log["grasp"].iloc[boundary[0]], color="gray", linewidth=0.8)
    ax.set_xlabel("training grasp")
    ax.set_title(title)
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def grasp_figure(method, obs, grasp, attempt, label, after_color: np.ndarray, path: Path, title: str) -> Path:
    """The paper's Fig. 5: the affordance map with the chosen grasp, and the color heightmap
    before and after the restorative manipulation."""
    plt = _pyplot()
    affordance = getattr(method, "affordance", None)
    panels = 3 if affordance is not None else 2
    fig, axes = plt.subplots(1, panels, figsize=(4 * panels, 4.3), dpi=110)
    axes = list(np.atleast_1d(axes))
    if affordance is not None:
        q = np.asarray(affordance(obs), dtype=float)
        best = np.where(np.isfinite(q), q, np.nan)
        axes[0].imshow(np.nanmax(best, axis=0), cmap="jet")
        axes[0].set_title("affordance (best over angles)")
        _draw_grasp(axes[0], grasp, method.context.workspace.resolution_m)
    axes[-2].imshow(obs.color)
    _draw_grasp(axes[-2], grasp, method.context.workspace.resolution_m)
    axes[-2].set_title("O- with the chosen grasp")
    axes[-1].imshow(after_color)
    axes[-1].set_title(f"O+  g = {int(attempt.g)}, DEG {label.deg:.2f}, ADG {label.adg:.2f}")
    for ax in axes:
        ax.set_axis_off()
    fig.suptitle(title)
    fig.tight_layout()
    return _save(fig, path)


def _draw_grasp(ax, grasp, resolution_m: float) -> None:
    if grasp.pixel is None:
        return
    row, col = grasp.pixel[:2]
    half = grasp.omega / 2 / resolution_m
    dc, dr = np.cos(grasp.phi) * half, -np.sin(grasp.phi) * half  # image rows grow towards -y
    ax.plot([col - dc, col + dc], [row - dr, row + dr], color="white", linewidth=2)
    ax.plot([col - dc, col + dc], [row - dr, row + dr], "o", color="red", markersize=4)


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path
