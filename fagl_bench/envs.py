"""A Gymnasium environment over the same world, so other RL libraries can use the scenes.

Registered as ``fagl_bench/RestorativeGrasp-v0`` when this module is imported.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from fagl_bench.config import DEFAULT_WORLD, TEST_SEED_BASE, RssConfig
from fagl_bench.errors import FaglError
from fagl_bench.methods import N_ANGLES
from fagl_bench.names import SUCCESS_RULES, check_noise
from fagl_bench.norms import DEFAULT_DEG_NORM
from fagl_bench.protocol.episode import PROTOCOL, Episode
from fagl_bench.quality import FeedbackConfig
from fagl_bench.scenario import load_scenario
from fagl_bench.sim.camera import Camera
from fagl_bench.sim.objects import load_object_set
from fagl_bench.sim.rss import RestorativeExecutor
from fagl_bench.sim.scenes import generate_scene
from fagl_bench.sim.world import World

ENV_ID = "fagl_bench/RestorativeGrasp-v0"


class RestorativeGraspEnv(gym.Env):
    """Grasp parts out of a tray; every grasp is executed with the restorative manipulation.

    ## Observation
    A dict: ``color`` (224, 224, 3) uint8 color heightmap and ``depth`` (224, 224) float32
    depth heightmap in metres above the tray floor (0 to 0.25).

    ## Action
    ``MultiDiscrete([224, 224, 18])``: heightmap row, column, and angle index (20 deg steps).
    The fingertips go 22 mm below the surface seen at that pixel.

    ## Reward
    The ADG-augmented feedback of Eq. 9: 0 for a failed grasp, e = 0.5 for a successful one
    that destroyed the scene beyond the tolerance, r + A_hat otherwise.

    ## Episode End
    Terminated when no part is left in the workspace; truncated after 10 failed grasps in a row
    (the evaluation protocol's episode, `fagl_bench.protocol.episode`). Each episode is a fresh scene
    drawn from training seeds (below the test seeds) by ``self.np_random``.

    ``success`` is the success rule that sets g (``strict`` or ``paper``, as ``--success``);
    ``camera_noise`` the depth noise of the camera (``none``, ``norm``, ``trans``, ``dex`` or
    ``kinect``, as ``--camera-noise``), drawn from the episode's scene seed.

    ## Info
    ``g``, ``outcome``, DEG under every normalization (``deg_union``, ..., ``deg_local_tol``),
    ``adg``, ``adg_hat`` of the last grasp.

    ## Version History
    * v0: first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 1}

    def __init__(
        self,
        scenario: str = "single",
        objects: str = "blocks",
        delta: float = 1.0,
        deg_norm: str = DEFAULT_DEG_NORM,
        render_mode: str | None = None,
        success: str = "strict",
        camera_noise: str = "none",
    ):
        if success not in SUCCESS_RULES:
            raise FaglError(f"unknown success rule '{success}': choose {' or '.join(SUCCESS_RULES)}")
        self.scenario = load_scenario(scenario)
        self.objects = load_object_set(objects)
        self.render_mode = render_mode
        n = DEFAULT_WORLD.workspace.pixels
        self.observation_space = spaces.Dict(
            {
                "color": spaces.Box(0, 255, (n, n, 3), np.uint8),
                "depth": spaces.Box(0.0, DEFAULT_WORLD.workspace.max_height_m, (n, n), np.float32),
            }
        )
        self.action_space = spaces.MultiDiscrete([n, n, N_ANGLES])
        self.world = World(DEFAULT_WORLD)
        self.camera = Camera(DEFAULT_WORLD.camera)
        rss = RssConfig(success=success)
        self.executor = RestorativeExecutor(self.world, self.camera, config=rss, noise=check_noise(camera_noise))
        self.labels = FeedbackConfig(delta=delta, deg_norm=deg_norm)
        self._episode: Episode | None = None

    def _obs(self) -> dict:
        maps = self._episode.maps
        return {"color": maps.color.copy(), "depth": maps.depth.copy()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        scene_seed = int(self.np_random.integers(0, TEST_SEED_BASE))  # training seeds only
        generate_scene(self.world, self.camera, self.scenario, self.objects, scene_seed)
        self._episode = Episode(self.executor, protocol=PROTOCOL, scene_seed=scene_seed)
        return self._obs(), {"scene_seed": scene_seed}

    def step(self, action):
        row, col, angle = (int(a) for a in action)
        episode = self._episode
        attempt = episode.step(self.executor.grasp_at(episode.maps, row, col, angle, N_ANGLES)).attempt
        label = self.labels.label(attempt)
        terminated = episode.cleared
        truncated = not terminated and episode.given_up
        info = {
            "g": attempt.g,
            "outcome": attempt.outcome,
            **attempt.deg.columns(),
            "adg": label.adg,
            "adg_hat": label.adg_hat,
        }
        return self._obs(), float(label.feedback), terminated, truncated, info

    def render(self):
        if self.render_mode == "rgb_array" and self._episode is not None:
            return self._episode.maps.color.copy()
        return None

    def close(self):
        if self.world is not None:
            self.world.close()
            self.world = None


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point=RestorativeGraspEnv)
