import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

from fagl_bench.envs import ENV_ID, RestorativeGraspEnv


def test_env_passes_the_gymnasium_checker():
    env = RestorativeGraspEnv(scenario="single", objects="blocks")
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_env_is_registered_and_rewards_with_the_feedback():
    env = gym.make(ENV_ID, scenario="single", objects="seen")
    try:
        obs, info = env.reset(seed=4)
        assert obs["color"].shape == (224, 224, 3) and obs["depth"].dtype == np.float32
        rows, cols = np.nonzero(obs["depth"] > 0.003)
        k = len(rows) // 2
        obs, reward, terminated, truncated, info = env.step(np.array([rows[k], cols[k], 0]))
        assert reward == (0.0 if not info["g"] else reward)
        assert info["g"] or reward == 0.0
        if info["g"]:
            assert reward >= 0.5 and terminated  # the single part was carried out
    finally:
        env.close()
