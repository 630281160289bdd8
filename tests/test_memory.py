"""Event memory of the point-mass variants (envs.memory) and the PPO policies that read it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import agents
import envs  # noqa: F401
from agents import training
from agents.policies import AxisSharedPolicy
from agents.ppo import PPOAgent
from agents.rollouts import make_vec_env
from agents.training.init_from import _copy_parameters
from envs.memory import EventFeatures, PointEventMemory

JUMP = "MinJerk/PointReach2D-TargetJump-v0"
PUSH = "MinJerk/PointReach2D-Perturbed-v0"
WRAPPER = "envs.memory.EventFeatures"


def _raw(obs: np.ndarray, dim: int = 2, order: int = 3) -> np.ndarray:
    """The env's observation inside an augmented one (error blocks, then the clock)."""
    return np.concatenate([obs[: order * dim], obs[-2:]])


@pytest.mark.parametrize("env_id", [JUMP, PUSH])
def test_memory_sees_what_the_optimal_agent_remembers(env_id):
    """The features equal the ``optimal`` agent's own memory, step by step, while it acts: the
    jump flag and the reach's direction, or the push it predicts for the coming step."""
    env = EventFeatures(gym.make(env_id))
    optimal = agents.make("optimal", env.unwrapped)
    unit = env.memory.push_unit
    events = 0
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            action, _ = optimal.predict(_raw(obs))
            seen = optimal._memory[0]
            if env_id == JUMP:
                assert bool(obs[8]) == seen.jumped
                expected = np.zeros(2) if seen.jumped else seen.reach
                np.testing.assert_allclose(obs[6:8], expected, atol=1e-6)
                events += int(seen.jumped)
            else:
                np.testing.assert_allclose(obs[6:8] * unit, seen.push, rtol=1e-5, atol=1e-6)
                events += int(np.any(seen.push != 0))
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
    assert events > 0  # the events were seen


def test_memory_sees_the_jump_at_its_step_and_not_before():
    env = EventFeatures(gym.make(JUMP))
    rng = np.random.default_rng(0)
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        flags, done = [obs[8]], False
        while not done:
            obs, _, terminated, truncated, info = env.step(rng.uniform(-0.3, 0.3, 2))
            flags.append(obs[8])
            done = terminated or truncated
        jump_step = round(info["metrics"]["jump_time"] / env.unwrapped.config.control_step)
        assert np.flatnonzero(flags)[0] == jump_step


def test_features_leave_the_movement_and_its_scores_alone():
    wrapped, plain = EventFeatures(gym.make(PUSH)), gym.make(PUSH)
    rng = np.random.default_rng(1)
    obs, _ = wrapped.reset(seed=4)
    raw, _ = plain.reset(seed=4)
    assert wrapped.observation_space.contains(obs)
    done = False
    while not done:
        np.testing.assert_array_equal(_raw(obs), raw)
        action = rng.uniform(-0.2, 0.2, 2)
        obs, reward, terminated, truncated, info = wrapped.step(action)
        raw, reward_raw, *_, info_raw = plain.step(action)
        assert reward == reward_raw
        done = terminated or truncated
    np.testing.assert_equal(dict(info["metrics"]), dict(info_raw["metrics"]))


def test_the_batched_twin_gives_every_copy_its_wrapper_s_observations():
    venv = make_vec_env(PUSH, 3, seed=5, env_wrapper=WRAPPER)
    copies = [EventFeatures(gym.make(PUSH)) for _ in range(3)]
    obs = venv.reset()
    expected = np.stack([env.reset(seed=5 + i)[0] for i, env in enumerate(copies)])
    np.testing.assert_array_equal(obs, expected)
    rng = np.random.default_rng(2)
    ended = 0
    for _ in range(110):
        actions = rng.uniform(-0.3, 0.3, (3, 2)).astype(np.float32)
        obs, _, dones, infos = venv.step(actions)
        for i, env in enumerate(copies):
            own, _, terminated, truncated, _ = env.step(actions[i])
            if terminated or truncated:
                assert dones[i]
                np.testing.assert_array_equal(infos[i]["terminal_observation"], own)
                own, _ = env.reset()
                ended += 1
            np.testing.assert_array_equal(obs[i], own)
    assert ended >= 3


def test_a_plain_task_or_another_family_is_refused():
    with pytest.raises(ValueError, match="target_jump or perturbation"):
        EventFeatures(gym.make("MinJerk/PointReach2D-v0"))
    with pytest.raises(ValueError, match="point-mass task"):
        EventFeatures(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="rows"):
        PointEventMemory(gym.make(JUMP).unwrapped.config, 0)
    with pytest.raises(ValueError, match="action must hold 2 values"):
        PointEventMemory(gym.make(JUMP).unwrapped.config, 3).act(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="env_wrapper"):
        make_vec_env(JUMP, 2, env_wrapper="no_such_module.Wrapper")


