"""Records for tests, built by keyword."""

from __future__ import annotations

from fagl_bench.types import Attempt, Deg, Disturbance, Grasp


def make_attempt(
    g: bool = True, deg_union: float = 0.0, deg_hw: float | None = None, pixel=(100, 120, 3), outcome: str | None = None
) -> Attempt:
    """A measured attempt at `pixel` with the given grasp flag and DEG (hw defaults to union / 10)."""
    return Attempt(
        grasp=Grasp(0.0, 0.0, 0.0, 0.0, pixel=pixel),
        g=g,
        outcome=outcome or ("success" if g else "no_contact"),
        deg=make_deg(deg_union, deg_hw),
        disturbance=Disturbance(),
        grasped_kind=None,
        carried_out=g,
        sim_steps=0,
        physics_s=0.0,
        render_s=0.0,
        total_s=0.0,
    )


def make_deg(union: float, hw: float | None = None) -> Deg:
    """A Deg reading `union` under union, local and their -tol twins, and `hw` (default union / 10)
    under hw: counts over a million pixels, so each value is the float it was given."""
    whole = 10**6
    changed = round(union * whole)
    hw = union / 10 if hw is None else hw
    size = round(changed / hw) if hw else 2**62
    return Deg(changed=changed, changed_tol=changed, size=size, union=whole, footprint=whole)


def feedback_by_hand(g: bool, p: float) -> float:
    """Eq. 9 written out for the base tolerance C = {0, 1/4, 1/2, 3/4} (n = 3), r = 1, e = 1/2:
    0 for a failure; e when A = 1 - P is at or below 1 - c_3; else r + A_hat (Eq. 8)."""
    if not g:
        return 0.0
    if 1 - p <= 0.25:
        return 0.5
    return 1 + (1.0 if p <= 0 else 0.75 if p <= 0.25 else 0.5 if p <= 0.5 else 0.25)


def synthetic_cell(rng, seeds: int, mean: float, seed_k: float, scene_k: float, scenes=(1, 2, 3), attempts: int = 30):
    """A cell with known variance at three levels: each seed's rate theta ~ Beta with mean `mean`
    and concentration `seed_k`; a seed's attempts split at random over a number of scenes drawn
    from `scenes`, each scene's rate ~ Beta with mean theta and concentration `scene_k`; Bernoulli
    attempts. Returns the strata (report/stats.Attempts) and each seed's theta."""
    import numpy as np

    from fagl_bench.report.stats import Attempts

    strata, thetas = [], []
    for k in range(seeds):
        theta = rng.beta(mean * seed_k, (1 - mean) * seed_k)
        j = int(rng.choice(scenes))
        cuts = np.sort(rng.choice(np.arange(1, attempts), j - 1, replace=False)) if j > 1 else []
        sizes = np.diff(np.concatenate([[0], cuts, [attempts]])).astype(int)
        rates = rng.beta(theta * scene_k, (1 - theta) * scene_k, size=j)
        g = np.concatenate([rng.random(n) < p for n, p in zip(sizes, rates)])
        strata.append(Attempts(g, np.ones(attempts), np.repeat(np.arange(j), sizes), k))
        thetas.append(theta)
    return strata, np.array(thetas)
