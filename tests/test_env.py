import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

from fagl_bench.envs import ENV_ID, RestorativeGraspEnv


def test_env_passes_the_gymnasium_checker_with_the_papers_spaces():
    env = RestorativeGraspEnv(scenario="single", objects="blocks")
    try:
        check_env(env, skip_render_check=True)  # raises on any break of the Env API
        # 224 x 224 heightmaps at 2 mm a cell, color and depth up to 0.25 m; a cell and one of 18 angles
        assert env.observation_space["color"].shape == (224, 224, 3)
        assert env.observation_space["depth"].shape == (224, 224) and env.observation_space["depth"].high.max() == 0.25
        assert env.action_space.nvec.tolist() == [224, 224, 18]
    finally:
        env.close()


def test_env_is_registered_and_rewards_with_the_feedback():
    from baselines.references import OracleMethod
    from fagl_bench.methods import MethodContext
    from fagl_bench.types import Observation

    env = gym.make(ENV_ID, scenario="single", objects="seen")
    try:
        obs, info = env.reset(seed=4)
        assert obs["color"].shape == (224, 224, 3) and obs["depth"].dtype == np.float32
        assert 0 <= info["scene_seed"] < 1_000_000  # a training scene, never a test scene
        oracle = OracleMethod(MethodContext(world=env.unwrapped.world))  # a grasp that lifts the part
        row, col, angle = oracle.act(Observation(obs["color"], obs["depth"])).pixel
        obs, reward, terminated, truncated, info = env.step(np.array([row, col, angle]))
        assert info["g"] and terminated and not truncated  # the single part was carried out
        p = info["deg_local_tol"]  # the default normalization
        # Eq. 8 with C = (0, 1/4, 1/2, 3/4): 1 at P = 0, then 3/4, 1/2, 1/4 up to each c_i, 0 beyond
        expected = 1.0 if p == 0 else next((1 - c for c in (0.25, 0.5, 0.75) if p <= c), 0.0)
        assert info["adg"] == 1 - p and info["adg_hat"] == expected and info["deg_union"] > p
        assert reward == (1.0 + info["adg_hat"] if info["adg"] > 0.25 else 0.5)  # Eq. 9 with r = 1, e = 0.5
        obs, info = env.reset(seed=5)
        obs, reward, terminated, truncated, info = env.step(np.array([223, 0, 0]))  # the empty corner
        assert not info["g"] and reward == 0.0 and not terminated
    finally:
        env.close()


def test_env_truncates_after_the_protocol_failure_limit():
    env = RestorativeGraspEnv(scenario="scattered", objects="seen")
    try:
        env.reset(seed=1)
        ends = [env.step(np.array([223, 0, 0]))[2:4] for _ in range(10)]
        assert ends[-1] == (False, True) and all(end == (False, False) for end in ends[:-1])
    finally:
        env.close()
