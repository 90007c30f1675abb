"""A parallel-jaw gripper (85 mm opening) on a floating base driven by a fixed constraint.

The UR3 arm of the paper is not modelled: the gripper's palm is moved by changing the pivot of a
JOINT_FIXED constraint step by step along straight lines, which is what a well-tuned arm
controller does to its tool frame. The two fingers are prismatic, force-limited and kept
centred (a finger may lead the other by at most `center_lead_m`, like a linkage that couples
them), and carry high-friction pads.

Frames: the tool centre point (TCP) is the midpoint between the two fingertips' lower edges; the
fingers close along the gripper's local X axis; a grasp angle phi rotates the gripper about the
world Z axis.
"""

from __future__ import annotations

import numpy as np

from fagl_bench.config import GripperConfig
from fagl_bench.sim.bullet import p


class Gripper:
    """The gripper body in a world; all motion goes through `step` so every loop is step-capped."""

    def __init__(self, world, config: GripperConfig | None = None):
        self.world = world
        self.config = config = config or GripperConfig()
        self._closing = False
        self.body, self.fingers = self._build()
        self.constraint = world.client.createConstraint(
            self.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], self._palm_position(np.array(config.home))
        )
        self._pose = (np.array(config.home, dtype=float), 0.0)
        self.teleport(np.array(config.home), 0.0)
        self.open(instant=True)

    # --- construction --------------------------------------------------------------------

    def _build(self) -> tuple[int, tuple[int, int]]:
        c, cfg = self.world.client, self.config
        palm = c.createCollisionShape(p.GEOM_BOX, halfExtents=cfg.palm_half_extents_m)
        palm_vis = c.createVisualShape(p.GEOM_BOX, halfExtents=cfg.palm_half_extents_m, rgbaColor=[0.25, 0.25, 0.3, 1])
        half = [cfg.finger_thickness_m / 2, cfg.finger_width_m / 2, cfg.finger_length_m / 2]
        finger = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        finger_vis = c.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.9, 0.5, 0.1, 1])
        # finger centres when open: inner faces at +-max_opening/2, hanging below the palm
        x_open = cfg.max_opening_m / 2 + cfg.finger_thickness_m / 2
        z_finger = -cfg.palm_half_extents_m[2] - cfg.finger_length_m / 2
        body = c.createMultiBody(
            baseMass=cfg.palm_mass_kg,
            baseCollisionShapeIndex=palm,
            baseVisualShapeIndex=palm_vis,
            basePosition=[0, 0, 1.0],
            linkMasses=[cfg.finger_mass_kg] * 2,
            linkCollisionShapeIndices=[finger, finger],
            linkVisualShapeIndices=[finger_vis, finger_vis],
            linkPositions=[[-x_open, 0, z_finger], [x_open, 0, z_finger]],
            linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 0],
            linkJointTypes=[p.JOINT_PRISMATIC] * 2,
            linkJointAxis=[[1, 0, 0], [-1, 0, 0]],  # positive travel closes each finger
        )
        c.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING)
        travel = cfg.max_opening_m / 2
        for link in (0, 1):
            c.changeDynamics(
                body,
                link,
                lateralFriction=cfg.pad_friction,
                spinningFriction=0.002,
                jointLowerLimit=0.0,
                jointUpperLimit=travel,
            )
        return body, (0, 1)

    def _palm_position(self, tcp: np.ndarray) -> np.ndarray:
        """Palm centre above a TCP position (the palm is level, fingers pointing down)."""
        cfg = self.config
        return tcp + np.array([0.0, 0.0, cfg.finger_length_m + cfg.palm_half_extents_m[2]])

    @staticmethod
    def _orientation(phi: float) -> tuple[float, float, float, float]:
        return (0.0, 0.0, float(np.sin(phi / 2)), float(np.cos(phi / 2)))

    # --- reading ---------------------------------------------------------------------------

    @property
    def tcp(self) -> np.ndarray:
        pos, _ = self.world.client.getBasePositionAndOrientation(self.body)
        cfg = self.config
        return np.asarray(pos) - np.array([0.0, 0.0, cfg.finger_length_m + cfg.palm_half_extents_m[2]])

    def finger_positions(self) -> tuple[float, float]:
        states = self.world.client.getJointStates(self.body, list(self.fingers))
        return states[0][0], states[1][0]

    def opening(self) -> float:
        """Distance between the two finger pads, metres."""
        left, right = self.finger_positions()
        return self.config.max_opening_m - left - right

    def bodies_in_contact(self) -> dict[int, set[int]]:
        """Bodies touching each finger link: {link: {body, ...}}."""
        touching: dict[int, set[int]] = {0: set(), 1: set()}
        for contact in self.world.client.getContactPoints(bodyA=self.body):
            if contact[3] in touching:
                touching[contact[3]].add(contact[2])
        return touching

    def held_bodies(self) -> set[int]:
        """Parts touched by both fingers."""
        touching = self.bodies_in_contact()
        return (touching[0] & touching[1]) & set(self.world.parts)

    def touching(self) -> set[int]:
        """Every body in contact with any part of the gripper."""
        return {c[2] for c in self.world.client.getContactPoints(bodyA=self.body)}

    # --- moving ----------------------------------------------------------------------------

    def teleport(self, tcp: np.ndarray, phi: float) -> None:
        """Jump through free space (no physics): only for moves far above the scene."""
        c = self.world.client
        palm = self._palm_position(np.asarray(tcp, dtype=float))
        orn = self._orientation(phi)
        c.resetBasePositionAndOrientation(self.body, palm.tolist(), orn)
        c.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0])
        c.changeConstraint(
            self.constraint,
            palm.tolist(),
            jointChildFrameOrientation=orn,
            maxForce=self.config.constraint_force_n,
            erp=0.9,
        )
        self._pose = (np.asarray(tcp, dtype=float), phi)

    def move_line(self, target: np.ndarray, max_steps: int, guard: bool = False, speed: float | None = None) -> str:
        """Move the TCP in a straight line at constant speed; returns "reached", "blocked" or "capped".

        With `guard`, the move stops as soon as the TCP lags its command by more than 4 mm (the
        fingers or palm ran into something).
        """
        c, cfg = self.world.client, self.config
        start, phi = self._pose
        target = np.asarray(target, dtype=float)
        distance = float(np.linalg.norm(target - start))
        step_len = (speed or cfg.move_speed_mps) * self.world.config.physics.time_step_s
        n = max(1, int(np.ceil(distance / step_len)))
        orn = self._orientation(phi)
        for i in range(1, min(n, max_steps) + 1):
            command = start + (target - start) * (i / n)
            c.changeConstraint(
                self.constraint,
                self._palm_position(command).tolist(),
                jointChildFrameOrientation=orn,
                maxForce=cfg.constraint_force_n,
                erp=0.9,
            )
            self._hold_fingers()
            self.world.step()
            self._pose = (command, phi)
            if guard and np.linalg.norm(self.tcp - command) > 0.004 and self.touching():
                self._pose = (self.tcp, phi)
                c.changeConstraint(
                    self.constraint,
                    self._palm_position(self._pose[0]).tolist(),
                    jointChildFrameOrientation=orn,
                    maxForce=cfg.constraint_force_n,
                    erp=0.9,
                )
                return "blocked"
        if n > max_steps:
            return "capped"
        for _ in range(max_steps - n):  # let the TCP catch up with the last command
            if np.linalg.norm(self.tcp - target) < 0.002:
                break
            self._hold_fingers()
            self.world.step()
        return "reached"

    def _hold_fingers(self) -> None:
        """Drive the fingers for one step: closing (squeezing) or opening, force-limited.

        While closing, a finger that leads the other by `center_lead_m` waits, so the jaws stay
        centred on the palm and a part caught off-centre is pushed to the middle.
        """
        cfg = self.config
        q = self.finger_positions()
        if self._closing:
            velocities = [cfg.finger_speed_mps if qi - min(q) < cfg.center_lead_m else 0.0 for qi in q]
        else:
            velocities = [-cfg.finger_speed_mps] * 2
        self.world.client.setJointMotorControlArray(
            self.body,
            list(self.fingers),
            p.VELOCITY_CONTROL,
            targetVelocities=velocities,
            forces=[cfg.finger_force_n] * 2,
        )

    def close(self, max_steps: int = 120) -> float:
        """Close until both fingers stop (on a part or fully shut); returns the pad distance.

        The fingers keep squeezing with the force limit afterwards, while the part is held.
        """
        self._closing = True
        still, previous = 0, self.finger_positions()
        for _ in range(max_steps):
            self._hold_fingers()
            self.world.step()
            current = self.finger_positions()
            still = still + 1 if max(abs(a - b) for a, b in zip(current, previous)) < 2e-5 else 0
            previous = current
            if still >= 4:
                break
        return self.opening()

    def open(self, max_steps: int = 90, instant: bool = False) -> None:
        self._closing = False
        if instant:
            for link in self.fingers:
                self.world.client.resetJointState(self.body, link, 0.0)
            self._hold_fingers()
            return
        for _ in range(max_steps):
            self._hold_fingers()
            self.world.step()
            if max(self.finger_positions()) < 0.0005:
                break
