"""The restorative manipulation of Section IV-D (docs/design.md#restorative-manipulation), executed for every grasp.

(1) move to T^l, `l` above T, rotated to phi; (2) descend to T; close; check success by the
finger distance; (3) lift back to T^l along the same line, g = 1 if the part is still held;
(4) put it back along the inverse trajectory, open, retreat to T^l and out of the camera's view,
let the scene settle and capture O^+; (5) grasp it again and (6) carry it out of the workspace.
On failure the gripper retreats home. DEG compares the color heightmaps of O^- and O^+.

Two success rules (`RssConfig.success`, docs/design.md#success-rules). `strict`, the default: g = 1 iff
exactly one part rose, the fingers still hold it at T^l, and it is still held when the put-back
reaches T. `paper`, the paper's own check by the finger distance after the lift: g = 1 iff at
T^l the fingers stopped apart, each touching a part that rose, so a double pick (one part in each
finger counts) and a part lost on the way back down are successes. Under either rule whatever
rose is put back together, and of a double pick the grasped part is the lifted one nearest T:
the others count as disturbed (they moved). Under `paper` the carry-out takes out every part its
re-grasp lifts, as a robot drops what it holds in the bin (under `strict` only the grasped part
was held).

The executor measures and labels nothing: an `Attempt` holds g, the outcome, DEG under every
normalization and the simulator's truth; `quality.FeedbackConfig.label` makes ADG and feedback.

Free-space moves far above the scene (home to above T and back) jump there directly; every move
near the parts is simulated, capped in steps.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from fagl_bench.config import RssConfig
from fagl_bench.errors import FaglError
from fagl_bench.pixel_grasp import grasp_at_pixel
from fagl_bench.quality import MEDIAN_PX, Jaws, deg
from fagl_bench.sim.antipodal import mu_min
from fagl_bench.sim.camera import Camera, Heightmaps, median_filtered, noisy_part_cells, observe, project_heightmaps
from fagl_bench.sim.gripper import Gripper, GripperConfig
from fagl_bench.sim.noise import CameraNoise
from fagl_bench.sim.world import World
from fagl_bench.types import Attempt, Disturbance, Grasp, Observation


def succeeded(outcome: str, holding: bool, rule: str) -> bool:
    """g under a success rule: `holding` is whether the fingers held something at T^l."""
    if rule == "paper":
        return holding
    return outcome == "success"


class Outcome:
    """What the restorative manipulation did: the measured attempt, O^- and O^+ it was measured
    on, and the scene as the next grasp will see it. That last view is rendered when it is first
    asked for, so a scene that ends with this grasp (cleared, given up, its attempts counted)
    costs no render; nothing moves the world in between, so it is the same view."""

    def __init__(
        self, attempt: Attempt, before: Heightmaps, after: Heightmaps, next_view: Callable[[], Heightmaps] | None = None
    ):
        self.attempt, self.before, self.after = attempt, before, after
        self._next_view, self._next = next_view, None if next_view else after

    @property
    def next(self) -> Heightmaps:
        if self._next is None:
            self._next = self._next_view()
        return self._next


class RestorativeExecutor:
    """Runs grasps in a world with the restorative sampling strategy and scores them."""

    def __init__(
        self,
        world: World,
        camera: Camera,
        gripper: GripperConfig | None = None,
        config: RssConfig | None = None,
        noise: str = "none",
    ):
        self.world = world
        self.camera = camera
        self.gripper_config = gripper or GripperConfig()
        self.config = config or RssConfig()
        self.noise = CameraNoise.of(noise, camera.config)  # what the camera adds to every frame (sim/noise.py)
        self.gripper: Gripper | None = None
        self.render_s = 0.0
        self._scene: int | None = None
        self._frames = 0  # frames taken of the scene so far: each noise draw's index
        self._smooth: tuple[Heightmaps, Heightmaps] | None = None  # a frame and its median-filtered maps

    # --- scenes and observations ---------------------------------------------------------

    def attach(self, scene_seed: int | None = None) -> None:
        """Add the gripper to a freshly built scene (World.reset removes it with everything);
        the scene's seed seeds a noisy camera's draws."""
        if self.noise.on and scene_seed is None:
            raise FaglError(f"a camera with '{self.noise.model}' noise needs the scene's seed")
        self.gripper = Gripper(self.world, self.gripper_config)
        self._scene, self._frames, self._smooth = scene_seed, 0, None

    def observe(self) -> Heightmaps:
        start = time.perf_counter()
        if self.noise.on:
            frame = self.camera.capture(self.world.client)
            frame = replace(frame, depth=self.noise.apply(frame.depth, self._scene, self._frames))
            self._frames += 1
            maps = project_heightmaps(frame, self.camera, self.world.config.workspace)
        else:
            maps = observe(self.world, self.camera)
        self.render_s += time.perf_counter() - start
        return maps

    def median_heightmaps(self, maps: Heightmaps) -> Heightmaps:
        """The heightmaps of the same frame with its depth image median-filtered (the `-med` DEG);
        the last frame's are kept, since a failure's O^+ is the next attempt's O^-."""
        if self._smooth is None or self._smooth[0] is not maps:
            capture = median_filtered(maps.capture, MEDIAN_PX)
            self._smooth = maps, project_heightmaps(capture, self.camera, self.world.config.workspace)
        return self._smooth[1]

    def observation(self, maps: Heightmaps) -> Observation:
        """What a method sees of a frame; through a noisy camera, with the part cells read off its
        median-filtered heightmaps (docs/design.md#noisy-part-cells). The methods never see those maps."""
        if not self.noise.on:
            return Observation(color=maps.color, depth=maps.depth)
        return Observation(maps.color, maps.depth, noisy_part_cells(self.median_heightmaps(maps).depth))

    def grasp_at(self, maps_or_obs, row: int, col: int, angle_index: int, n_angles: int = 18) -> Grasp:
        """The grasp at a heightmap pixel and angle channel: fingertips `grasp_depth` below the
        surface seen at that pixel (never lower than `min_tip_height`), jaws fully open."""
        return grasp_at_pixel(
            maps_or_obs.depth, row, col, angle_index, n_angles, self.world.config.workspace, self.gripper_config
        )

    def jaws(self, grasp: Grasp) -> Jaws:
        """The grasp's open jaws on the heightmap grid, where DEG looks for the grasped part."""
        row, col = self.world.config.workspace.pixel_of(grasp.x, grasp.y)
        cfg = self.gripper_config
        return Jaws(int(row), int(col), grasp.phi, min(grasp.omega, cfg.max_opening_m), cfg.finger_width_m)

    # --- one attempt -----------------------------------------------------------------------

    def execute(self, grasp: Grasp, before: Heightmaps) -> Outcome:
        if self.gripper is None:
            self.attach()
        world, gripper, cfg = self.world, self.gripper, self.config
        steps0, physics0, render0, start = world.steps, world.physics_s, self.render_s, time.perf_counter()
        poses_before = {b: world.pose(b) for b in world.parts}
        friction = mu_min(world, grasp, self.gripper_config)  # truth, measured before anything moves

        t = np.array([grasp.x, grasp.y, grasp.z])
        t_l = t + np.array([0.0, 0.0, self.gripper_config.lift_height_m])
        above = np.array([grasp.x, grasp.y, max(t_l[2], float(before.depth.max()) + cfg.clearance_m)])
        gripper.open(instant=True)
        gripper.teleport(above, grasp.phi)
        outcome, target, holding = self._pick(t, t_l, above, poses_before)
        if outcome in ("success", "multi_pick"):  # something rose to T^l: put it back gently
            put_back = self._put_back(t, t_l, target)
            outcome = put_back if outcome == "success" else outcome
        else:
            gripper.open()
            gripper.move_line(t_l if gripper.tcp[2] < t_l[2] else gripper.tcp, cfg.move_steps)
        g = succeeded(outcome, holding, cfg.success)
        self._go_home()
        world.settle(cfg.settle_steps)
        after = self.observe()
        moved = disturbance(world, poses_before, exclude=target if g else None)
        grasped_kind = world.parts[target].name if g else None
        carried = False
        if g:
            carried = self._carry_out(t, t_l, grasp.phi, target)
            world.settle(cfg.settle_steps)

        region = self.jaws(grasp).region(before.depth.shape, world.config.workspace.resolution_m)
        smooth_before, smooth_after = (self.median_heightmaps(maps) for maps in (before, after))
        median = (smooth_before.color, smooth_after.color, smooth_before.depth)
        attempt = Attempt(
            grasp=grasp,
            g=g,
            outcome=outcome,
            deg=deg(before.color, after.color, before.depth, region, median),
            disturbance=moved,
            grasped_kind=grasped_kind,
            carried_out=carried,
            sim_steps=world.steps - steps0,
            physics_s=world.physics_s - physics0,
            render_s=self.render_s - render0,
            total_s=time.perf_counter() - start,
            mu_min=friction,
        )
        return Outcome(attempt, before, after, self.observe if g else None)

    def _pick(self, t, t_l, above, poses_before) -> tuple[str, int | None, bool]:
        """Steps (1)-(3): approach, descend, close, lift. Returns the outcome, the grasped part
        (of several lifted, the one nearest T) and whether the fingers hold something at T^l."""
        gripper, cfg = self.gripper, self.config
        if above[2] > t_l[2] + 1e-6 and gripper.move_line(t_l, cfg.move_steps, guard=True) == "blocked":
            return "collision", None, False
        if gripper.move_line(t, cfg.move_steps, guard=True) == "blocked":
            return "collision", None, False
        if gripper.close() < 0.001:
            return "no_contact", None, False
        gripper.move_line(t_l, cfg.move_steps)
        lifted = [
            b
            for b in self.world.parts
            if self.world.pose(b).position[2] - poses_before[b].position[2] > cfg.lift_check_m
        ]
        touching = gripper.bodies_in_contact()
        held = touching[0] & touching[1] & set(self.world.parts)  # parts touched by both fingers
        opened = gripper.opening() >= 0.001
        # the paper's check: the fingers stopped apart, each on something that rose
        holding = opened and bool(touching[0] & set(lifted)) and bool(touching[1] & set(lifted))
        if len(lifted) > 1:
            nearest = min(lifted, key=lambda b: np.hypot(*np.subtract(poses_before[b].position[:2], t[:2])))
            return "multi_pick", nearest, holding
        if not lifted or not held or not opened:
            return "slip_on_lift", None, False
        return "success", lifted[0], True

    def _put_back(self, t, t_l, target) -> str:
        """Step (4): back down the same line, open, retreat to T^l."""
        gripper, cfg = self.gripper, self.config
        gripper.move_line(t, cfg.move_steps)
        still_held = target in gripper.held_bodies()
        gripper.open()
        gripper.move_line(t_l, cfg.move_steps)
        return "success" if still_held else "lost_on_place"

    def _go_home(self) -> None:
        gripper = self.gripper
        gripper.open(instant=True)
        gripper.teleport(np.array(self.gripper_config.home), 0.0)

    def _carry_out(self, t, t_l, phi, target) -> bool:
        """Steps (5)-(6): grasp the part again and take it out of the workspace.

        Returns whether the re-grasp held it. A part that the re-grasp misses is removed all the
        same (the paper's robot would simply try again), so the scene always loses that part.
        """
        gripper, cfg = self.gripper, self.config
        world = self.world
        gripper.teleport(t_l, phi)  # the gripper left T^l free moments ago
        heights = {b: world.pose(b).position[2] for b in world.parts}
        ok, rose = False, []
        reached = gripper.move_line(t, cfg.move_steps, guard=True) != "blocked"
        if reached and gripper.close() >= 0.001:
            gripper.move_line(t_l, cfg.move_steps)
            rose = [b for b in world.parts if world.pose(b).position[2] - heights[b] > cfg.lift_check_m]
            ok = target in (rose if cfg.success == "paper" else gripper.held_bodies())
        for body in rose if cfg.success == "paper" else []:  # a double pick leaves the scene whole
            if body != target:
                world.remove_part(body)
        world.remove_part(target)
        self._go_home()
        return ok


