"""Intervals that count what varies: trained networks (seeds), evaluation scenes, attempts.

A cell (method, scenario, object set) holds attempts of several seeds; each seed is its own trained
network and its own evaluation scenes, and a scene holds 1 to 30 attempts that share its pile
(docs/design.md#intervals). Every metric is a ratio of sums over attempts (GSR, AADG and F over all
attempts, AADG|g=1 over the successes) and is pooled over the cell's attempts as before. Its
interval treats the *clusters* as the independent units, never the attempts:

- **3 seeds or more: the method's interval.** The clusters are the seeds, so the spread between
  trainings enters. The variance is the ratio estimator's linearization over clusters (the
  cluster-robust variance, CR1: Cameron & Miller 2015), the critical value Student's t with
  seeds - 1 degrees of freedom (4.30 at 3 seeds), the small-cluster rule that covers where a
  bootstrap of 3 seeds (10 distinct resamples, variance (S-1)/S of the unbiased) does not.
- **1 or 2 seeds: these networks' interval.** One or two trainings say nothing of the next one
  (t with 1 df is 12.7), so the interval is conditional on the networks: the clusters are the
  evaluation scenes, stratified by seed, df = the scenes less one per seed. Its verdicts carry the
  seed count ("better? (1 seed)"); no finding stands on it (`versus.MIN_SEEDS`).
- **Never narrower than the attempts' own interval**: the half width is the larger of the
  clusters' and of the attempts taken as independent (Agresti-Coull: two pseudo-attempts scoring 0
  and two scoring 1, normal quantile), so a cell whose seeds all read 1.00 still has a width.

A difference X - Y pairs seed with seed when both sides hold the same 3 or more seeds (seed k of
every method starts from the same scenes, and a robustness table compares one network under two
cameras), else it is Welch's: the two sides' variances added, Welch-Satterthwaite df. Intervals are
clipped to the metric's range. `tests/test_coverage.py` draws synthetic cells with known seed, scene
and attempt variance and checks that the 95 % interval covers; `benchmarks/coverage.py` prints the
coverage beside the earlier interval (attempts resampled within seeds) and a seed-then-scene
bootstrap. The probability of improvement P(X > Y) is rliable's: over every pair of one seed of X
and one seed of Y, the share in which X's seed scores higher (ties count one half).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEVEL = 0.95
METRICS = ("GSR", "AADG", "F", "AADG|g=1")
METHODS_INTERVAL_SEEDS = 3  # from this many seeds on, an interval is the method's (seeds as clusters)
PSEUDO = ((0.0, 1.0), (0.0, 1.0), (1.0, 1.0), (1.0, 1.0))  # Agresti-Coull's pseudo-attempts (y, x)


@dataclass(frozen=True)
class Attempts:
    """One seed of a cell: the grasp flags g and ADG of its attempts, the evaluation scene each
    attempt was made on (None: every attempt its own scene) and the seed's number."""

    g: np.ndarray
    a: np.ndarray
    scene: np.ndarray | None = None
    seed: int = 0

    def __len__(self) -> int:
        return len(self.g)

    def scenes(self) -> int:
        return len(self) if self.scene is None else len(np.unique(self.scene))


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


