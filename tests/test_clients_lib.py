"""The README's "Use with other libraries" lines, as written there.

stable-baselines3 builds a task from its id string (``PPO("MlpPolicy", id)``, asking for
``render_mode="rgb_array"``), Gymnasium's ``make`` and ``make_vec`` take the id or its
``module:id`` form, and the point-mass ids vectorise natively.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the MinJerk ids)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["MinJerk/PointReach1D-v0", "MinJerk/ArmReach-v0"])
def test_sb3_ppo_learns_from_the_id_string(env_id):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", env_id, n_steps=64, batch_size=64, n_epochs=1, seed=0)
    model.learn(total_timesteps=64)
    assert model.num_timesteps == 64
    action, _ = model.predict(model.env.reset(), deterministic=True)
    assert model.env.action_space.contains(action[0])


def test_gymnasium_make_takes_the_module_id_form():
    env = gym.make("envs:MinJerk/PointReach1D-v0")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs) and np.isfinite(reward)
    env.close()


def test_gymnasium_make_vec_of_a_point_mass_id_is_its_native_vector_env():
    venv = gym.make_vec("MinJerk/PointReach2D-v0", num_envs=8)
    assert type(venv).__name__ == "PointReachVectorEnv"
    obs, _ = venv.reset(seed=0)
    obs, rewards, terminated, truncated, infos = venv.step(venv.action_space.sample())
    assert obs.shape[0] == 8 and rewards.shape == (8,)
    venv.close()


def test_gymnasium_make_vec_sync_of_an_arm_id():
    venv = gym.make_vec("envs:MinJerk/ArmReach-v0", num_envs=2, vectorization_mode="sync")
    obs, _ = venv.reset(seed=0)
    obs, rewards, terminated, truncated, infos = venv.step(venv.action_space.sample())
    assert obs.shape[0] == 2 and rewards.shape == (2,)
    venv.close()