def disturbance(world: World, poses_before: dict, exclude: int | None = None) -> Disturbance:
    """How far every part except `exclude` moved since `poses_before` (mm and degrees), and the
    whole scene's motion: the largest distance any corner of each part's box moved, summed over
    every part still there (the grasped one included), in mm; and that of `exclude` alone."""
    moved, rotated, scene, grasped = [], [], 0.0, float("nan")
    for body, before in poses_before.items():
        if body not in world.parts:
            continue
        now = world.pose(body)
        motion = corner_motion_mm(world, world.parts[body], before, now)
        scene += motion
        if body == exclude:
            grasped = motion
            continue
        moved.append(float(np.linalg.norm(np.subtract(now.position, before.position)) * 1000))
        rotated.append(quaternion_angle_deg(before.orientation, now.orientation))
    return Disturbance(tuple(moved), tuple(rotated), scene_motion_mm=scene, grasped_mm=grasped)


def corner_motion_mm(world: World, kind, before, after) -> float:
    """The largest displacement of the 8 corners of a part's box between two poses (mm)."""
    lo, hi = np.asarray(kind.bounds_m[0]), np.asarray(kind.bounds_m[1])
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    points = []
    for pose in (before, after):
        rot = np.asarray(world.client.getMatrixFromQuaternion(pose.orientation)).reshape(3, 3)
        points.append(corners @ rot.T + np.asarray(pose.position))
    return float(np.linalg.norm(points[1] - points[0], axis=1).max() * 1000)


def quaternion_angle_deg(q1, q2) -> float:
    """The angle of the rotation between two orientations, degrees."""
    dot = abs(float(np.dot(q1, q2)))
    return float(np.degrees(2 * np.arccos(min(1.0, dot))))
