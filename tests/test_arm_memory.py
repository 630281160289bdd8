"""Event memory of the arm variants (envs.arm_memory) and the arm gain policy that reads it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium.utils.env_checker import check_env

import agents
import envs  # noqa: F401
from agents import training
from agents.arm_policy import ArmGainPolicy
from agents.ppo import PPOAgent
from agents.training.init_from import _copy_parameters
from envs.arm_config import OBS_SIZE, decode_observation
from envs.arm_memory import ArmEventFeatures, ArmEventMemory, external_share

JUMP = "MinJerk/ArmReach-TargetJump-v0"
PUSH = "MinJerk/ArmReach-Perturbed-v0"
MEMORY = {JUMP: ("hedge", "jumped"), PUSH: ("push",)}


def _episode(env_id: str, seed: int):
    """Observations (with features) and the final info of one ``informed`` episode."""
    env = ArmEventFeatures(gym.make(env_id))
    informed = agents.make("informed", env.unwrapped)
    obs, _ = env.reset(seed=seed)
    seen, done = [obs], False
    while not done:
        action, _ = informed.predict(obs[:OBS_SIZE])
        obs, _, terminated, truncated, info = env.step(action)
        seen.append(obs)
        done = terminated or truncated
    return np.array(seen), info, env.unwrapped.config


@pytest.mark.slow
def test_the_jump_is_seen_at_its_step_and_the_hedge_is_the_reach_before_it():
    for seed in range(4):
        seen, info, config = _episode(JUMP, seed)
        step = round(info["metrics"]["jump_time"] / config.control_step)
        hedge, jumped = seen[:, OBS_SIZE : OBS_SIZE + 2], seen[:, OBS_SIZE + 2]
        assert not jumped[:step].any() and jumped[step:].all()
        first = decode_observation(config, seen[0, :OBS_SIZE])
        reach = -first.hand_error[0] / np.linalg.norm(first.hand_error[0])
        np.testing.assert_allclose(hedge[:step], np.tile(reach, (step, 1)), atol=1e-6)
        assert not hedge[step:].any()


@pytest.mark.slow
def test_the_push_feature_predicts_the_next_step_s_external_share():
    """Once the pulse's first step is seen, the feature is the share observed one step later
    (to 2% of the pulse's peak share: the prediction scales the share by the pulse's shape,
    while the hand's effective mass also changes with the posture over the step, about 1.5%
    at most here); before the push, about 0."""
    for seed in range(4):
        seen, info, config = _episode(PUSH, seed)
        decoded = decode_observation(config, seen[:, :OBS_SIZE])
        memory = ArmEventMemory(config, 1)
        share = external_share(decoded, memory.max_torque, memory.damping)
        scale = (decoded.duration**2 / decoded.amplitude)[:, None]
        feature = seen[:, OBS_SIZE:] / scale  # m/s^2
        onset = round(info["metrics"]["perturbation_time"] / config.control_step)
        peak = np.abs(share).max()
        assert peak > 0.5  # the push showed
        np.testing.assert_allclose(feature[onset + 1 : -1], share[onset + 2 :], atol=0.02 * peak)
        assert np.abs(feature[: onset + 1]).max() < 1e-3 * peak


@pytest.mark.parametrize("env_id", [JUMP, PUSH])
def test_the_wrapped_task_passes_gymnasium_s_checker_and_keeps_its_movement(env_id):
    env = ArmEventFeatures(gym.make(env_id))
    check_env(env, skip_render_check=True)
    plain = gym.make(env_id)
    obs, _ = env.reset(seed=5)
    raw, _ = plain.reset(seed=5)
    assert env.observation_space.shape == (OBS_SIZE + env.memory.size,)
    for _ in range(80):
        action = 0.05 * np.ones(2, dtype=np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        raw, reward_raw, *_ = plain.step(action)
        np.testing.assert_array_equal(obs[:OBS_SIZE], raw)
        assert reward == reward_raw
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            break


def test_a_plain_arm_task_or_another_family_is_refused():
    with pytest.raises(ValueError, match="target_jump or perturbation"):
        ArmEventFeatures(gym.make("MinJerk/ArmReach-v0"))
    with pytest.raises(ValueError, match="arm task"):
        ArmEventFeatures(gym.make("MinJerk/PointReach2D-TargetJump-v0"))
    with pytest.raises(ValueError, match="rows"):
        ArmEventMemory(gym.make(JUMP).unwrapped.config, 0)


def _policy(env_id: str, memory=()):
    env = gym.make(env_id)
    space = env.observation_space
    if memory:
        space = ArmEventFeatures(env).observation_space
    return ArmGainPolicy(
        space,
        env.action_space,
        lambda _: 1e-4,
        net_arch=[16, 16],
        state_dependent_std=True,
        time_features=2,
        time_scaling=1.0,
        memory=memory,
    )


@pytest.mark.parametrize("env_id", [JUMP, PUSH])
def test_a_memory_policy_starts_as_the_memoryless_law_it_is_warm_started_from(env_id):
    """Gains of 0 on the memory's blocks, weights of 0 on its flags and in the critic: the same
    mean action, noise and value on every observation, whatever the memory says."""
    th.manual_seed(0)
    source, policy = _policy(env_id), _policy(env_id, MEMORY[env_id])
    with th.no_grad():  # a source whose gains are not zero
        for p in source.parameters():
            p.add_(0.1 * th.randn_like(p))
    names = _copy_parameters(policy, source, "source")
    assert len(names) == len(set(names))
    env = ArmEventFeatures(gym.make(env_id))
    obs, _ = env.reset(seed=1)
    batch = np.stack([obs, obs])
    batch[1, OBS_SIZE:] = np.linspace(-0.9, 0.8, env.memory.size)  # another memory
    with th.no_grad():
        mine = policy.mlp_extractor(th.as_tensor(batch))
        theirs = source.mlp_extractor(th.as_tensor(batch[:, :OBS_SIZE]))
    for a, b in zip(mine, theirs, strict=True):
        th.testing.assert_close(a, b)
    # and the memory is read: a gain on it moves the command
    with th.no_grad():
        policy.mlp_extractor.actor[-1].bias[8] = 1.0  # the gain of axis 0 on the first feature
        moved = policy.mlp_extractor.forward_actor(th.as_tensor(batch))
    assert not th.allclose(moved[0, :2], moved[1, :2])


def test_bad_memory_names_are_refused():
    for bad in [("jumped", "hedge"), ("hedge", "hedge"), ("stack",), ("push", "hedge")]:
        with pytest.raises(ValueError, match="memory must name"):
            _policy(JUMP, bad)
    with pytest.raises(ValueError, match="observation size"):
        _policy(JUMP, ("push",))  # 3 features observed, 2 expected


@pytest.mark.slow
def test_a_tiny_arm_memory_run_saves_loads_resumes_and_evaluates(tmp_path):
    """With ``env_wrapper`` the arm run trains on the features; the ``ppo`` agent keeps the
    memory itself on the raw env, gives the same episodes twice, resumes and evaluates."""
    tiny = {
        "policy": "agents.policies.ArmGainPolicy",
        "policy_kwargs": "dict(net_arch=[8], activation_fn=nn.Tanh, time_features=2, "
        "time_scaling=1.0, state_dependent_std=True, memory=('push',))",
        "env_wrapper": "envs.arm_memory.ArmEventFeatures",
        "n_envs": 2,
        "n_steps": 64,
        "batch_size": 64,
        "n_epochs": 1,
        "init_from": None,
        "critic_warmup": None,
        "lr_warmup": None,
        "train_env_kwargs": {},
    }
    common = dict(
        eval_freq=128, eval_episodes=2, checkpoint_freq=128, progress_bar=False, argv=["test"]
    )
    run = training.train(
        PUSH, timesteps=256, seed=0, out=tmp_path / "run", overrides=tiny, evaluate=False, **common
    )
    agent = agents.make("ppo", gym.make(PUSH), model=run)
    assert agent.observation_space.shape == (OBS_SIZE + 2,)
    records = training.run_episodes(agent, PUSH, 2, seed=7)
    again = training.run_episodes(agents.make("ppo", gym.make(PUSH), model=run), PUSH, 2, seed=7)
    assert [r["jerk_ratio"] for r in records] == [r["jerk_ratio"] for r in again]
    training.train(PUSH, timesteps=512, resume=run, evaluate=True, **common)
    assert PPOAgent.load(run).model.num_timesteps >= 512
    assert (run / "evaluation.json").is_file()


def test_an_mlp_policy_with_the_memory_starts_as_the_plain_policy_it_is_warm_started_from():
    """SB3's MlpPolicy, warm-started from one on the plain observation: weights of 0 on the
    appended features, so the same action distribution and value whatever the memory says."""
    from stable_baselines3 import PPO

    th.manual_seed(0)
    env = ArmEventFeatures(gym.make(JUMP))
    kwargs = dict(net_arch=[16, 16], log_std_init=-3.0)
    source = PPO("MlpPolicy", gym.make(JUMP), policy_kwargs=kwargs, device="cpu").policy
    policy = PPO("MlpPolicy", env, policy_kwargs=kwargs, device="cpu").policy
    names = _copy_parameters(policy, source, "source")
    assert "mlp_extractor.policy_net.0.weight" in names
    assert "mlp_extractor.value_net.0.weight" in names
    obs, _ = env.reset(seed=2)
    batch = np.stack([obs, obs])
    batch[1, OBS_SIZE:] = [0.3, -0.2, 1.0]
    with th.no_grad():
        mine = policy.get_distribution(th.as_tensor(batch)).distribution
        theirs = source.get_distribution(th.as_tensor(batch[:, :OBS_SIZE])).distribution
        th.testing.assert_close(mine.mean, theirs.mean)
        th.testing.assert_close(mine.stddev, theirs.stddev)
        th.testing.assert_close(
            policy.predict_values(th.as_tensor(batch)),
            source.predict_values(th.as_tensor(batch[:, :OBS_SIZE])),
        )


def test_the_observation_moments_of_a_plain_run_start_the_memory_run_s_on_its_entries(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.paths import STATS_FILE
    from agents.training.init_from import warm_start_statistics

    plain = VecNormalize(DummyVecEnv([lambda: gym.make(JUMP)]))
    plain.reset()
    for _ in range(5):
        plain.step(np.array([[0.1, -0.1]]))
    plain.save(tmp_path / STATS_FILE)
    wrapped = VecNormalize(DummyVecEnv([lambda: ArmEventFeatures(gym.make(JUMP))]))
    assert warm_start_statistics(wrapped, tmp_path)
    np.testing.assert_array_equal(wrapped.obs_rms.mean[:OBS_SIZE], plain.obs_rms.mean)
    np.testing.assert_array_equal(wrapped.obs_rms.var[:OBS_SIZE], plain.obs_rms.var)
    np.testing.assert_array_equal(wrapped.obs_rms.mean[OBS_SIZE:], 0.0)
    np.testing.assert_array_equal(wrapped.obs_rms.var[OBS_SIZE:], 1.0)


def test_a_source_of_another_kind_or_shape_is_not_widened():
    """From an MlpPolicy nothing fits (a clear ValueError); from a gain actor of other sizes
    the memory's layers keep their fresh initialisation instead of failing on a shape."""
    from stable_baselines3 import PPO

    mlp = PPO("MlpPolicy", gym.make(JUMP), device="cpu").policy
    with pytest.raises(ValueError, match="no parameter"):
        _copy_parameters(_policy(JUMP, MEMORY[JUMP]), mlp, "mlp")
    env = gym.make(JUMP)
    other = ArmGainPolicy(
        env.observation_space,
        env.action_space,
        lambda _: 1e-4,
        net_arch=[16, 16],
        time_features=3,
        time_scaling=1.0,
    )
    names = _copy_parameters(_policy(JUMP, MEMORY[JUMP]), other, "other")
    assert "mlp_extractor.actor.0.weight" not in names


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [JUMP, PUSH])
def test_rows_out_of_step_a_repeated_step_and_a_gap(env_id):
    """Rows of a batch that start at different steps get each its own episode's features; a
    step observed twice answers the same; a row met mid-episode takes the jump as seen."""
    seen, _, config = _episode(env_id, 1)
    episode = seen[:, :OBS_SIZE]
    alone = ArmEventMemory(config, 1)
    expected = np.concatenate([alone.observe(row[None]) for row in episode])
    memory = ArmEventMemory(config, 2)
    lag = 7  # row 1 runs the same episode 7 steps behind row 0
    for k in range(len(episode) - lag):
        rows = np.stack([episode[k + lag], episode[k]]) if k else episode[[lag, 0]]
        if k == 0:  # row 0 is met mid-episode (a gap); row 1 starts
            got = memory.observe(rows)
            np.testing.assert_array_equal(got[1], expected[0])
            continue
        got = memory.observe(rows)
        np.testing.assert_array_equal(got[1], expected[k])
        np.testing.assert_array_equal(memory.observe(rows), got)  # the same step again
    if env_id == JUMP:
        gap = ArmEventMemory(config, 1).observe(episode[None, 3])
        assert gap[0, 2] == 1.0 and not gap[0, :2].any()
