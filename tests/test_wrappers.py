"""envs.wrappers: the reward and action scales for generic learners, with the scores unchanged.

The wrapped env steps the same env: ``info["metrics"]`` and the trajectories are the env's,
and the ``optimal`` agent acts the same; every return of any action sequence changes by the
same constant (terminal_weight at gamma = 1; with a discount, that of the discounted return of
the cost and terminal terms by terminal_weight + progress_weight), times ``reward_scale``.
"""

from __future__ import annotations

import math
import pickle
import subprocess
import sys
import warnings
from functools import partial

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import agents
import envs  # noqa: F401  (registers the suite)
from envs.wrappers import (
    ActionFraction,
    ClipObservation,
    GenericLearnerWrapper,
    ReachFrame,
    ScaleReward,
    TerminalPotential,
)

POINT_1D = "MinJerk/PointReach1D-v0"
ARM = "MinJerk/ArmReach-v0"
#: Tasks of both families and their variants (a jump, a push, other dimensions).
TASKS = (
    POINT_1D,
    "MinJerk/PointReach2D-v0",
    "MinJerk/PointReach3D-v0",
    "MinJerk/PointReach2D-TargetJump-v0",
    "MinJerk/PointReach2D-Perturbed-v0",
    ARM,
)
#: Every option away from its neutral value (clip_obs wide enough to leave every observation
#: of these episodes as it is).
ALL_ON = {
    "terminal_as_potential": True,
    "reward_scale": 1e-3,
    "action_fraction": 0.5,
    "clip_obs": 1e6,
}


def episode(env, actions, seed: int, options=None):
    """Rewards, observations and the last info of one episode of ``actions`` (a callable of
    the observation, or an array of actions per step) from ``reset(seed=seed)``."""
    obs, _ = env.reset(seed=seed, options=options)
    rewards, observations, info, k = [], [obs], {}, 0
    done = False
    while not done:
        action = actions(obs) if callable(actions) else actions[k]
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(float(reward))
        observations.append(obs)
        done = terminated or truncated
        k += 1
    return np.array(rewards), np.array(observations), info


def action_sequences(env_id: str, steps: int = 60) -> dict[str, np.ndarray]:
    """Arbitrary env-level action sequences within [-0.5, 0.5] (so that a wrapper with
    ``action_fraction`` 0.5 can give them too): zero, smooth, noisy, bang-bang."""
    dim = gym.spec(env_id).kwargs.get("dim", 2)
    rng = np.random.default_rng(7)
    t = np.linspace(0, 1, steps)[:, None]
    return {
        "zero": np.zeros((steps, dim)),
        "smooth": 0.4 * np.sin(2 * np.pi * t * np.arange(1, dim + 1)),
        "noisy": rng.uniform(-0.5, 0.5, (steps, dim)),
        "bang": 0.5 * np.sign(rng.standard_normal((steps, dim))),
    }


def agent_episode(env, env_id: str, name: str, seed: int):
    """The metrics, actions and observations of agent ``name`` (built for the raw task) acting
    on ``env`` for one episode from ``reset(seed=seed)``."""
    agent = agents.make(name, gym.make(env_id))
    taken = []

    def act(obs):
        action, _ = agent.predict(obs, deterministic=True)
        taken.append(action)
        return action

    _, observations, info = episode(env, act, seed)
    return info["metrics"], np.array(taken), observations


def assert_same_records(a, b):
    """Two ``info["metrics"]`` (or trajectories) dicts are equal, NaN equal to NaN."""
    assert dict(a).keys() == dict(b).keys()
    for key in a:
        np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)


def weights(env) -> tuple[float, float]:
    config = env.unwrapped.config
    return config.weights.terminal_weight, config.weights.progress_weight


# ---- the scores are the env's ---------------------------------------------------------------


@pytest.mark.parametrize("env_id", TASKS)
def test_metrics_and_trajectories_are_the_envs_for_the_same_commands(env_id):
    fraction = ALL_ON["action_fraction"]
    for seed, actions in enumerate(action_sequences(env_id).values()):
        _, _, plain = episode(gym.make(env_id), actions, seed)
        wrapped_env = GenericLearnerWrapper(gym.make(env_id), **ALL_ON)
        _, _, wrapped = episode(wrapped_env, actions / fraction, seed)
        assert_same_records(plain["metrics"], wrapped["metrics"])
        assert_same_records(plain["trajectory"], wrapped["trajectory"])
        for key in ("reward_jerk", "reward_terminal", "reward_progress", "jerk_cost"):
            assert plain[key] == wrapped[key]


