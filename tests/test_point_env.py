"""The point-mass environments: API conformance, reward bookkeeping, exact dynamics, bad input."""

from __future__ import annotations

import inspect
import re
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import agents
import envs
from envs.analytic import chain_integrator, discrete_min_jerk_cost
from envs.point_reach import PointReachEnv

POINT_IDS = envs.POINT_ENV_IDS
SEED_OPTIONS = {"start": [0.0], "target": [0.1], "duration": 0.5}


@pytest.mark.parametrize("env_id", POINT_IDS)
def test_gymnasium_and_sb3_checkers_pass_without_warnings(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", POINT_IDS)
def test_seeded_reset_is_reproducible(env_id):
    def rollout(seed):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(1)
        out = [obs]
        for _ in range(120):
            obs, reward, terminated, truncated, _ = env.step(
                rng.uniform(-1, 1, env.action_space.shape)
            )
            out.append(np.append(obs, reward))
            if terminated or truncated:
                out.append(env.reset()[0])
        return np.concatenate(out)

    np.testing.assert_array_equal(rollout(3), rollout(3))
    assert not np.array_equal(rollout(3), rollout(4))


@pytest.mark.parametrize("env_id", POINT_IDS)
def test_reward_is_the_sum_of_its_named_terms(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    cost = "jerk" if env.unwrapped.config.cost == "jerk" else env.unwrapped.config.cost
    terms = (f"reward_{cost}", "reward_terminal", "reward_progress")
    for _ in range(50):
        _, reward, terminated, _, info = env.step(rng.uniform(-1.2, 1.2, env.action_space.shape))
        assert reward == sum(info[name] for name in terms)
        assert info[f"{cost}_cost"] >= 0
    assert terminated


def test_return_in_metrics_is_the_sum_of_rewards():
    env = gym.make("MinJerk/PointReach2D-v0")
    env.reset(seed=5)
    total, done = 0.0, False
    rng = np.random.default_rng(2)
    while not done:
        _, reward, done, _, info = env.step(rng.uniform(-0.5, 0.5, 2))
        total += reward
    assert info["metrics"]["return"] == pytest.approx(total, rel=1e-12)


def test_docstring_defaults_match_the_signature():
    doc = PointReachEnv.__doc__.split("## Arguments")[1].split("## Version History")[0]
    signature = inspect.signature(PointReachEnv.__init__)
    documented = dict(re.findall(r"``(\w+)=([^`]+)``", doc))
    assert documented, "the docstring documents no defaults"
    for name, parameter in signature.parameters.items():
        if name == "self" or parameter.kind is parameter.VAR_KEYWORD:
            continue
        assert name in documented, f"{name} is not documented with its default"
        assert documented[name] == repr(parameter.default), name


def test_exact_dynamics_of_the_chain():
    env = PointReachEnv(dim=1)
    obs, info = env.reset(seed=0, options=SEED_OPTIONS)
    phi, gamma = chain_integrator(3, 0.01)
    state = np.array([0.0, 0.0, 0.0])
    scale = 2.0 * 60 * 0.1 / 0.5**3  # action 1 = action_scale * 60 A / D^3
    rng = np.random.default_rng(0)
    for _ in range(10):
        action = rng.uniform(-1, 1, 1)
        obs, _, _, _, info = env.step(action)
        jerk = float(action[0]) * scale
        state = phi @ state + gamma * jerk
        assert info["jerk_cost"] == pytest.approx(jerk**2 * 0.01, rel=1e-14)
    expected = (state - np.array([0.1, 0, 0])) * np.array([1, 0.5, 0.25]) / 0.1
    np.testing.assert_allclose(obs[:3], expected, rtol=1e-6, atol=1e-7)  # float32 observation


def test_seed_example_is_one_reset_call():
    env = gym.make("MinJerk/PointReach1D-v0")
    obs, info = env.reset(seed=0, options=SEED_OPTIONS)
    assert info["amplitude"] == pytest.approx(0.1)
    assert info["duration"] == 0.5
    np.testing.assert_array_equal(obs, np.array([-1, 0, 0, 1, 0.02], dtype=np.float32))


def test_clipping_is_counted_and_non_finite_actions_raise():
    env = gym.make("MinJerk/PointReach2D-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0, -0.2]))
    assert info["clipped_actions"] == 1
    for bad in (np.array([np.nan, 0.0]), np.array([0.0, np.inf])):
        with pytest.raises(ValueError, match="action must be finite"):
            env.step(bad)


def test_observations_stay_in_bounds_under_extreme_actions():
    for env_id in POINT_IDS:
        env = gym.make(env_id)
        space = env.observation_space
        for seed in range(5):
            obs, _ = env.reset(seed=seed)
            sign = np.where(
                np.random.default_rng(seed).random(env.action_space.shape) < 0.5, -1.0, 1.0
            )
            done = False
            while not done:
                obs, _, done, _, _ = env.step(sign)  # bang-bang: the largest excursion
                assert space.contains(obs), (env_id, obs)


@pytest.mark.parametrize("env_id", ["MinJerk/PointReach1D-v0", "MinJerk/PointReach2D-Perturbed-v0"])
def test_a_start_in_motion_is_seeded_bounded_and_keeps_the_reach(env_id):
    """kick_spread with the default window moves the start: the reach itself is the one at
    rest of the same seed, each derivative lies within its half-width, and bang-bang actions
    stay inside the observation space."""
    at_rest = gym.make(env_id)
    env = gym.make(env_id, kick_spread=1.0)
    bounds = env.unwrapped.config.kick_bounds()[1:]  # the position is not kicked
    np.testing.assert_allclose(bounds, [1.875, 5.7735], rtol=1e-4)  # peaks of the quintic
    space = env.observation_space
    starts = []
    for seed in range(20):
        rest_info = at_rest.reset(seed=seed)[1]
        obs, info = env.reset(seed=seed)
        np.testing.assert_array_equal(info["target"], rest_info["target"])
        A, D = info["amplitude"], info["duration"]
        state = env.unwrapped.batch.state[:, 0]
        starts.append([np.abs(state[1]).max() * D / A, np.abs(state[2]).max() * D**2 / A])
        sign = np.where(np.random.default_rng(seed).random(env.action_space.shape) < 0.5, -1, 1)
        done = False
        while not done:
            obs, _, done, _, info = env.step(sign)
            assert space.contains(obs), (seed, obs)
    assert np.all(np.max(starts, axis=0) <= bounds)
    assert np.all(np.max(starts, axis=0) > 0.5 * bounds)  # both derivatives spread


def test_a_kick_mid_movement_jumps_the_state_once_the_same_in_the_vector_env():
    """With a kick window the state jumps at one step inside it (the velocity and the
    acceleration, not the position), as the native vector env's copies do."""
    kwargs = {"kick_spread": 0.5, "kick_window": (0.2, 0.6)}
    actions = 0.3 * np.sin(np.arange(50))[:, None]
    steps = []
    for seed in range(10):
        plain, kicked = (
            gym.make("MinJerk/PointReach1D-v0"),
            gym.make("MinJerk/PointReach1D-v0", **kwargs),
        )
        plain.reset(seed=seed)
        kicked.reset(seed=seed)
        for k, action in enumerate(actions, start=1):
            a = plain.step(action)[0]
            b, _, done, _, info = kicked.step(action)
            if not np.allclose(a, b, atol=1e-9):
                assert a[0] == pytest.approx(b[0], abs=1e-6)  # the position does not jump
                steps.append(k)
                break
        else:
            raise AssertionError(f"seed {seed}: no kick")
    assert 10 <= min(steps) and max(steps) <= 30, steps
    assert len(set(steps)) > 3
    vector = gym.make_vec(
        "MinJerk/PointReach1D-v0", num_envs=3, vectorization_mode="vector_entry_point", **kwargs
    )
    vector.reset(seed=4)
    single = gym.make("MinJerk/PointReach1D-v0", **kwargs)
    single.reset(seed=5)
    for action in actions:
        obs, *_, info = vector.step(np.repeat(action[None], 3, axis=0))
        single_obs, *_, single_info = single.step(action)
        np.testing.assert_allclose(obs[1], single_obs, rtol=1e-6, atol=1e-6)
    assert info["metrics"]["endpoint_error"][1] == pytest.approx(
        single_info["metrics"]["endpoint_error"], rel=1e-9
    )


def test_a_position_kick_moves_the_error_once_inside_its_bound_the_same_in_the_vector_env():
    """kick_position alone jumps the position (its error to the target) once, inside the
    window and within +-kick_position A, and nothing else; the native vector env's copies do
    the same, and bang-bang actions stay inside the observation space."""
    kwargs = {"kick_position": 1.5, "kick_window": (0.1, 0.4)}
    actions = 0.3 * np.sin(np.arange(50))[:, None]
    sizes, steps = [], []
    for seed in range(20):
        plain = gym.make("MinJerk/PointReach1D-v0")
        kicked = gym.make("MinJerk/PointReach1D-v0", **kwargs)
        plain.reset(seed=seed)
        amplitude = kicked.reset(seed=seed)[1]["amplitude"]
        moved = None
        for k, action in enumerate(actions, start=1):
            a, b = plain.step(action)[0], kicked.step(action)[0]
            np.testing.assert_allclose(a[1:], b[1:], atol=1e-6)  # velocity, acceleration, clock
            if moved is None and not np.isclose(a[0], b[0], atol=1e-9):
                moved, step = b[0] - a[0], k
            if moved is not None:
                assert b[0] - a[0] == pytest.approx(moved, abs=1e-5)  # once, then carried
        assert moved is not None, f"seed {seed}: no kick"
        x_kick = kicked.unwrapped.batch.kick[0, 0, 0]
        scale = kicked.unwrapped.batch.scale[0, 0, 0]  # 1 / A: the observed position error
        assert moved == pytest.approx(x_kick * scale, rel=1e-5)
        sizes.append(abs(x_kick) / amplitude)
        steps.append(step)
    assert max(sizes) <= 1.5 and max(sizes) > 0.75, sizes
    assert 5 <= min(steps) and max(steps) <= 20 and len(set(steps)) > 3, steps
    vector = gym.make_vec(
        "MinJerk/PointReach1D-v0", num_envs=3, vectorization_mode="vector_entry_point", **kwargs
    )
    vector.reset(seed=4)
    single = gym.make("MinJerk/PointReach1D-v0", **kwargs)
    single.reset(seed=5)
    space = single.observation_space
    for action in np.sign(actions + 1e-3):
        obs, *_ = vector.step(np.repeat(action[None], 3, axis=0))
        single_obs = single.step(action)[0]
        np.testing.assert_allclose(obs[1], single_obs, rtol=1e-6, atol=1e-6)
        assert space.contains(single_obs), single_obs


def test_the_lq_law_lands_from_a_kicked_state_where_it_must_replan():
    """The ``feedback`` agent re-plans from the observed state, so it lands after a kick at
    the start or mid-movement; the option changes what a learner meets, not what the task
    asks."""
    for window, position in (((0.0, 0.0), 0.0), ((0.1, 0.6), 0.0), ((0.1, 0.4), 1.0)):
        env = gym.make(
            "MinJerk/PointReach1D-v0", kick_spread=0.3, kick_position=position, kick_window=window
        )
        agent = agents.make("feedback", env)
        for seed in range(10):
            obs, _ = env.reset(seed=seed)
            done = False
            while not done:
                obs, _, done, _, info = env.step(agent.predict(obs, deterministic=True)[0])
            assert info["metrics"]["success"], (window, seed)


def test_target_jump_is_reported_in_info():
    env = gym.make("MinJerk/PointReach2D-TargetJump-v0")
    obs, _ = env.reset(seed=1)
    jumped_at, done, k = None, False, 0
    while not done:
        obs_before = obs
        obs, _, done, _, info = env.step(np.zeros(2))
        k += 1
        if info["target_jumped"]:
            jumped_at = k
            assert not np.allclose(obs[:2], obs_before[:2], atol=1e-3)  # the target moved
    assert jumped_at is not None
    assert info["metrics"]["jump_time"] == pytest.approx(jumped_at * 0.01)
    window = np.array([0.1, 0.4]) * 0.5
    assert window[0] - 0.01 <= info["metrics"]["jump_time"] <= window[1] + 0.01


def run_jump_episodes(episodes, **kwargs):
    """(jump step or None, metrics jump_time) of each seeded episode of the target-jump task."""
    env = gym.make("MinJerk/PointReach2D-TargetJump-v0", **kwargs)
    out = []
    for seed in range(episodes):
        env.reset(seed=seed)
        done, k, jumped_at = False, 0, None
        while not done:
            _, _, done, _, info = env.step(np.zeros(2))
            k += 1
            assert "target_jumped" in info
            if info["target_jumped"]:
                assert jumped_at is None
                jumped_at = k
        out.append((jumped_at, info["metrics"]["jump_time"]))
    return out


def test_jump_probability_makes_catch_trials_and_leaves_the_jumps_as_they_were():
    episodes = 200
    always = run_jump_episodes(episodes)
    half = run_jump_episodes(episodes, jump_probability=0.5)
    assert all(step is not None for step, _ in always)
    caught = [step is None for step, _ in half]
    assert 0.4 < np.mean(caught) < 0.6  # binomial(200, 0.5): 4.2 standard deviations
    for (step, time), (half_step, half_time) in zip(always, half):
        if half_step is None:
            assert np.isnan(half_time)
        else:  # the episodes that still jump, jump as they did
            assert (half_step, half_time) == (step, time)
    assert all(step is None for step, _ in run_jump_episodes(20, jump_probability=0.0))


def test_episode_ends_at_the_duration():
    env = gym.make("MinJerk/PointReach3D-v0")
    env.reset(seed=0, options={"duration": 0.3})
    steps = 0
    done = False
    while not done:
        _, _, done, truncated, info = env.step(np.zeros(3))
        steps += 1
        assert not truncated
    assert steps == 30
    assert info["metrics"]["duration"] == pytest.approx(0.3)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))


def test_the_discrete_bound_on_the_seed_example_by_hand():
    # The env's own jerk integral for the exact discrete plan: see test_point_agents for agents.
    bound = float(discrete_min_jerk_cost(0.1, 0.5, 50))
    assert bound / 230.4 == pytest.approx(1.002003, abs=1e-6)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"dim": 4}, r"dim must be an integer in 1\.\.3"),
        ({"dim": 0}, r"dim must be an integer in 1\.\.3"),
        ({"duration_range": (-0.5, 0.5)}, "duration_range"),
        ({"duration_range": (0.5, 0.4)}, "duration_range must have min <= max"),
        ({"duration_range": (0.505, 0.505)}, "whole number of control steps"),
        ({"cost_order": 1}, r"cost_order must be an integer in 2\.\.6"),
        ({"cost_order": 7}, r"cost_order must be an integer in 2\.\.6"),
        ({"cost_weight": -1.0}, "cost_weight must be >= 0"),
        ({"terminal_weight": -0.1}, "terminal_weight must be >= 0"),
        ({"progress_weight": float("nan")}, "progress_weight must be a finite real number"),
        ({"amplitude_range": (0.3, 0.05)}, "amplitude_range must have min <= max"),
        ({"amplitude_range": (0.0, 0.05)}, "amplitude_range must have min > 0"),
        ({"control_step": 0.0}, "control_step must be > 0"),
        ({"action_scale": -2.0}, "action_scale must be > 0"),
        ({"dim": 1, "target_jump": True}, "target_jump needs dim 2 or 3"),
        ({"target_jump": True, "jump_probability": 1.5}, r"jump_probability must be in \[0, 1\]"),
        ({"target_jump": True, "jump_probability": float("nan")}, "jump_probability must be"),
        ({"target_jump": True, "jump_probability": True}, "jump_probability must be a real"),
        ({"cost_order": 4, "perturbation": True}, "perturbation needs cost_order 3"),
        # a variant's parameters are checked with the variant off too
        ({"jump_probability": 1.5}, r"jump_probability must be in \[0, 1\]"),
        ({"jump_window": (0.4, 0.1)}, "jump_window"),
        ({"perturbation_force": -1.0}, "perturbation_force must be > 0"),
        ({"perturbation_hold": float("nan")}, "perturbation_hold"),
        ({"render_mode": "rgb"}, r"render_mode must be None or one of \['human', 'rgb_array'\]"),
        ({"render_mode": "rgb_array", "width": 8}, r"width must be an integer in 16\.\.4096"),
        ({"height": 1.5}, "height must be an integer"),
        ({"kick_spread": -0.1}, "kick_spread must be >= 0"),
        ({"kick_spread": 1.5}, r"kick_spread must be in \[0, 1\]"),
        ({"kick_position": -0.5}, "kick_position must be >= 0"),
        ({"kick_position": 2.5}, r"kick_position must be in \[0, 2\]"),
        ({"kick_position": float("nan")}, "kick_position"),
        ({"kick_window": (0.5, 0.2)}, "kick_window must have min <= max"),
        ({"kick_window": (0.5, 1.0)}, r"kick_window must lie in \[0, 1\)"),
    ],
)
@pytest.mark.filterwarnings("ignore:.*render_mode:UserWarning")
def test_bad_kwargs_raise_value_error_naming_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("MinJerk/PointReach2D-v0", **kwargs)


