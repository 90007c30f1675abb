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
        deg=Deg(hw=deg_union / 10 if deg_hw is None else deg_hw, union=deg_union, changed=0),
        disturbance=Disturbance(),
        grasped_kind=None,
        carried_out=g,
        sim_steps=0,
        physics_s=0.0,
        render_s=0.0,
        total_s=0.0,
    )