@pytest.mark.parametrize("env_id", [env_id for env_id in TASKS if "Point" in env_id])
def test_the_optimal_agent_acts_and_scores_the_same(env_id):
    kwargs = {**ALL_ON, "action_fraction": 1.0, "clip_obs": 20.0}
    for seed in (0, 1, 2):
        runs = []
        for env in (gym.make(env_id), GenericLearnerWrapper(gym.make(env_id), **kwargs)):
            runs.append(agent_episode(env, env_id, "optimal", seed))
        (plain, plain_actions, plain_obs), (metrics, actions, obs) = runs
        np.testing.assert_array_equal(plain_actions, actions)
        np.testing.assert_array_equal(plain_obs, obs)  # clip_obs 20 clips none of them
        assert_same_records(plain, metrics)


# ---- returns shift by a constant --------------------------------------------------------------


@pytest.mark.parametrize("env_id", TASKS)
@pytest.mark.parametrize("scale", [1.0, 1e-3])
def test_every_return_shifts_by_the_terminal_weight_at_gamma_one(env_id, scale):
    for seed, actions in enumerate(action_sequences(env_id).values()):
        env = gym.make(env_id)
        plain, _, _ = episode(env, actions, seed)
        terminal_weight, _ = weights(env)
        shaped, _, _ = episode(
            GenericLearnerWrapper(gym.make(env_id), True, reward_scale=scale), actions, seed
        )
        expected = scale * (plain.sum() + terminal_weight)
        size = scale * max(abs(plain.sum()), terminal_weight)
        assert abs(shaped.sum() - expected) <= 1e-9 * size, (env_id, seed)


@pytest.mark.parametrize("env_id", [POINT_1D, ARM])
def test_by_default_the_reward_is_divided_by_the_terminal_weight_and_nothing_else(env_id):
    env = GenericLearnerWrapper(gym.make(env_id))
    terminal_weight, _ = weights(env)
    assert (env.terminal_as_potential, env.reward_scale) == (False, 1.0 / terminal_weight)
    assert (env.action_fraction, env.clip_obs) == (1.0, None)
    for seed, actions in enumerate(action_sequences(env_id).values()):
        plain, plain_obs, _ = episode(gym.make(env_id), actions, seed)
        scaled, obs, _ = episode(env, actions, seed)
        np.testing.assert_array_equal(scaled, plain * (1.0 / terminal_weight))
        np.testing.assert_array_equal(obs, plain_obs)
    unweighted = GenericLearnerWrapper(gym.make(POINT_1D, terminal_weight=0.0))
    assert unweighted.reward_scale == 1.0


@pytest.mark.parametrize("env_id", [POINT_1D, "MinJerk/PointReach2D-v0", ARM])
@pytest.mark.parametrize("gamma", [0.99, 0.9])
def test_discounted_returns_shift_by_a_constant_too(env_id, gamma):
    """Below gamma = 1 both potentials are discounted: the shaped discounted return is that of
    the cost and terminal terms plus terminal_weight + progress_weight."""
    for seed, actions in enumerate(action_sequences(env_id).values()):
        env = gym.make(env_id)
        terminal_weight, progress_weight = weights(env)
        obs, _ = env.reset(seed=seed)
        unshaped = []
        for action in actions:
            obs, _, terminated, truncated, info = env.step(action)
            unshaped.append(info["reward_jerk"] + info["reward_terminal"])
            if terminated or truncated:
                break
        wrapped = GenericLearnerWrapper(gym.make(env_id), True, gamma, reward_scale=1.0)
        shaped, _, _ = episode(wrapped, actions, seed)
        discount = gamma ** np.arange(len(shaped))
        expected = discount @ np.array(unshaped) + terminal_weight + progress_weight
        assert len(shaped) == len(unshaped)
        assert abs(discount @ shaped - expected) <= 1e-9 * max(abs(expected), terminal_weight)