def test_unknown_kwarg_is_a_type_error():
    with pytest.raises(TypeError):
        gym.make("MinJerk/PointReach2D-v0", not_a_parameter=1)


@pytest.mark.parametrize(
    "options,match",
    [
        ({"duration": -1.0}, r"options\['duration'\] must be > 0"),
        ({"duration": 0.505}, "whole number of control steps"),
        ({"start": [np.nan, 0.0]}, r"options\['start'\] must be finite"),
        ({"start": [0.0, 0.0], "target": [0.0, 0.0]}, "must differ"),
        ({"speed": 1.0}, "options may hold"),
    ],
)
def test_bad_options_raise(options, match):
    env = gym.make("MinJerk/PointReach2D-v0")
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


def test_ids_are_registered_once_and_import_is_light():
    from envs.registration import register_suite

    before = len(gym.registry)
    register_suite()
    assert len(gym.registry) == before
    code = "import sys, envs; assert 'torch' not in sys.modules and 'mujoco' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("order,name", [(2, "acceleration"), (4, "snap")])
def test_other_orders_name_their_cost(order, name):
    env = gym.make("MinJerk/PointReach1D-v0", cost_order=order)
    obs, _ = env.reset(seed=0, options=SEED_OPTIONS)
    assert obs.shape == (order + 2,)
    done = False
    while not done:
        _, reward, done, _, info = env.step(np.array([0.1]))
        assert reward == info[f"reward_{name}"] + info["reward_terminal"] + info["reward_progress"]
        assert f"{name}_cost" in info
    assert f"{name}_ratio" in info["metrics"] and "jerk_ratio" not in info["metrics"]