def terms(name: str, s: Attempts, alpha: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Each attempt's numerator y and denominator x: the metric is sum(y) / sum(x)."""
    g = np.asarray(s.g, float)
    held = np.asarray(s.a, float) * g
    ones = np.ones_like(g)
    if name == "GSR":
        return g, ones
    if name == "AADG":
        return held, ones
    if name == "F":
        return alpha * g + (1 - alpha) * held, ones
    if name == "AADG|g=1":
        return held, g
    raise ValueError(f"unknown metric '{name}' (choose {', '.join(METRICS)})")


def pooled(name: str, strata: list[Attempts], alpha: float = 0.5) -> float:
    """The metric over every attempt of every stratum."""
    g = np.concatenate([s.g for s in strata])
    return float(metric(name, g, np.concatenate([s.a for s in strata]), alpha))


def scenes(strata: list[Attempts]) -> int:
    """How many evaluation scenes stand behind a cell."""
    return sum(s.scenes() for s in strata)


@dataclass(frozen=True)
class Side:
    """One side's pooled value, the clusters' variance of it with its df, and the attempts' own
    variance (the floor); `influence` maps each seed to its share of the error (seed clusters)."""

    value: float
    var: float
    df: float
    floor: float
    influence: dict[int, float] | None


def side(name: str, strata: list[Attempts], alpha: float = 0.5) -> Side:
    """The estimate of one cell: seeds as clusters from METHODS_INTERVAL_SEEDS on, else scenes
    stratified by seed (module docstring)."""
    parts = [terms(name, s, alpha) for s in strata]
    y_all, x_all = np.concatenate([y for y, _ in parts]), np.concatenate([x for _, x in parts])
    total = x_all.sum()
    if total == 0:
        return Side(float("nan"), float("nan"), float("nan"), float("nan"), None)
    r = y_all.sum() / total
    # the attempts as independent units, with Agresti-Coull's pseudo-attempts
    py, px = (np.array(v) for v in zip(*PSEUDO))
    y_f, x_f = np.concatenate([y_all, py]), np.concatenate([x_all, px])
    r_f = y_f.sum() / x_f.sum()
    floor = float(((y_f - r_f * x_f) ** 2).sum() / x_f.sum() ** 2)
    if len(strata) >= METHODS_INTERVAL_SEEDS:
        z = np.array([(y - r * x).sum() for y, x in parts])  # one cluster per seed, one stratum
        g = len(z)
        var = g / (g - 1) * ((z - z.mean()) ** 2).sum() / total**2
        influence = {s.seed: float(v / total) for s, v in zip(strata, z)}
        return Side(float(r), float(var), float(g - 1), floor, influence)
    var, df = 0.0, 0
    for s, (y, x) in zip(strata, parts):  # scenes as clusters, one stratum per seed
        labels = np.arange(len(y)) if s.scene is None else np.asarray(s.scene)
        _, cluster = np.unique(labels, return_inverse=True)
        z = np.bincount(cluster, weights=y - r * x)
        if len(z) > 1:
            var += len(z) / (len(z) - 1) * ((z - z.mean()) ** 2).sum()
            df += len(z) - 1
    if df == 0:
        return Side(float(r), float("nan"), float("nan"), floor, None)
    return Side(float(r), float(var / total**2), float(df), floor, None)


def _t(df: float) -> float:
    from scipy.stats import t

    return float(t.ppf((1 + LEVEL) / 2, df))


def _z() -> float:
    from scipy.stats import norm

    return float(norm.ppf((1 + LEVEL) / 2))


def half_width(var: float, df: float, floor: float) -> float:
    """The larger of the clusters' t half width and the attempts' normal one."""
    clusters = _t(df) * np.sqrt(var) if np.isfinite(var) and np.isfinite(df) and df > 0 else 0.0
    return float(max(clusters, _z() * np.sqrt(floor)))


def interval(name: str, strata: list[Attempts], alpha: float = 0.5) -> tuple[float, float]:
    """The 95 % interval of the pooled metric (module docstring), clipped to [0, 1]."""
    s = side(name, strata, alpha)
    if not np.isfinite(s.value):
        return float("nan"), float("nan")
    h = half_width(s.var, s.df, s.floor)
    return max(0.0, s.value - h), min(1.0, s.value + h)


def difference(name: str, x: list[Attempts], y: list[Attempts], alpha: float = 0.5) -> tuple[float, float, float]:
    """metric(x) - metric(y), pooled, with its 95 % interval: paired by seed when both sides hold the
    same seeds as clusters, else Welch's (module docstring); clipped to [-1, 1]."""
    a, b = side(name, x, alpha), side(name, y, alpha)
    delta = a.value - b.value
    if not np.isfinite(delta):
        return float(delta), float("nan"), float("nan")
    floor = a.floor + b.floor
    if a.influence is not None and b.influence is not None and a.influence.keys() == b.influence.keys():
        d = np.array([a.influence[k] - b.influence[k] for k in sorted(a.influence)])
        g = len(d)
        var, df = g / (g - 1) * ((d - d.mean()) ** 2).sum(), g - 1
    elif np.isfinite(a.var) and np.isfinite(b.var):
        var = a.var + b.var
        df = var**2 / (a.var**2 / a.df + b.var**2 / b.df) if var > 0 else min(a.df, b.df)
    else:  # a side without clusters to count: the attempts' interval alone
        var, df = float("nan"), float("nan")
    h = half_width(var, df, floor)
    return float(delta), max(-1.0, delta - h), min(1.0, delta + h)


@dataclass(frozen=True)
class Components:
    """A cell's GSR variance at three levels (moment estimators, each floored at 0): between
    seeds' rates, between scenes' rates within a seed, between attempts within a scene; with the
    cell's scenes per seed and attempts per scene (means)."""

    seed: float
    scene: float
    attempt: float
    scenes_per_seed: float
    attempts_per_scene: float

    def half_width(self, seeds: int, scenes: float, attempts: float) -> float:
        """The predicted half width of the method's interval (t on seeds - 1 df) for `seeds`
        trainings, `scenes` scenes a seed and `attempts` attempts a scene."""
        var = self.seed / seeds + self.scene / (seeds * scenes) + self.attempt / (seeds * scenes * attempts)
        return _t(seeds - 1) * float(np.sqrt(var))


def components(strata: list[Attempts]) -> Components:
    """Nested-ANOVA moment estimates of the GSR's variance components: the attempts' pooled
    within-scene variance; the scenes' from the between-scene mean square less it, over the
    scenes' effective size; the seeds' from the seeds' rates' variance less what their own scenes
    and attempts give it. Needs 2 seeds or more (else the seeds' component is NaN)."""
    ys = [np.asarray(s.g, float) for s in strata]
    labels = [np.arange(len(s)) if s.scene is None else np.asarray(s.scene) for s in strata]
    within = between = n_total = n_scenes = n_eff = 0.0
    sizes = []
    for y, lab in zip(ys, labels):
        _, cluster, n = np.unique(lab, return_inverse=True, return_counts=True)
        means = np.bincount(cluster, weights=y) / n
        within += ((y - means[cluster]) ** 2).sum()
        between += (n * (means - y.mean()) ** 2).sum()
        n_total, n_scenes, n_eff = n_total + len(y), n_scenes + len(n), n_eff + (n**2).sum() / len(y)
        sizes.append(n)
    attempt = within / (n_total - n_scenes) if n_total > n_scenes else float("nan")
    dof = n_scenes - len(strata)
    scene = max(0.0, (between / dof - attempt) / ((n_total - n_eff) / dof)) if dof > 0 else 0.0
    seed = float("nan")
    if len(strata) >= 2:
        own = [scene * (n**2).sum() / n.sum() ** 2 + attempt / n.sum() for n in sizes]
        seed = max(0.0, float(np.var([y.mean() for y in ys], ddof=1) - np.mean(own)))
    per_seed = n_scenes / len(strata)
    return Components(seed, scene, attempt, per_seed, n_total / n_scenes)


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