def test_the_shaping_pays_the_terminal_term_along_the_episode():
    env = TerminalPotential(gym.make(POINT_1D))
    rewards, _, info = episode(env, np.zeros((50, 1)), 0)
    # Standing still keeps the error at 1: the potential stays at the start's -1000 and the
    # final one, the terminal term, is the same; only the progress term's last +1 remains.
    np.testing.assert_allclose(rewards[:-1], 0.0, atol=1e-12)
    assert info["reward_terminal"] == pytest.approx(-1000.0, rel=1e-12)
    assert info["reward_potential"] == pytest.approx(0.0, abs=1e-9)
    assert rewards[-1] == pytest.approx(1.0, rel=1e-12)
    moving, _, _ = episode(env, np.full((50, 1), 0.1), 0)
    assert np.count_nonzero(np.abs(moving[:-1]) > 1.0) > 10  # paid while the error grows


def test_an_arm_hold_adds_nothing_and_the_shift_holds():
    plain_env = gym.make(ARM, hold_duration=0.05)
    actions = action_sequences(ARM, 55)["noisy"]
    plain, _, plain_info = episode(plain_env, actions, 3)
    for gamma in (1.0, 0.95):
        env = TerminalPotential(gym.make(ARM, hold_duration=0.05), gamma=gamma)
        shaped, _, info = episode(env, actions, 3)
        assert len(shaped) == len(plain) == 55
        np.testing.assert_array_equal(shaped[-5:], 0.0)  # the hold: every term is 0
        assert_same_records(plain_info["metrics"], info["metrics"])
    assert GenericLearnerWrapper(gym.make(ARM, hold_duration=0.05)).reset(seed=0)


def test_a_time_limit_ends_the_shaped_return_at_the_last_potential():
    env = TerminalPotential(gym.make(POINT_1D, max_episode_steps=20))
    actions = np.full((20, 1), 0.2)
    shaped, observations, info = episode(env, actions, 0)
    plain, _, _ = episode(gym.make(POINT_1D, max_episode_steps=20), actions, 0)
    assert len(shaped) == 20 and info["reward_terminal"] == 0.0
    phi_last = -1000.0 * float(np.square(observations[-1][:3].astype(np.float64)).sum())
    assert shaped.sum() == pytest.approx(plain.sum() + 1000.0 + phi_last, rel=1e-6)


# ---- actions and observations ----------------------------------------------------------------


def test_action_fraction_maps_the_box_onto_a_fraction_of_the_envs():
    env = ActionFraction(gym.make(POINT_1D), 0.25)
    assert env.action_space == gym.make(POINT_1D).action_space
    np.testing.assert_array_equal(env.action(np.array([1.0])), [0.25])
    np.testing.assert_array_equal(env.action(np.array([-3.0])), [-0.25])  # clipped first
    env.reset(seed=0)
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array([bad]))


def test_clip_obs_clips_the_observations_and_their_space():
    env = ClipObservation(gym.make(POINT_1D), 2.0)
    assert env.observation_space.high.max() == 2.0 and env.observation_space.low.min() == -2.0
    _, observations, _ = episode(env, np.full((50, 1), 1.0), 0)
    assert np.abs(observations).max() == 2.0
    assert all(env.observation_space.contains(o) for o in observations)


# ---- Gymnasium, SB3, copies --------------------------------------------------------------------


@pytest.mark.parametrize("env_id", [POINT_1D, "MinJerk/PointReach2D-TargetJump-v0", ARM])
def test_check_env_passes(env_id):
    for kwargs in ({}, {**ALL_ON, "clip_obs": 5.0}):
        env = GenericLearnerWrapper(gym.make(env_id), **kwargs)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env, skip_render_check=True)
        # The checker's one remark on any wrapped env (it prefers the raw one) aside.
        remarks = [str(w.message) for w in caught]
        assert [m for m in remarks if "recommend using the raw environment" not in m] == []


def test_gym_make_of_its_spec_makes_it_again():
    env = GenericLearnerWrapper(gym.make(POINT_1D), reward_scale=1e-3, action_fraction=0.5)
    assert [w.name for w in env.spec.additional_wrappers] == ["GenericLearnerWrapper"]
    again = gym.make(env.spec)
    assert isinstance(again, GenericLearnerWrapper)
    assert (again.reward_scale, again.action_fraction) == (1e-3, 0.5)
    actions = action_sequences(POINT_1D)["noisy"]
    np.testing.assert_array_equal(episode(env, actions, 2)[0], episode(again, actions, 2)[0])


