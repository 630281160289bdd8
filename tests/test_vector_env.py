"""The native vector env agrees with the single env; the SB3 adapter trains."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import envs
from agents.vec_env import make_sb3_vec_env

COPIES = 4


def singles_and_vector(env_id, seed, mode=AutoresetMode.NEXT_STEP, **kwargs):
    vector = gym.make_vec(
        env_id,
        num_envs=COPIES,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
        **kwargs,
    )
    singles = [gym.make(env_id, **kwargs) for _ in range(COPIES)]
    vector_obs, _ = vector.reset(seed=seed)
    single_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    return vector, singles, vector_obs, np.stack(single_obs)


@pytest.mark.parametrize(
    "env_id,kwargs",
    [(env_id, {}) for env_id in envs.POINT_ENV_IDS]
    + [("MinJerk/PointReach2D-TargetJump-v0", {"jump_probability": 0.5})],
)
def test_vector_and_single_env_agree_step_by_step(env_id, kwargs):
    vector, singles, vector_obs, single_obs = singles_and_vector(env_id, 10, **kwargs)
    np.testing.assert_array_equal(vector_obs, single_obs)
    rng = np.random.default_rng(0)
    ended = [False] * COPIES
    for _ in range(130):  # over two episode boundaries
        actions = rng.uniform(-1.1, 1.1, (COPIES,) + vector.single_action_space.shape)
        obs, rewards, terminations, truncations, infos = vector.step(actions)
        for i, env in enumerate(singles):
            if ended[i]:  # NEXT_STEP autoreset: this step resets the copy
                expected_obs, _ = env.reset()
                expected = (expected_obs, 0.0, False)
                ended[i] = False
            else:
                expected_obs, reward, terminated, _, info = env.step(actions[i])
                expected = (expected_obs, reward, terminated)
                ended[i] = terminated
                if terminated:
                    for key in ("jerk_cost", "endpoint_error", "jerk_ratio", "sparc", "return"):
                        assert infos["metrics"][key][i] == pytest.approx(
                            info["metrics"][key], rel=1e-9, abs=1e-12
                        )
                    if "jump_time" in info["metrics"]:
                        assert infos["metrics"]["jump_time"][i] == pytest.approx(
                            info["metrics"]["jump_time"], nan_ok=True
                        )
            np.testing.assert_allclose(obs[i], expected[0], rtol=1e-6, atol=1e-6)
            # Same arithmetic up to the order of floating-point operations.
            assert rewards[i] == pytest.approx(expected[1], rel=1e-9, abs=1e-12)
            assert terminations[i] == expected[2]
        assert not truncations.any()


def test_same_step_autoreset_reports_the_final_observation():
    vector, singles, _, _ = singles_and_vector(
        "MinJerk/PointReach2D-v0", 0, AutoresetMode.SAME_STEP
    )
    actions = np.zeros((COPIES, 2))
    for _ in range(49):
        vector.step(actions)
    obs, _, terminations, _, infos = vector.step(actions)
    assert terminations.all()
    for i, env in enumerate(singles):
        for _ in range(49):
            env.step(actions[i])
        final, *_ = env.step(actions[i])
        np.testing.assert_allclose(infos["final_obs"][i], final, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(obs[i], env.reset()[0], rtol=1e-6, atol=1e-6)


def test_sb3_adapter_reproduces_the_single_env_and_trains():
    from stable_baselines3 import PPO

    venv = make_sb3_vec_env("MinJerk/PointReach1D-v0", num_envs=2, seed=7)
    obs = venv.reset()
    single = gym.make("MinJerk/PointReach1D-v0")
    np.testing.assert_array_equal(obs[1], single.reset(seed=8)[0])
    for _ in range(50):
        obs, rewards, dones, infos = venv.step(np.zeros((2, 1)))
    assert dones.all()
    assert set(infos[0]) >= {"terminal_observation", "metrics", "episode"}
    assert infos[0]["metrics"]["endpoint_error"] == pytest.approx(infos[0]["metrics"]["amplitude"])
    model = PPO(
        "MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, policy_kwargs={"net_arch": [8]}
    )
    model.learn(256)
    assert model.num_timesteps >= 256


def test_sb3_adapter_infos_hold_each_copys_terms_and_keep_them():
    env_id = "MinJerk/PointReach2D-TargetJump-v0"
    venv = make_sb3_vec_env(env_id, num_envs=COPIES, seed=4)
    venv.reset()
    vector, *_ = singles_and_vector(env_id, 4, AutoresetMode.SAME_STEP)  # copies seeded 4 + i
    actions = np.random.default_rng(0).uniform(-1, 1, size=(50, COPIES, 2))
    keys = {
        "reward_jerk",
        "reward_terminal",
        "reward_progress",
        "jerk_cost",
        "clipped_actions",
        "target_jumped",
    }
    kept = []
    for t in range(50):
        _, _, dones, infos = venv.step(actions[t])
        _, _, _, _, expected = vector.step(actions[t])
        for i in range(COPIES):
            assert set(infos[i]) >= keys
            for key in keys:
                assert infos[i][key] == expected[key][i].item()
            assert "episode" not in infos[i] or dones[i]
            assert infos[i].get("is_success") is None
        kept.append((infos, {key: expected[key].copy() for key in keys}))
    assert dones.all() and isinstance(infos[0], dict) and "episode" in infos[0]
    # infos of earlier steps still hold their own step's values
    for infos, expected in kept:
        for i in range(COPIES):
            assert dict(infos[i])["reward_jerk"] == expected["reward_jerk"][i]


def test_same_step_mode_gives_final_info_and_numpy_seeds_work():
    vector = gym.make_vec(
        "MinJerk/PointReach1D-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
    )
    vector.reset(seed=np.int64(3))
    for _ in range(50):
        _, _, terminations, _, infos = vector.step(np.zeros((2, 1)))
    assert terminations.all() and infos["_final_info"].all()
    assert infos["final_info"]["metrics"]["endpoint_error"][0] > 0
    with pytest.raises(ValueError, match="seed must be an int"):
        vector.reset(seed="three")


def test_info_dummy_vec_env_matches_sb3_dummy_vec_env_and_keeps_each_steps_infos():
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

    from agents.training import make_vec_env
    from agents.vec_env import InfoDummyVecEnv

    env_id = "MinJerk/ArmReach-TargetJump-v0"
    ours = make_vec_env(env_id, 2, seed=3)
    assert isinstance(ours, InfoDummyVecEnv)
    theirs = sb3_make_vec_env(env_id, n_envs=2, seed=3, env_kwargs={"render_mode": None})
    np.testing.assert_array_equal(ours.reset(), theirs.reset())
    actions = np.random.default_rng(0).uniform(-1, 1, size=(120, 2, 2))
    kept = []
    for t in range(120):
        obs, rewards, dones, infos = ours.step(actions[t])
        obs_b, rewards_b, dones_b, infos_b = theirs.step(actions[t])
        np.testing.assert_array_equal(obs, obs_b)
        np.testing.assert_array_equal(rewards, rewards_b)
        np.testing.assert_array_equal(dones, dones_b)
        for i in range(2):
            assert infos[i].keys() == infos_b[i].keys()
            assert infos[i]["reward_jerk"] == infos_b[i]["reward_jerk"]
            if dones[i]:
                np.testing.assert_array_equal(
                    infos[i]["terminal_observation"], infos_b[i]["terminal_observation"]
                )
                assert infos[i]["metrics"]["return"] == infos_b[i]["metrics"]["return"]
                kept.append((infos[i], dict(infos_b[i]["metrics"])))
        infos[0]["reward_jerk"] = "edited"  # edits the returned copy, not the env's buffer
        assert ours.buf_infos[0]["reward_jerk"] != "edited"
    assert len(kept) == 4  # two 50-step episodes per copy
    # the episode records of finished episodes survive the resets that followed them
    for info, metrics in kept:
        np.testing.assert_equal(dict(info["metrics"]), metrics)  # NaN where undefined
        assert info["trajectory"]["pos"].shape == (51, 2)
