"""Intervals and comparisons as RL benchmarks report them (rliable's protocol), with scipy.

A cell (method, scenario, object set) holds attempts from several seeds; each seed is a stratum
(its own trained network and its own evaluation scenes). An interval resamples attempts within
every seed independently (`scipy.stats.bootstrap` with one sample per seed), so each replicate
keeps each seed's share of the cell; the pooled metric is computed over all attempts. The
probability of improvement P(X > Y) is rliable's: over every pair of one seed of X and one seed
of Y, the share in which X's seed scores higher (ties count one half).

`rliable` itself is not a dependency: its `arch` pin breaks under pandas 3 (docs/design.md 8).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

LEVEL = 0.95
REPLICATES = 2000
METRICS = ("GSR", "AADG", "F", "AADG|g=1")


@dataclass(frozen=True)
class Attempts:
    """One stratum (seed) of a cell: the grasp flags g and ADG of its attempts."""

    g: np.ndarray
    a: np.ndarray

    def __len__(self) -> int:
        return len(self.g)


def metric(name: str, g: np.ndarray, a: np.ndarray, alpha: float = 0.5, axis: int = -1) -> np.ndarray:
    """GSR, AADG (a failure counts 0), F (Eq. 12) or AADG|g=1 of attempts along `axis`."""
    g = np.asarray(g, float)
    held = np.asarray(a, float) * g
    n, k = g.shape[axis], g.sum(axis=axis)
    if name == "GSR":
        return k / n
    if name == "AADG":
        return held.sum(axis=axis) / n
    if name == "F":
        return alpha * k / n + (1 - alpha) * held.sum(axis=axis) / n
    if name == "AADG|g=1":
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(k > 0, held.sum(axis=axis) / np.maximum(k, 1), np.nan)
    raise ValueError(f"unknown metric '{name}' (choose {', '.join(METRICS)})")


def pooled(name: str, strata: list[Attempts], alpha: float = 0.5) -> float:
    """The metric over every attempt of every stratum."""
    g = np.concatenate([s.g for s in strata])
    return float(metric(name, g, np.concatenate([s.a for s in strata]), alpha))


def _bootstrap(strata: list[Attempts], statistic: Callable, seed: int) -> tuple[float, float]:
    """Percentile interval of statistic(list of resampled (g, a) per stratum), attempts resampled
    within each stratum independently (a stratum of one attempt resamples to itself)."""
    from scipy.stats import DegenerateDataWarning, bootstrap

    moving = [k for k, s in enumerate(strata) if len(s) > 1]

    def on_indices(*indices, axis=-1):
        batch = indices[0].shape[:-1]
        chosen = dict(zip(moving, indices))
        return statistic(
            [
                (s.g[chosen[k]], s.a[chosen[k]])
                if k in chosen
                else (np.broadcast_to(s.g, (*batch, 1)), np.broadcast_to(s.a, (*batch, 1)))
                for k, s in enumerate(strata)
            ]
        )

    if not moving:
        value = float(statistic([(s.g, s.a) for s in strata]))
        return value, value
    data = tuple(np.arange(len(strata[k])) for k in moving)
    with warnings.catch_warnings():  # NaN replicates are handled below, where scipy would give up
        warnings.simplefilter("ignore", DegenerateDataWarning)
        result = bootstrap(
            data, on_indices, n_resamples=REPLICATES, confidence_level=LEVEL, method="percentile",
            vectorized=True, paired=False, rng=np.random.default_rng(seed),
        )  # fmt: skip
    # AADG|g=1 of a replicate that drew no success is undefined: the interval is that of the
    # replicates where it is defined (all NaN only when no stratum has a success)
    replicates = np.asarray(result.bootstrap_distribution, float)
    if np.isnan(replicates).all():
        return float("nan"), float("nan")
    tail = (1 - LEVEL) / 2 * 100
    lo, hi = np.nanpercentile(replicates, [tail, 100 - tail])
    return float(lo), float(hi)


def _pool(samples, name: str, alpha: float):
    g = np.concatenate([np.asarray(g, float) for g, _ in samples], axis=-1)
    a = np.concatenate([np.asarray(a, float) for _, a in samples], axis=-1)
    return metric(name, g, a, alpha)


def interval(name: str, strata: list[Attempts], alpha: float = 0.5, seed: int = 0) -> tuple[float, float]:
    """The stratified bootstrap interval of the pooled metric (LEVEL, REPLICATES)."""
    return _bootstrap(strata, lambda samples: _pool(samples, name, alpha), seed)


def difference(
    name: str, x: list[Attempts], y: list[Attempts], alpha: float = 0.5, seed: int = 0
) -> tuple[float, float, float]:
    """metric(x) - metric(y), pooled, with its stratified interval (every seed of both resampled)."""
    split = len(x)

    def statistic(samples):
        return _pool(samples[:split], name, alpha) - _pool(samples[split:], name, alpha)

    lo, hi = _bootstrap([*x, *y], statistic, seed)
    return pooled(name, x, alpha) - pooled(name, y, alpha), lo, hi


def probability_of_improvement(x_scores, y_scores) -> float:
    """P(X > Y): over every pair of a run of X and a run of Y, the share in which X scores
    higher, ties counting one half (the Mann-Whitney U statistic over M x N; rliable's)."""
    x, y = np.asarray(x_scores, float), np.asarray(y_scores, float)
    x, y = x[~np.isnan(x)][:, None], y[~np.isnan(y)][None, :]  # a seed without a defined score has no say
    if x.size == 0 or y.size == 0:
        return float("nan")
    return float(((x > y) + 0.5 * (x == y)).mean())


def seed_scores(name: str, strata: list[Attempts], alpha: float = 0.5) -> np.ndarray:
    """The metric of each seed on its own: the runs P(X > Y) compares."""
    return np.array([float(metric(name, s.g, s.a, alpha)) for s in strata])