def test_fixing_one_end_keeps_the_drawn_reach():
    env = gym.make("MinJerk/PointReach2D-v0")
    _, drawn = env.reset(seed=0)
    _, moved = env.reset(seed=0, options={"start": [1.0, 1.0]})
    assert moved["amplitude"] == pytest.approx(drawn["amplitude"])
    np.testing.assert_allclose(moved["target"] - moved["start"], drawn["target"] - drawn["start"])
    _, aimed = env.reset(seed=0, options={"target": [0.0, 0.0]})
    assert aimed["amplitude"] == pytest.approx(drawn["amplitude"])


@pytest.mark.parametrize(
    "options,match",
    [
        ({"start": [0.1]}, r"options\['start'\] must have shape \(2,\)"),
        ({"target": [0.1, 0.2, 0.3]}, r"options\['target'\] must have shape \(2,\)"),
        ({"duration": "abc"}, r"options\['duration'\] must be a number of seconds"),
    ],
)
def test_malformed_options_name_the_key(options, match):
    env = gym.make("MinJerk/PointReach2D-v0")
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


def test_a_push_must_fit_in_the_movement():
    env = gym.make("MinJerk/PointReach2D-Perturbed-v0")
    with pytest.raises(ValueError, match="too short for the perturbation pulse"):
        env.reset(seed=0, options={"duration": 0.1})
    with pytest.raises(ValueError, match="too short for the perturbation pulse"):
        gym.make("MinJerk/PointReach2D-Perturbed-v0", duration_range=(0.1, 0.5))


