"""Baselines that drive the real MuJoCo arm: agents/arm_baselines.py through agents.make.

Bars (stricter than the trained policies' bars of docs/training.md#bars; the minimum-jerk reach
and the Hoff-Arbib law are in docs/science.md): on the 8 centre-out targets (10 cm, 0.5 s) the
``min_jerk`` agent ends within 1 mm of the target, keeps its hand within 2 mm of the straight
line, has a peak/mean speed ratio within 0.03 of 1.875 and a jerk cost within 10% above
720 A^2/D^5 (measured: 0.013 mm, 0.002 mm, 1.8748, 1.0004 J*). After a target jump the
``feedback`` agent ends within 2 mm of the new target (measured <= 0.01 mm over 20 seeds)
and ``min_jerk`` does not (>= 5 cm); after a push it ends within 2 mm (<= 0.011 mm).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import envs  # noqa: F401  (registers the suite)
from agents.arm_baselines import ARM_AGENTS, FeedbackAgent, MinJerkAgent, ZeroAgent
from envs import arm_model as am
from envs.arm_reach import ArmReachEnv, decode_observation

TARGETS = am.centre_out_targets()
TARGET_IDS = [f"{angle}deg" for angle in range(0, 360, 45)]
SEEDS = range(10)


def _run(env, agent, seed=None, options=None):
    """One episode; returns the final info (metrics at the end) and the observations."""
    obs, _ = env.reset(seed=seed, options=options)
    observations = [obs]
    first, done = True, False
    while not done:
        action, _ = agent.predict(obs, episode_start=np.array([first]))
        first = False
        obs, _, terminated, truncated, info = env.step(action)
        observations.append(obs)
        done = terminated or truncated
    assert not info["unstable"]
    return info, np.array(observations)


@pytest.fixture(scope="module")
def centre_out():
    """min_jerk and feedback on the 8 centre-out targets (agents built from the id alone)."""
    out = {}
    for name in ("min_jerk", "feedback"):
        agent = agents.make(name, "MinJerk/ArmReach-v0")
        env = gym.make("MinJerk/ArmReach-v0")
        out[name] = [dict(_run(env, agent, options={"target": t})[0]["metrics"]) for t in TARGETS]
    return out


def test_agents_are_registered_for_the_arm():
    assert set(ARM_AGENTS) == {"min_jerk", "feedback", "informed", "zero"}
    env = gym.make("MinJerk/ArmReach-v0")
    assert isinstance(agents.make("min_jerk", env), MinJerkAgent)
    assert isinstance(agents.make("feedback", env.unwrapped), FeedbackAgent)
    assert isinstance(agents.make("zero", "MinJerk/ArmReach-Perturbed-v0"), ZeroAgent)
    assert "optimal" not in agents.agents_for(env)
    assert "informed" in agents.agents_for(env)
    assert "informed" not in agents.agents_for("MinJerk/PointReach2D-Perturbed-v0")
    with pytest.raises(ValueError, match="agent must be one of"):
        agents.make("optimal", env)
    with pytest.raises(ValueError, match="takes no options"):
        agents.make("feedback", env, gain=2.0)


@pytest.mark.parametrize("index", range(8), ids=TARGET_IDS)
def test_min_jerk_centre_out_bars(centre_out, index):
    metrics = centre_out["min_jerk"][index]
    assert metrics["endpoint_error"] < 1e-3  # m
    assert metrics["max_path_deviation"] < 2e-3  # m
    assert abs(metrics["peak_speed_ratio"] - 1.875) < 0.03
    assert 1.0 <= metrics["jerk_ratio"] < 1.10  # docs/science.md#j-is-a-lower-bound
    assert metrics["amplitude"] == pytest.approx(0.1) and metrics["success"] == 1.0


@pytest.mark.parametrize("index", range(8), ids=TARGET_IDS)
def test_feedback_centre_out_matches_the_plan(centre_out, index):
    metrics = centre_out["feedback"][index]
    assert metrics["endpoint_error"] < 1e-3
    assert metrics["max_path_deviation"] < 2e-2  # re-planned from the start, hence straight too
    assert abs(metrics["peak_speed_ratio"] - 1.875) < 0.03
    assert 1.0 <= metrics["jerk_ratio"] < 1.10
    assert metrics["success"] == 1.0


def test_zero_agent_stays_at_the_start():
    env = gym.make("MinJerk/ArmReach-v0")
    agent = agents.make("zero", env)
    info, _ = _run(env, agent, seed=0)
    assert info["metrics"]["endpoint_error"] == pytest.approx(0.1)
    assert info["metrics"]["jerk_cost"] == 0.0
    action, state = agent.predict(np.zeros((4, 15), dtype=np.float32))
    assert action.shape == (4, 2) and not action.any() and state is None


@pytest.mark.parametrize("seed", SEEDS)
def test_target_jump_feedback_reaches_the_new_target_and_min_jerk_does_not(seed):
    env = gym.make("MinJerk/ArmReach-TargetJump-v0")
    errors = {}
    for name in ("feedback", "min_jerk"):
        info, observations = _run(env, agents.make(name, env), seed=seed)
        errors[name] = info["metrics"]["endpoint_error"]
        # The error is measured from the jumped target, which the last observation shows.
        last = decode_observation(env.unwrapped.config, observations[-1])
        assert np.linalg.norm(last.hand_error) == pytest.approx(errors[name], rel=1e-5, abs=1e-7)
    assert errors["feedback"] < 2e-3
    assert errors["min_jerk"] > 2e-3


@pytest.mark.parametrize("seed", SEEDS)
def test_perturbed_feedback_reaches_the_target(seed):
    env = gym.make("MinJerk/ArmReach-Perturbed-v0")
    info, _ = _run(env, agents.make("feedback", env), seed=seed)
    assert info["metrics"]["endpoint_error"] < 2e-3
    assert info["metrics"]["jerk_ratio"] > 1.0  # the push adds jerk


def test_under_pushes_the_observer_and_the_pulse_shape_cut_the_jerk():
    # feedback's disturbance observer keeps the hand on its plan (the push acts through its
    # change over each step); informed also cancels the rest of the known pulse, so it comes
    # near the floor of the push's unforeseeable first step (agents.floors).
    from agents.floors import push_onset_floor
    from agents.training import run_episodes

    env_id = "MinJerk/ArmReach-Perturbed-v0"
    ratios = {}
    for name in ("min_jerk", "feedback", "informed"):
        records = run_episodes(agents.make(name, env_id), env_id, 12, 0)
        assert all(r["success"] == 1.0 for r in records), name
        ratios[name] = np.mean([r["jerk_ratio"] for r in records])
    floor = push_onset_floor(env_id, 12, 0).mean()
    assert floor < ratios["informed"] < floor + 1.0 < ratios["feedback"] < ratios["min_jerk"]


def test_informed_hedges_before_a_jump_and_attains_the_causal_optimum():
    # Before the jump it plays the point-mass optimum under the jump statistics in hand
    # space; the arm's hand follows it so closely that its jerk is the point-mass floor's.
    from agents.floors import jump_floor
    from agents.training import run_episodes

    env_id = "MinJerk/ArmReach-TargetJump-v0"
    records = run_episodes(agents.make("informed", env_id), env_id, 20, 0)
    assert all(r["success"] == 1.0 for r in records)
    ratios = np.array([r["jerk_ratio"] for r in records])
    np.testing.assert_allclose(ratios, jump_floor(env_id, 20, 0), rtol=0.01)
    plain = run_episodes(agents.make("feedback", env_id), env_id, 20, 0)
    assert ratios.mean() < 0.9 * np.mean([r["jerk_ratio"] for r in plain])


@pytest.mark.parametrize(
    "env_id", ["MinJerk/ArmReach-TargetJump-v0", "MinJerk/ArmReach-Perturbed-v0"]
)
def test_informed_answers_the_same_when_asked_twice(env_id):
    env = gym.make(env_id)
    for seed in range(3):
        once, _ = _run(env, agents.make("informed", env), seed=seed)
        agent = agents.make("informed", env)
        obs, _ = env.reset(seed=seed)
        start = True
        while True:
            first, _ = agent.predict(obs, episode_start=np.array([start]))
            again, _ = agent.predict(obs, episode_start=np.array([False]))
            np.testing.assert_array_equal(first, again)
            start = False
            obs, _, terminated, truncated, info = env.step(first)
            if terminated or truncated:
                break
        assert info["metrics"]["jerk_ratio"] == once["metrics"]["jerk_ratio"]


def test_informed_is_feedback_where_nothing_jumps_or_pushes():
    env = gym.make("MinJerk/ArmReach-v0")
    plain, informed = agents.make("feedback", env), agents.make("informed", env)
    obs, _ = env.reset(seed=4)
    start = True
    for _ in range(50):
        a, _ = plain.predict(obs, episode_start=np.array([start]))
        b, _ = informed.predict(obs, episode_start=np.array([start]))
        start = False
        np.testing.assert_array_equal(a, b)
        obs, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            break


def test_the_push_deflects_the_arm_that_does_not_correct():
    """The 4 N pulse moves the hand by millimetres off its unpushed path (measured 2-4.6 mm).

    So the perturbed variant is a real test of feedback: min_jerk's joint-space tracking pulls
    the hand back to its plan, feedback re-plans from where the push left it.
    """
    env = gym.make("MinJerk/ArmReach-Perturbed-v0")
    plain = gym.make("MinJerk/ArmReach-v0")
    agent = agents.make("min_jerk", env)
    for seed in range(3):
        _, pushed = _run(env, agent, seed=seed)
        target = env.unwrapped._target
        _, unpushed = _run(plain, agent, options={"target": target})
        config = env.unwrapped.config
        gap = (
            decode_observation(config, pushed).hand_error
            - decode_observation(config, unpushed).hand_error
        )
        assert np.linalg.norm(gap, axis=1).max() > 1e-3


def test_predict_batches_equal_single_rows():
    env = gym.make("MinJerk/ArmReach-TargetJump-v0")
    rows = []
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        for _ in range(seed * 7):
            obs, *_ = env.step(np.random.default_rng(seed).uniform(-0.2, 0.2, 2))
        rows.append(obs)
    batch = np.stack(rows)
    feedback = agents.make("feedback", env)
    together, _ = feedback.predict(batch)
    alone = np.stack([feedback.predict(row)[0] for row in rows])
    np.testing.assert_allclose(together, alone, rtol=1e-12, atol=1e-12)
    assert together.shape == (4, 2) and np.all(np.abs(together) <= 1.0)


def test_agents_use_the_model_file_and_observations_only():
    """An agent built from the configuration drives another instance: no shared state."""
    config = ArmReachEnv().config
    agent = MinJerkAgent(config)
    assert agent.time_constant == pytest.approx([am.ACTIVATION_TIME_CONSTANT] * 2)
    np.testing.assert_array_equal(agent.max_torque, am.MAX_TORQUE)
    env = ArmReachEnv()
    info, _ = _run(env, agent, options={"target": TARGETS[3]})
    assert info["metrics"]["endpoint_error"] < 1e-3


def test_min_jerk_replans_at_every_episode_start():
    env = gym.make("MinJerk/ArmReach-v0")
    agent = agents.make("min_jerk", env)
    for target in TARGETS[:3]:
        # No episode_start flag: the first observation (time to go 1) starts a new plan.
        obs, _ = env.reset(options={"target": target})
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(agent.predict(obs)[0])
            done = terminated or truncated
        assert info["metrics"]["endpoint_error"] < 1e-3


def test_random_targets_and_durations():
    env = gym.make("MinJerk/ArmReach-v0", random_targets=True, duration_range=(0.4, 0.8))
    for name in ("min_jerk", "feedback"):
        agent = agents.make(name, env)
        for seed in range(4):
            info, _ = _run(env, agent, seed=seed)
            metrics = info["metrics"]
            assert metrics["endpoint_error"] < 1e-3, (name, seed)
            assert metrics["jerk_ratio"] < 1.1, (name, seed)


def test_feedback_holds_the_target_in_a_hold():
    env = gym.make("MinJerk/ArmReach-v0", hold_duration=0.2)
    for name in ("feedback", "min_jerk"):
        info, observations = _run(env, agents.make(name, env), seed=5)
        config = env.unwrapped.config
        errors = np.linalg.norm(decode_observation(config, observations).hand_error, axis=1)
        assert errors[50:].max() < 1e-3, name
        assert info["metrics"]["movement_time"] <= 0.5
