"""The physics world: a tray on a table, parts in it, one PyBullet DIRECT client owned by the world.

Scenes are always rebuilt from scratch (`reset` then `add_part`), never via `restoreState`, and
every loop is capped in simulation steps.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from fagl_bench.config import DEFAULT_WORLD, WorldConfig
from fagl_bench.sim.bullet import connect, p
from fagl_bench.sim.objects import ObjectKind


@dataclass(frozen=True)
class Pose:
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]  # quaternion x, y, z, w


class World:
    """One PyBullet client with the tray, the table and the parts currently in the scene."""

    def __init__(self, config: WorldConfig = DEFAULT_WORLD):
        self.config = config
        self.client = connect()
        self.parts: dict[int, ObjectKind] = {}
        self.steps = 0  # simulation steps taken, and the wall time they took (for throughput)
        self.physics_s = 0.0
        self.reset()

    # --- building ---------------------------------------------------------------------------

    def reset(self) -> None:
        """Remove everything and rebuild the empty tray with the fixed physics settings."""
        c, phys = self.client, self.config.physics
        c.resetSimulation()
        c.setPhysicsEngineParameter(
            fixedTimeStep=phys.time_step_s,
            numSolverIterations=phys.solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=phys.deterministic_overlapping_pairs,
            enableConeFriction=phys.cone_friction,
            solverResidualThreshold=phys.solver_residual_threshold,
        )
        c.setGravity(0, 0, phys.gravity)
        self.parts = {}
        self._shapes: dict[tuple[str, str], tuple[int, int]] = {}
        self.static_bodies = self._build_tray()

    def _build_tray(self) -> tuple[int, ...]:
        """A dark tray whose walls stand one pixel outside the workspace, on a table.

        The table is invisible (it only catches a part that leaves the tray): the CPU renderer's
        time grows with the screen area that geometry covers, and a drawn table doubles it.
        """
        phys = self.config.physics
        x_min, x_max, y_min, y_max = self.config.workspace.bounds
        cx, cy = (x_min + x_max) / 2, (y_min + y_max) / 2
        inner = (x_max - x_min) / 2 + self.config.workspace.resolution_m
        wall, floor_half_z, h = 0.01, 0.01, phys.tray_wall_height_m / 2
        outer = inner + wall

        tray = phys.tray_color
        return (
            self.add_static_box([0.6, 0.6, 0.02], [cx, cy, -2 * floor_half_z - 0.02]),  # the table
            self.add_static_box([outer, outer, floor_half_z], [cx, cy, -floor_half_z], tray),
            self.add_static_box([wall / 2, outer, h], [cx - inner - wall / 2, cy, h], tray),
            self.add_static_box([wall / 2, outer, h], [cx + inner + wall / 2, cy, h], tray),
            self.add_static_box([inner, wall / 2, h], [cx, cy - inner - wall / 2, h], tray),
            self.add_static_box([inner, wall / 2, h], [cx, cy + inner + wall / 2, h], tray),
        )

    def add_static_box(self, half_extents, position, color=None) -> int:
        """A fixed box with the tray's surface properties (drawn only if it has a color)."""
        c, phys = self.client, self.config.physics
        col = c.createCollisionShape(p.GEOM_BOX, halfExtents=half_extents)
        vis = -1 if color is None else c.createVisualShape(p.GEOM_BOX, halfExtents=half_extents, rgbaColor=color)
        body = c.createMultiBody(0, col, vis, basePosition=position)
        if color is None:  # PyBullet draws a shape without a visual in white: make it invisible
            c.changeVisualShape(body, -1, rgbaColor=[0, 0, 0, 0])
        c.changeDynamics(
            body,
            -1,
            lateralFriction=phys.tray_lateral_friction,
            spinningFriction=phys.tray_spinning_friction,
            rollingFriction=phys.tray_rolling_friction,
        )
        return body

    def add_part(
        self,
        kind: ObjectKind,
        position: tuple[float, float, float],
        orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0),
        color: tuple[float, float, float, float] | None = None,
    ) -> int:
        """Spawn a part with its centre of mass at `position`; returns its body id."""
        c = self.client
        if kind.urdf_path is not None and kind.scale != 1.0:  # fitted: geometry, mass and inertia scaled
            body = c.loadURDF(str(kind.urdf_path), position, orientation, globalScaling=kind.scale)
            for link, (mass, inertia) in zip(range(-1, c.getNumJoints(body)), kind.link_dynamics):
                scaled = tuple(i * kind.scale**5 for i in inertia)
                c.changeDynamics(body, link, mass=mass * kind.scale**3, localInertiaDiagonal=scaled)
        elif kind.urdf_path is not None:
            body = c.loadURDF(str(kind.urdf_path), basePosition=position, baseOrientation=orientation)
        else:
            col, vis = self._shape_of(kind)
            body = c.createMultiBody(kind.mass_kg, col, vis, basePosition=position, baseOrientation=orientation)
            if kind.inertia_diag is not None:
                c.changeDynamics(body, -1, localInertiaDiagonal=kind.inertia_diag)
        lateral, spinning, rolling = kind.friction
        c.changeDynamics(
            body,
            -1,
            lateralFriction=lateral,
            spinningFriction=spinning,
            rollingFriction=rolling,
            activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING,
        )
        rgba = color if color is not None else kind.color
        if rgba is not None:
            c.changeVisualShape(body, -1, rgbaColor=rgba)
        self.parts[body] = kind
        return body

    def _shape_of(self, kind: ObjectKind) -> tuple[int, int]:
        key = (kind.set_name, kind.name)
        if key not in self._shapes:
            c = self.client
            col = c.createCollisionShape(p.GEOM_MESH, fileName=str(kind.collision_path))
            vis = c.createVisualShape(p.GEOM_MESH, fileName=str(kind.visual_path))
            self._shapes[key] = (col, vis)
        return self._shapes[key]

    def remove_part(self, body: int) -> None:
        self.client.removeBody(body)
        del self.parts[body]

    def parts_in_workspace(self) -> list[int]:
        """Parts whose centre lies over the workspace (not fallen out of the tray)."""
        x_min, x_max, y_min, y_max = self.config.workspace.bounds
        inside = []
        for body in self.parts:
            x, y, z = self.pose(body).position
            if x_min <= x <= x_max and y_min <= y <= y_max and z > -0.01:
                inside.append(body)
        return inside

    def remove_body(self, body: int) -> None:
        """Remove a body that is not a part (a temporary fixture)."""
        self.client.removeBody(body)

    # --- stepping ---------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        start = time.perf_counter()
        for _ in range(n):
            self.client.stepSimulation()
        self.steps += n
        self.physics_s += time.perf_counter() - start

    def settle(self, max_steps: int | None = None, check_every: int = 12) -> int:
        """Step until every part is at rest (or the step cap), then let the resting parts sleep.

        Sleeping parts cost almost nothing per step until something touches them (Bullet wakes
        them on contact); without it a resting pile of 12 parts costs about 4 ms per step.
        Returns the steps taken.
        """
        phys = self.config.physics
        cap = phys.settle_max_steps if max_steps is None else max_steps
        steps = 0
        while steps < cap:
            self.step(check_every)
            steps += check_every
            if self.at_rest():
                self.sleep_parts()
                break
        return steps

    def sleep_parts(self) -> None:
        for body in self.parts:
            self.client.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_SLEEP)

    def at_rest(self) -> bool:
        phys = self.config.physics
        for body in self.parts:
            lin, ang = self.client.getBaseVelocity(body)
            if np.linalg.norm(lin) > phys.settle_linear_mps or np.linalg.norm(ang) > phys.settle_angular_rps:
                return False
        return True

    # --- reading ----------------------------------------------------------------------------

    def pose(self, body: int) -> Pose:
        pos, orn = self.client.getBasePositionAndOrientation(body)
        return Pose(tuple(pos), tuple(orn))

    def bounds(self, body: int) -> tuple[np.ndarray, np.ndarray]:
        """Tight world-frame bounds of a part, from its collision vertices at the current pose.

        (PyBullet's AABB of a rotated compound is loose by up to centimetres.)
        """
        points = self.parts[body].points
        if points is None:
            lo, hi = self.client.getAABB(body)
            return np.asarray(lo), np.asarray(hi)
        pos, orn = self.client.getBasePositionAndOrientation(body)
        rot = np.asarray(self.client.getMatrixFromQuaternion(orn)).reshape(3, 3)
        world_points = points @ rot.T + np.asarray(pos)
        return world_points.min(axis=0), world_points.max(axis=0)

    def touching(self, a: int, b: int) -> bool:
        return len(self.client.getContactPoints(a, b)) > 0

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
