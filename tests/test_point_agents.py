"""Baseline agents on the point-mass tasks: the known optimum, the discrete bound, jumps, pushes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import envs
from envs.analytic import chain_integrator, discrete_min_jerk_cost, discrete_transfer_cost

SEED_OPTIONS = {"start": [0.0], "target": [0.1], "duration": 0.5}
NOMINAL_IDS = ("MinJerk/PointReach1D-v0", "MinJerk/PointReach2D-v0", "MinJerk/PointReach3D-v0")


def run_episode(env, agent, seed, options=None):
    """One episode; returns (return, final info, first observation)."""
    obs, _ = env.reset(seed=seed, options=options)
    first_obs, total, done, start = obs, 0.0, False, True
    while not done:
        action, _ = agent.predict(obs, episode_start=np.array([start]))
        start = False
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        done = terminated or truncated
    return total, info, first_obs


@pytest.fixture(scope="module")
def seed_env():
    return gym.make("MinJerk/PointReach1D-v0")


def test_min_jerk_reaches_the_discrete_bound_and_lands_at_rest(seed_env):
    _, info, _ = run_episode(seed_env, agents.make("min_jerk", seed_env), 0, SEED_OPTIONS)
    bound = float(discrete_min_jerk_cost(0.1, 0.5, 50))
    m = info["metrics"]
    assert m["jerk_cost"] == pytest.approx(bound, rel=1e-6)
    assert m["endpoint_error"] <= 1e-9
    assert m["terminal_speed"] <= 1e-9
    trajectory = info["trajectory"]
    assert abs(trajectory["acc"][-1, 0]) <= 1e-9


def test_feedback_matches_min_jerk_on_nominal_episodes(seed_env):
    _, fb, _ = run_episode(seed_env, agents.make("feedback", seed_env), 0, SEED_OPTIONS)
    _, mj, _ = run_episode(seed_env, agents.make("min_jerk", seed_env), 0, SEED_OPTIONS)
    # The observation is float32: re-planning from it perturbs the plan by ~1e-7 relative.
    assert fb["metrics"]["jerk_cost"] == pytest.approx(mj["metrics"]["jerk_cost"], rel=1e-6)
    np.testing.assert_allclose(fb["trajectory"]["pos"], mj["trajectory"]["pos"], atol=1e-9)
    assert fb["metrics"]["endpoint_error"] <= 1e-9


@pytest.mark.parametrize("env_id", NOMINAL_IDS)
def test_every_agent_respects_the_discrete_bound(env_id):
    env = gym.make(env_id)
    phi, _ = chain_integrator(3, 0.01)
    for name in ("min_jerk", "feedback", "optimal", "zero"):
        agent = agents.make(name, env)
        for seed in range(5):
            _, info, _ = run_episode(env, agent, seed)
            m, traj = info["metrics"], info["trajectory"]
            # No stepped trajectory costs less than the least-cost transfer between its own
            # end states; for those that land at rest that is discrete_min_jerk_cost.
            start = np.stack([traj["pos"][0], traj["vel"][0], traj["acc"][0]])
            end = np.stack([traj["pos"][-1], traj["vel"][-1], traj["acc"][-1]])
            least = float(np.sum(discrete_transfer_cost(3, start, end, 0.01, 50)))
            assert m["jerk_cost"] >= least * (1 - 1e-9) - 1e-12, (name, seed)
            if name in ("min_jerk", "feedback"):
                bound = float(discrete_min_jerk_cost(m["amplitude"], 0.5, 50))
                # Feedback re-plans from float32 observations (relative resolution 6e-8), so
                # it lands within ~1e-8 A, not exactly: "round-off" is float32 here.
                assert m["jerk_cost"] >= bound * (1 - 1e-6)
                assert m["jerk_cost"] == pytest.approx(bound, rel=1e-5)


def test_feedback_follows_target_jumps_and_min_jerk_does_not():
    env = gym.make("MinJerk/PointReach2D-TargetJump-v0")
    feedback, open_loop = agents.make("feedback", env), agents.make("min_jerk", env)
    for seed in range(10):
        _, fb, _ = run_episode(env, feedback, seed)
        _, mj, _ = run_episode(env, open_loop, seed)
        amplitude = fb["metrics"]["amplitude"]
        assert fb["metrics"]["endpoint_error"] <= 1e-6 * amplitude
        assert fb["metrics"]["clipped_actions"] == 0
        assert mj["metrics"]["endpoint_error"] > 0.1 * amplitude  # it reaches the old target


def test_feedback_recovers_from_pushes():
    env = gym.make("MinJerk/PointReach2D-Perturbed-v0")
    feedback, open_loop = agents.make("feedback", env), agents.make("min_jerk", env)
    for seed in range(10):
        _, fb, _ = run_episode(env, feedback, seed)
        _, mj, _ = run_episode(env, open_loop, seed)
        assert fb["metrics"]["success"] == 1.0
        assert fb["metrics"]["endpoint_error"] <= 1e-6 * fb["metrics"]["amplitude"]
        assert mj["metrics"]["success"] == 0.0


@pytest.mark.parametrize("env_id", envs.POINT_ENV_IDS)
def test_optimal_return_is_the_best_and_as_predicted(env_id):
    env = gym.make(env_id)
    optimal = agents.make("optimal", env)
    others = {name: agents.make(name, env) for name in ("feedback", "min_jerk", "zero")}
    nominal = env_id in NOMINAL_IDS
    for seed in range(100):
        best, _, first_obs = run_episode(env, optimal, seed)
        if nominal:
            # Exact LQ value; the float32 observation limits the agreement to ~1e-7.
            assert best == pytest.approx(optimal.predicted_return(first_obs), abs=1e-6)
        for name, agent in others.items():
            value, _, _ = run_episode(env, agent, seed)
            assert best >= value - 1e-9, (name, seed)


def test_optimal_is_optimal_against_perturbed_plans():
    # Local optimality: perturbing the LQ actions in any direction lowers the return.
    env = gym.make("MinJerk/PointReach1D-v0")
    optimal = agents.make("optimal", env)
    base, _, _ = run_episode(env, optimal, 0, SEED_OPTIONS)
    rng = np.random.default_rng(0)
    for _ in range(5):
        noise = rng.normal(0, 1e-3, 50)
        obs, _ = env.reset(seed=0, options=SEED_OPTIONS)
        total, k, done = 0.0, 0, False
        while not done:
            action, _ = optimal.predict(obs)
            obs, reward, done, _, _ = env.step(action + noise[k])
            total += reward
            k += 1
        assert total < base


def test_predict_accepts_batches_and_single_observations():
    env = gym.make("MinJerk/PointReach3D-v0")
    obs, _ = env.reset(seed=0)
    batch = np.stack([obs, obs, obs])
    for name in ("min_jerk", "feedback", "optimal", "zero"):
        agent = agents.make(name, env)
        single, state = agent.predict(obs)
        many, _ = agent.predict(batch, episode_start=np.ones(3, dtype=bool))
        assert single.shape == (3,) and many.shape == (3, 3) and state is None
        np.testing.assert_allclose(many, np.stack([single] * 3), rtol=1e-12)


def test_make_accepts_ids_and_rejects_unknown_names():
    agent = agents.make("feedback", "MinJerk/PointReach2D-v0")
    assert agent.predict(np.zeros(8, dtype=np.float32) + np.array([1, 0, 0, 0, 0, 0, 1, 0.02]))[
        0
    ].shape == (2,)
    with pytest.raises(ValueError, match="agent must be one of"):
        agents.make("not_an_agent", "MinJerk/PointReach2D-v0")
    assert "optimal" in agents.agents_for("MinJerk/PointReach1D-v0")


def test_tasks_outside_the_suite_get_a_generic_zero_agent():
    env = gym.make("Pendulum-v1")
    assert agents.agents_for(env) == ("ppo", "zero")
    action, _ = agents.make("zero", env).predict(env.reset(seed=0)[0])
    assert action.shape == (1,) and not action.any()
    with pytest.raises(ValueError, match="agent must be one of"):
        agents.make("feedback", env)