def test_gym_make_vec_sync_runs_wrapped_copies():
    wrapper = partial(GenericLearnerWrapper, terminal_as_potential=True, reward_scale=1e-3)
    vec = gym.make_vec(POINT_1D, num_envs=3, vectorization_mode="sync", wrappers=[wrapper])
    vec.reset(seed=10)
    total = np.zeros(3)
    for _ in range(50):
        _, reward, terminated, _, info = vec.step(np.zeros((3, 1)))
        total += reward
    assert terminated.all() and info["_metrics"].all()
    np.testing.assert_allclose(total, 1e-3 * (-999.0 + 1000.0), rtol=1e-9)
    for i in range(3):
        plain = gym.make(POINT_1D)
        _, _, single = episode(plain, np.zeros((50, 1)), 10 + i)
        assert info["metrics"]["jerk_ratio"][i] == single["metrics"]["jerk_ratio"]
    vec.close()


@pytest.mark.parametrize("env_id", [POINT_1D, ARM])
def test_sb3_make_vec_env_takes_it_as_wrapper_class(env_id):
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(
        env_id,
        n_envs=2,
        seed=5,
        env_kwargs={"render_mode": None},
        wrapper_class=GenericLearnerWrapper,
        wrapper_kwargs={
            "terminal_as_potential": True,
            "reward_scale": 1e-3,
            "action_fraction": 0.5,
        },
    )
    venv.reset()
    total = np.zeros(2)
    for _ in range(50):
        _, reward, dones, infos = venv.step(np.zeros((2, 2 if env_id == ARM else 1)))
        total += reward
    assert dones.all() and all("metrics" in info for info in infos)
    # SB3's Monitor sits below the wrapper: it records the env's own return.
    np.testing.assert_allclose(
        total,
        1e-3 * (np.array([info["episode"]["r"] for info in infos]) + weights_of(env_id)[0]),
        rtol=1e-5,  # Monitor rounds its return to 6 digits
    )
    venv.close()


def weights_of(env_id: str) -> tuple[float, float]:
    return weights(gym.make(env_id))


@pytest.mark.parametrize("env_id", [POINT_1D, ARM])
def test_a_pickled_copy_continues_the_episode(env_id):
    env = GenericLearnerWrapper(gym.make(env_id), **ALL_ON)
    env.reset(seed=4)
    actions = action_sequences(env_id, 50)["noisy"] / ALL_ON["action_fraction"]
    for action in actions[:20]:
        env.step(action)
    copy = pickle.loads(pickle.dumps(env))
    assert isinstance(copy, GenericLearnerWrapper) and copy.action_fraction == 0.5
    for action in actions[20:]:
        a, b = env.step(action), copy.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
    assert_same_records(a[4]["metrics"], b[4]["metrics"])


# ---- the reach's frame -------------------------------------------------------------------------

POINT_TASKS = [env_id for env_id in TASKS if "Point" in env_id]


@pytest.mark.parametrize("env_id", POINT_TASKS)
@pytest.mark.parametrize("name", ["feedback", "optimal"])
def test_in_the_reach_frame_an_isotropic_law_runs_the_same_episode(env_id, name):
    # The baselines' laws treat every axis alike, so H law(H s) = law(s): through the frame
    # they command the same movement (exactly in 1-D, where H is a sign; to float32 rounding
    # of the reflected observations otherwise).
    for seed in (0, 5):
        plain, _, _ = agent_episode(gym.make(env_id), env_id, name, seed)
        framed, _, _ = agent_episode(ReachFrame(gym.make(env_id)), env_id, name, seed)
        for key in ("jerk_ratio", "return", "peak_speed"):
            if env_id == POINT_1D:
                assert framed[key] == plain[key], key
            else:
                np.testing.assert_allclose(
                    framed[key], plain[key], rtol=1e-6, atol=1e-7, err_msg=key
                )
        assert framed["success"] == plain["success"]