def _policy(env_id: str, **memory) -> AxisSharedPolicy:
    env = gym.make(env_id)
    space = env.observation_space
    if memory:
        space = EventFeatures(env).observation_space
    return AxisSharedPolicy(
        space,
        env.action_space,
        lambda _: 1e-3,
        net_arch=[16, 16],
        actor="gain",
        time_features=4,
        time_scaling=1.0,
        state_dependent_std=True,
        **memory,
    )


@pytest.mark.parametrize(
    "env_id, memory",
    [(JUMP, {"memory_powers": (3,), "memory_globals": 1}), (PUSH, {"memory_powers": (0,)})],
)
def test_a_memory_policy_starts_as_the_memoryless_law_it_is_warm_started_from(env_id, memory):
    """Its gains on the state are the source's, on the memory 0, the globals' inputs 0: the
    same mean action and noise on every observation, whatever the memory says."""
    th.manual_seed(0)
    source, policy = _policy(env_id), _policy(env_id, **memory)
    with th.no_grad():  # a source whose gains are not zero
        for p in source.parameters():
            p.add_(0.1 * th.randn_like(p))
    _copy_parameters(policy, source, "source")
    env = EventFeatures(gym.make(env_id))
    obs, _ = env.reset(seed=1)
    batch = np.stack([obs, obs])
    batch[1, 6:-2] = [0.7, -0.5, 1.0][: batch.shape[1] - 8]  # another memory
    with th.no_grad():
        mine = policy.mlp_extractor.forward_actor(th.as_tensor(batch))
        theirs = source.mlp_extractor.forward_actor(
            th.as_tensor(np.stack([_raw(o) for o in batch]))
        )
    th.testing.assert_close(mine, theirs)


def test_a_memory_policy_reads_its_blocks_and_globals():
    policy = _policy(JUMP, memory_powers=(3,), memory_globals=1)
    extractor = policy.mlp_extractor
    assert (extractor.order, extractor.gain_count, extractor.memory_globals) == (3, 4, 1)
    with pytest.raises(ValueError, match="memory_powers"):
        _policy(JUMP, memory_powers=(-1,))
    with pytest.raises(ValueError, match="memory_globals"):
        _policy(JUMP, memory_powers=(3,), memory_globals=-1)


@pytest.mark.slow
def test_a_tiny_memory_run_saves_loads_resumes_and_evaluates(tmp_path):
    """With ``env_wrapper`` the run trains on the features; the ``ppo`` agent keeps the memory
    itself on the raw env (one call per step), resumes, and evaluates on seeded episodes."""
    tiny = {
        "policy": "agents.policies.AxisSharedPolicy",
        "policy_kwargs": "dict(net_arch=[8], activation_fn=nn.Tanh, actor='gain', "
        "time_features=2, time_scaling=1.0, memory_powers=(3,), memory_globals=1)",
        "env_wrapper": WRAPPER,
        "n_envs": 4,
        "n_steps": 64,
        "batch_size": 128,
        "n_epochs": 1,
        "init_from": None,  # the shipped recipe starts from its stage 1
        "critic_warmup": None,
        "lr_warmup": None,
        "train_env_kwargs": {},
    }
    common = dict(
        eval_freq=256, eval_episodes=4, checkpoint_freq=256, progress_bar=False, argv=["test"]
    )
    run = training.train(
        JUMP,
        timesteps=512,
        seed=0,
        out=tmp_path / "run",
        overrides=tiny,
        evaluate=False,
        **common,
    )
    agent = agents.make("ppo", gym.make(JUMP), model=run)
    assert agent.observation_space.shape == (11,)
    records = training.run_episodes(agent, JUMP, 4, seed=7)
    again = training.run_episodes(agents.make("ppo", gym.make(JUMP), model=run), JUMP, 4, seed=7)
    assert [r["jerk_ratio"] for r in records] == [r["jerk_ratio"] for r in again]
    training.train(JUMP, timesteps=1024, resume=run, evaluate=True, **common)
    resumed = PPOAgent.load(run)
    assert resumed.model.num_timesteps >= 1024
    assert (run / "evaluation.json").is_file()


def test_the_push_feature_does_not_depend_on_the_action_scale():
    """The push is read in units of the optimal reach's peak jerk, as the state error is read
    in units of A and D: the same commands in physical units give the same features whatever
    ``action_scale``, so a warm start that rescales a policy's actions (every gain alike)
    keeps its cancellation of a push."""
    features = {}
    for scale in (2.0, 4.0):
        env = EventFeatures(gym.make(PUSH, action_scale=scale))
        obs, _ = env.reset(seed=3)
        rows = []
        for k in range(50):
            obs, *_ = env.step(np.full(2, 0.2 * np.sin(k / 5)) * 4.0 / scale)
            rows.append(obs[6:8])
        features[scale] = np.array(rows)
    assert np.abs(features[2.0]).max() > 0.05  # the pulse was seen
    np.testing.assert_allclose(features[2.0], features[4.0], rtol=1e-5, atol=1e-6)
