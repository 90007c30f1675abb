"""Figures (`fagl-bench plot`): metric bars with interval whiskers, the paper's Fig. 5 for any
method and scene, the validation of DEG against the simulator's truth, and learning curves.

Every figure is drawn from stored rows, stored training logs, or (Fig. 5) one grasp executed
for the purpose in a fresh world; nothing is typed in.
"""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pandas as pd

from fagl_bench.report.tables import SummaryTable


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


def deg_validation(
    spearman: pd.DataFrame, labels: pd.DataFrame, aadg: pd.DataFrame, truths: dict[str, str], path: Path
) -> Path:
    """The DEG validation of docs/design.md#deg-validation on one page: Spearman rho of each normalization
    with each truth per scenario, the spread of the Eq. 9 label among successes, and AADG|g=1 per
    scenario for the measured methods beside the paper's trend (`report/deg_check.py` measures;
    `truths` names the truth columns)."""
    plt = _pyplot()
    scenarios = list(dict.fromkeys(spearman["scenario"]))
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6), dpi=110)
    norms = list(dict.fromkeys(spearman["deg_norm"]))
    cells = spearman.set_index(["deg_norm", "scenario"])
    grid = np.array([[cells.loc[(n, s), t] for s in scenarios for t in truths] for n in norms], dtype=float)
    image = axes[0].imshow(grid, cmap="RdBu", vmin=-1, vmax=1, aspect="auto")
    for (i, j), value in np.ndenumerate(grid):
        axes[0].text(j, i, "" if np.isnan(value) else f"{value:.2f}", ha="center", va="center", fontsize=7)
    axes[0].set_yticks(range(len(norms)), norms)
    axes[0].set_xticks(range(grid.shape[1]), [f"{s[:4]}: {t}" for s in scenarios for t in truths.values()])
    axes[0].tick_params(axis="x", rotation=70, labelsize=7)
    axes[0].set_title("Spearman rho of DEG with the truth (successes)")
    fig.colorbar(image, ax=axes[0], fraction=0.04)
    bottom = np.zeros(len(labels))
    for value in labels.columns:
        axes[1].bar(labels.index, labels[value], bottom=bottom, label=f"R = {value:g}")
        bottom += labels[value].to_numpy()
    axes[1].tick_params(axis="x", rotation=30)
    axes[1].set_ylabel("share of successes")
    axes[1].set_title("Eq. 9 label among successes (base C)")
    axes[1].legend(fontsize=7)
    layouts = [s for s in scenarios if s in aadg.columns]  # the pooled `all` has no AADG of its own
    colours = {norm: plt.cm.tab10(i) for i, norm in enumerate(norms)}
    paper_styles = itertools.cycle(("--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1))))  # one per paper method
    for _, row in aadg.iterrows():
        values = [row[s] for s in layouts]
        if row["method"].startswith("paper-"):
            axes[2].plot(layouts, values, linestyle=next(paper_styles), color="black", linewidth=2, label=row["method"])
        else:
            style, colour = ("-o" if row["method"] == "oracle" else ":s"), colours.get(row["deg_norm"])
            axes[2].plot(layouts, values, style, color=colour, label=f"{row['method']} {row['deg_norm']}")
    axes[2].set_ylabel("AADG | g = 1")
    axes[2].set_ylim(0, 1.02)
    axes[2].set_title("AADG|g=1 per scenario (paper: AADG / GSR)")
    axes[2].legend(fontsize=6, ncol=2)
    axes[2].grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def curve_groups(logs: dict[str, pd.DataFrame]) -> dict[str, list[pd.DataFrame]]:
    """Training logs grouped by their run id without the seed: one group per trained configuration."""
    groups: dict[str, list[pd.DataFrame]] = {}
    for name, log in sorted(logs.items()):
        if not log.empty:
            groups.setdefault(re.sub(r"__seed\d+$", "", name), []).append(log)
    return groups


def seed_band(series: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean across seeds and its 95 % t interval (no band for a single seed), on the shortest length."""
    from scipy.stats import t

    n = min(len(s) for s in series)
    stacked = np.vstack([s[:n] for s in series])
    mean = stacked.mean(axis=0)
    if len(series) < 2:
        return mean, mean, mean
    half = t.ppf(0.975, len(series) - 1) * stacked.std(axis=0, ddof=1) / np.sqrt(len(series))
    return mean, mean - half, mean + half


def learning_curves(logs: dict[str, pd.DataFrame], folder: Path, window: int = 50) -> list[Path]:
    """One figure per object stage: the running GSR of the greedy training grasps and the running
    mean feedback (each method's own labels) per trained configuration, mean across its seeds with
    the 95 % interval as a band. Returns the figures written."""
    plt = _pyplot()
    groups = curve_groups(logs)
    stages = list(dict.fromkeys(stage for runs in groups.values() for log in runs for stage in log["stage"]))
    written = []
    for stage in stages or ["blocks"]:
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.2), dpi=110)
        for name, runs in groups.items():
            greedy, feedback = [], []
            for log in runs:
                part = log[log["stage"] == stage]
                if part.empty:
                    continue
                explored = part["explored"].astype(bool)
                if not explored.all():  # a method whose training grasps are all random has no greedy curve
                    ok = part["g"].astype(float).where(~explored)  # exploration left out
                    greedy.append(ok.rolling(window, min_periods=1).mean().ffill().fillna(0.0).to_numpy())
                feedback.append(part["feedback"].rolling(window, min_periods=1).mean().to_numpy())
            if not feedback:
                continue
            label = f"{name} ({len(feedback)} seed{'s' if len(feedback) > 1 else ''})"
            for ax, series in zip(axes, (greedy, feedback)):
                if not series:
                    ax.plot([], [])  # keep the colours of the two panels in step
                    continue
                mean, lo, hi = seed_band(series)
                line = ax.plot(np.arange(1, len(mean) + 1), mean, label=label)[0]
                ax.fill_between(np.arange(1, len(mean) + 1), lo, hi, color=line.get_color(), alpha=0.2)
        axes[0].set_ylabel(f"GSR of greedy grasps (running {window})")
        axes[0].set_ylim(0, 1)
        axes[1].set_ylabel(f"mean feedback (running {window}, each method's labels)")
        for ax in axes:
            ax.set_xlabel(f"training grasp in the {stage} stage")
            ax.grid(alpha=0.3)
        if axes[1].get_legend_handles_labels()[0]:
            axes[1].legend(fontsize=6)
        else:
            axes[1].text(0.5, 0.5, "no training logs", ha="center", transform=axes[1].transAxes)
        fig.suptitle(f"training on {stage}: mean across seeds, band = 95 % interval of the mean")
        fig.tight_layout()
        written.append(_save(fig, Path(folder) / f"learning_curves_{stage}.png"))
    return written


def training_curve(result, config, window: int = 50) -> Path | None:
    """One finished training run (`fagl-bench train` draws it): running GSR of all and of the
    greedy training grasps, mean feedback, epsilon; `learning_curve.png` beside its checkpoint."""
    log = result.log
    if log.empty or result.checkpoint.name != "final.pt":
        return None
    path = result.checkpoint.parent / "learning_curve.png"
    title = f"{config.method} ({config.net}, delta {config.delta:g}, profile {config.profile})"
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