@pytest.mark.parametrize("order", [2, 3, 4])
def test_trajectory_derivatives_are_labelled_by_order(order):
    env = gym.make("MinJerk/PointReach1D-v0", cost_order=order)
    env.reset(seed=0, options=SEED_OPTIONS)
    done = False
    rng = np.random.default_rng(0)
    while not done:
        _, _, done, _, info = env.step(rng.uniform(-0.3, 0.3, 1))
    tr = info["trajectory"]
    names = ["pos", "vel", "acc", "jerk"][:order]
    if order == 2:
        state = np.stack([tr["pos"][:, 0], tr["vel"][:, 0]], axis=1)
        np.testing.assert_array_equal(tr["acc"], tr["input"])  # the held input is acceleration
        assert np.isnan(tr["jerk"]).all()
    else:
        state = np.stack([tr[name][:, 0] for name in names], axis=1)
    # Each labelled derivative follows the exact chain x^(n) = input, step by step.
    phi, gamma = chain_integrator(order, 0.01)
    predicted = state[:-1] @ phi.T + np.outer(tr["input"][:-1, 0], gamma)
    np.testing.assert_allclose(predicted, state[1:], rtol=1e-9, atol=1e-12)
    if order == 3:
        np.testing.assert_array_equal(tr["jerk"], tr["input"])