@pytest.mark.parametrize("env_id", [POINT_1D, "MinJerk/PointReach3D-v0"])
def test_every_reach_starts_on_the_first_axis_and_commands_are_reflected(env_id):
    dim = gym.spec(env_id).kwargs.get("dim", 2)
    for seed in range(8):
        plain, framed = gym.make(env_id), ReachFrame(gym.make(env_id))
        raw, _ = plain.reset(seed=seed)
        seen, _ = framed.reset(seed=seed)
        start = raw[:dim].astype(np.float64)
        np.testing.assert_allclose(seen[:dim], np.eye(dim)[0] * np.linalg.norm(start), atol=1e-6)
        frame = framed._frame
        np.testing.assert_allclose(frame @ frame, np.eye(dim), atol=1e-12)  # a reflection
        action = np.linspace(-0.3, 0.2, dim)
        raw, *_ = plain.step(frame @ action)
        seen, *_ = framed.step(action)
        np.testing.assert_allclose(
            seen[:-2], (raw[:-2].reshape(-1, dim) @ frame).ravel(), atol=1e-5
        )
        np.testing.assert_array_equal(seen[-2:], raw[-2:])  # the clock is not reflected
    if dim == 1:  # in 1-D a reach to the left is one to the right: the sign of the start
        signs = {float(np.sign(gym.make(env_id).reset(seed=s)[0][0])) for s in range(8)}
        assert signs == {-1.0, 1.0}


def test_reach_frame_passes_check_env_pickles_and_refuses_the_arm():
    for env_id in (POINT_1D, "MinJerk/PointReach2D-TargetJump-v0"):
        env = ReachFrame(gym.make(env_id))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_env(env, skip_render_check=True)
        for _ in range(3):
            assert env.observation_space.contains(env.reset(seed=1)[0])
    env = ReachFrame(gym.make("MinJerk/PointReach2D-v0"))
    env.reset(seed=3)
    env.step(np.array([0.1, -0.2]))
    copy = pickle.loads(pickle.dumps(env))
    a, b = env.step(np.array([0.3, 0.1])), copy.step(np.array([0.3, 0.1]))
    np.testing.assert_array_equal(a[0], b[0])
    with pytest.raises(ValueError, match="point-mass environment of the suite"):
        ReachFrame(gym.make(ARM))
    with pytest.raises(ValueError, match="point mass's"):
        ReachFrame(envs.memory.EventFeatures(gym.make("MinJerk/PointReach2D-TargetJump-v0")))


# ---- arguments and imports ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gamma": 0.0}, r"gamma must be > 0"),
        ({"gamma": 1.5}, r"gamma must be in \(0, 1\]"),
        ({"gamma": math.nan}, r"gamma must be a finite real number > 0"),
        ({"reward_scale": 0.0}, r"reward_scale must be > 0"),
        ({"reward_scale": -1.0}, r"reward_scale must be > 0"),
        ({"reward_scale": math.inf}, r"reward_scale must be a finite real number > 0"),
        ({"action_fraction": 0.0}, r"action_fraction must be > 0"),
        ({"action_fraction": 1.01}, r"action_fraction must be in \(0, 1\]"),
        ({"action_fraction": "half"}, r"action_fraction must be a finite real number > 0"),
        ({"clip_obs": 0.0}, r"clip_obs must be > 0"),
        ({"clip_obs": -5.0}, r"clip_obs must be > 0"),
        ({"terminal_as_potential": "yes"}, r"terminal_as_potential must be True or False"),
    ],
)
def test_bad_arguments_raise_value_error_naming_the_parameter_and_range(kwargs, message):
    with pytest.raises(ValueError, match=message):
        GenericLearnerWrapper(gym.make(POINT_1D), **kwargs)


def test_the_single_wrappers_check_their_arguments_and_envs():
    with pytest.raises(ValueError, match=r"reward_scale must be > 0"):
        ScaleReward(gym.make(POINT_1D), 0.0)
    with pytest.raises(ValueError, match=r"action_fraction must be in \(0, 1\]"):
        ActionFraction(gym.make(POINT_1D), 2.0)
    with pytest.raises(ValueError, match=r"clip_obs must be > 0"):
        ClipObservation(gym.make(POINT_1D), -1.0)
    with pytest.raises(ValueError, match=r"gamma must be in \(0, 1\]"):
        TerminalPotential(gym.make(POINT_1D), gamma=2.0)
    with pytest.raises(ValueError, match="point-mass or arm environment of the suite"):
        TerminalPotential(gym.make("Pendulum-v1"))
    with pytest.raises(ValueError, match=r"action space must be Box\(-1, 1\)"):
        ActionFraction(gym.make("Pendulum-v1"), 0.5)  # Box(-2, 2)


def test_importing_the_wrappers_imports_neither_torch_nor_mujoco():
    script = "import sys, envs, envs.wrappers; print(*sorted(sys.modules))"
    loaded = set(subprocess.check_output([sys.executable, "-c", script], text=True).split())
    assert not {"torch", "mujoco", "stable_baselines3"} & loaded
