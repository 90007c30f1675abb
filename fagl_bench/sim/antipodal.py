"""The analytic antipodal test on the simulator's true geometry (privileged: oracle and labels only).

For a grasp G = (x, y, z, phi), rays are cast from both open jaws towards the grasp centre at a
few heights and across the finger width. The grasp is antipodal when the first surface each jaw
meets belongs to the same part, both contact normals lie inside the friction cone (half-angle
atan(mu)) about the closing direction, the part fits between the jaws, and both fingers can
descend to z without landing on anything. `touches_others` flags a closing sweep that meets
another part first (a grasp the oracle avoids, because it disturbs the scene).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fagl_bench.config import GripperConfig
from fagl_bench.types import Grasp

PROBE_HEIGHTS_M = (0.003, 0.008, 0.014)  # above the fingertips, where the pads touch
PROBE_WIDTHS = (-0.35, 0.0, 0.35)  # fractions of the finger width


@dataclass(frozen=True)
class AntipodalCheck:
    antipodal: bool  # same part on both jaws, normals in the friction cone, fits, jaws clear
    target: int | None  # the part both jaws meet first (None if they meet different ones or nothing)
    normal_angle_deg: float  # the worse of the two contact normals' angles to the closing line
    width_m: float  # distance between the contacts
    jaws_clear: bool  # both fingers reach z without landing on anything
    touches_others: bool  # the closing sweep meets a part other than the target first

    @property
    def clean(self) -> bool:
        return self.antipodal and not self.touches_others


def check_grasp(world, grasp: Grasp, gripper: GripperConfig | None = None, mu: float = 0.5) -> AntipodalCheck:
    cfg = gripper or GripperConfig()
    u = np.array([math.cos(grasp.phi), math.sin(grasp.phi), 0.0])  # closing direction of the left jaw
    v = np.array([-u[1], u[0], 0.0])
    centre = np.array([grasp.x, grasp.y, grasp.z])
    half_open = min(grasp.omega, cfg.max_opening_m) / 2

    # 1. can both fingers descend to z? vertical rays over each finger's footprint
    starts, ends = [], []
    margin = 0.002  # beyond the finger's faces
    for side in (-1.0, 1.0):
        for a in np.linspace(-margin, cfg.finger_thickness_m + margin, 4):
            for w in np.linspace(-cfg.finger_width_m / 2 - margin, cfg.finger_width_m / 2 + margin, 5):
                xy = centre + side * u * (half_open + a) + v * w
                starts.append([xy[0], xy[1], 0.5])
                ends.append([xy[0], xy[1], grasp.z])
    down = world.client.rayTestBatch(starts, ends)
    jaws_clear = all(hit[0] < 0 for hit in down)

    # 2. closing rays from each jaw towards the centre
    first = _closing_hits(world, grasp, cfg)
    bodies = {side: {h[0] for h in first[side]} for side in first}
    target = _target(world, first)
    touches_others = any(b != target and b in world.parts for s in bodies for b in bodies[s]) or not jaws_clear
    if target is None:
        return AntipodalCheck(False, None, 90.0, 0.0, jaws_clear, touches_others)

    worst, contacts = 0.0, {}
    for side in (-1.0, 1.0):
        on_target = [h for h in first[side] if h[0] == target]
        closing = side * -u  # direction this jaw moves
        angles = [_angle_deg(-np.asarray(h[4]), closing) for h in on_target]
        worst = max(worst, min(angles))
        contacts[side] = np.mean([h[3] for h in on_target], axis=0)
    width = float(abs(np.dot(contacts[1.0] - contacts[-1.0], u)))
    in_cone = worst <= math.degrees(math.atan(mu))
    fits = width <= 2 * half_open - 0.002
    antipodal = in_cone and fits and jaws_clear
    return AntipodalCheck(antipodal, target, worst, width, jaws_clear, touches_others)


def mu_min(world, grasp: Grasp, gripper: GripperConfig | None = None) -> float:
    """The least friction coefficient at which the two jaw contacts of `grasp` are in force
    closure: tan of the larger angle between a contact's inward normal and the line joining the
    contacts (each jaw's contact is the mean point and mean normal of its rays on the part both
    jaws meet). 0 for a grasp across two parallel faces; inf where the jaws meet no common part.
    Truth for the harness only: it reads the simulator's geometry."""
    first = _closing_hits(world, grasp, gripper or GripperConfig())
    target = _target(world, first)
    if target is None:
        return math.inf
    points, normals = {}, {}
    for side in (-1.0, 1.0):
        on_target = [h for h in first[side] if h[0] == target]
        points[side] = np.mean([h[3] for h in on_target], axis=0)
        normals[side] = -np.mean([h[4] for h in on_target], axis=0)  # into the part
    line = points[1.0] - points[-1.0]  # the -u jaw pushes along it, the +u jaw against it
    worst = max(_angle_deg(normals[-1.0], line), _angle_deg(normals[1.0], -line))
    return math.tan(math.radians(worst)) if worst < 89.9 else math.inf


def _closing_hits(world, grasp: Grasp, cfg: GripperConfig) -> dict[float, list]:
    """Rays from each open jaw towards the grasp centre at PROBE_HEIGHTS_M across the finger
    width: the hits of each side (-1: the jaw on the -u side, closing along +u)."""
    u = np.array([math.cos(grasp.phi), math.sin(grasp.phi), 0.0])
    v = np.array([-u[1], u[0], 0.0])
    centre = np.array([grasp.x, grasp.y, grasp.z])
    half_open = min(grasp.omega, cfg.max_opening_m) / 2
    starts, ends, sides = [], [], []
    for side in (-1.0, 1.0):
        for h in PROBE_HEIGHTS_M:
            for w in PROBE_WIDTHS:
                origin = centre + side * u * half_open + v * w * cfg.finger_width_m + np.array([0, 0, h])
                starts.append(origin.tolist())
                ends.append((origin - side * u * half_open).tolist())
                sides.append(side)
    first: dict[float, list] = {-1.0: [], 1.0: []}
    for side, hit in zip(sides, world.client.rayTestBatch(starts, ends)):
        if hit[0] >= 0:
            first[side].append(hit)
    return first


def _target(world, first: dict[float, list]) -> int | None:
    """The part both jaws meet, by most rays when they meet several (None if no common part)."""
    common = {h[0] for h in first[-1.0]} & {h[0] for h in first[1.0]} & set(world.parts)
    if not common:
        return None
    return max(common, key=lambda b: sum(h[0] == b for s in first for h in first[s]))


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    a = a / (np.linalg.norm(a) + 1e-12)
    b = b / (np.linalg.norm(b) + 1e-12)
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


class AnalyticLabeller:
    """All that a method trained on analytic labels may ask of the simulator, and only while
    training: is this grasp antipodal (same part on both jaws, normals in the mu cone, fits the
    opening) with both fingers reaching down collision-free? The method never sees the world."""

    def __init__(self, world, gripper: GripperConfig | None = None, mu: float = 0.5):
        self._world, self._gripper, self.mu = world, gripper or GripperConfig(), mu

    def __call__(self, grasp: Grasp) -> bool:
        return check_grasp(self._world, grasp, self._gripper, self.mu).antipodal
