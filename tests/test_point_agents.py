"""Baseline agents on the point-mass tasks: the known optimum, the discrete bound, jumps, pushes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import envs
from agents.point_baselines import _riccati, jump_lq_solution, lq_solution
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


@pytest.mark.parametrize("env_id", [i for i in envs.POINT_ENV_IDS if "TargetJump" not in i])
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


def test_optimal_under_target_jumps_earns_its_predicted_expected_return():
    # Under jumps the optimum is one of the expected return: a single episode may favour
    # another agent (feedback, which does not hedge, wins when the jump is small), the mean
    # may not. The realised mean must match the predicted expectation within sampling error.
    env = gym.make("MinJerk/PointReach2D-TargetJump-v0")
    optimal = agents.make("optimal", env)
    others = {name: agents.make(name, env) for name in ("feedback", "min_jerk", "zero")}
    episodes = 600
    best, predicted = np.zeros(episodes), np.zeros(episodes)
    for seed in range(episodes):
        best[seed], info, first_obs = run_episode(env, optimal, seed)
        predicted[seed] = optimal.predicted_return(first_obs)
        assert info["metrics"]["endpoint_error"] <= 0.02 * info["metrics"]["amplitude"]
    gap = best - predicted
    assert abs(gap.mean()) <= 4 * gap.std() / np.sqrt(episodes)
    for name, agent in others.items():
        values = np.array([run_episode(env, agent, seed)[0] for seed in range(200)])
        paired = best[:200] - values
        # feedback, the closest, is 1.4 below on average (standard error of the mean 0.1)
        assert paired.mean() > 0.5 + 4 * paired.std() / np.sqrt(200), name


def test_optimal_cancels_a_push_once_it_has_seen_it():
    # The reward scores the sum of the agent's jerk and the push's, so once the first pulse
    # step has shown the push, the optimum cancels the rest and the sum plays the nominal
    # law: the episode costs the nominal value plus what the unforeseeable first step adds.
    env = gym.make("MinJerk/PointReach2D-Perturbed-v0")
    cfg = env.unwrapped.config
    optimal = agents.make("optimal", env)
    feedback = agents.make("feedback", env)
    phi, gamma = chain_integrator(3, 1.0 / 50)
    gains, values = _riccati(3, 50, cfg.weights.cost_weight, cfg.weights.terminal_weight)
    r = cfg.weights.cost_weight / (50 * 720)
    for seed in range(10):
        value, info, first_obs = run_episode(env, optimal, seed)
        direction = env.unwrapped._batch.pulse_direction[0]
        m = info["metrics"]
        onset = round(m["perturbation_time"] / cfg.control_step)
        push = cfg.pulse_profile[0] * m["duration"] ** 3 / m["amplitude"] * direction
        e = first_obs[:6].astype(np.float64).reshape(3, 2)
        for k in range(onset):
            e = phi @ e + np.outer(gamma, -gains[k] @ e)
        u = -gains[onset] @ e
        after = phi @ e + np.outer(gamma, u)
        shift = np.outer(gamma, push)
        p = values[onset + 1]
        extra = r * (2 * u @ push + push @ push)
        extra += 2 * np.einsum("id,ij,jd->", shift, p, after) + np.einsum(
            "id,ij,jd->", shift, p, shift
        )
        assert value == pytest.approx(optimal.predicted_return(first_obs) - extra, abs=1e-5)
        assert value > run_episode(env, feedback, seed)[0]


@pytest.mark.parametrize(
    "env_id", ["MinJerk/PointReach2D-TargetJump-v0", "MinJerk/PointReach2D-Perturbed-v0"]
)
def test_optimal_answers_the_same_when_asked_twice(env_id):
    # Its memory follows steps, not calls: a second predict for the same observation (to log
    # it, say) changes nothing.
    env = gym.make(env_id)
    for seed in range(5):
        once, _, _ = run_episode(env, agents.make("optimal", env), seed)
        agent = agents.make("optimal", env)
        obs, _ = env.reset(seed=seed)
        total, done, start = 0.0, False, True
        while not done:
            first, _ = agent.predict(obs, episode_start=np.array([start]))
            again, _ = agent.predict(obs, episode_start=np.array([False]))
            np.testing.assert_array_equal(first, again)
            start = False
            obs, reward, terminated, truncated, _ = env.step(first)
            total += reward
            done = terminated or truncated
        assert total == pytest.approx(once, abs=1e-12)


def _scenario_optimum(order, steps, r, w, e0, probabilities, shifts):
    """Brute force: the least expected cost over a shared pre-jump input sequence and one
    continuation per (jump step j, shift delta) scenario, as one least-squares problem."""
    phi, gamma = chain_integrator(order, 1.0 / steps)
    powers = [np.linalg.matrix_power(phi, m) for m in range(steps + 1)]
    unit = np.eye(order)[0]
    scenarios = [(j, d, pj * wd) for j, pj in enumerate(probabilities) if pj for d, wd in shifts]
    scenarios.append((steps + 1, 0.0, 1.0 - sum(probabilities)))  # no jump
    width = steps + sum(steps - j for j, _, _ in scenarios if j <= steps)
    rows, rhs, column = [], [], steps
    for j, delta, weight in scenarios:
        root = np.sqrt(weight)
        own = {}
        for t in range(steps):
            row = np.zeros(width)
            if t < j:
                row[t] = np.sqrt(r) * root
            else:
                own[t] = column + t - j
                row[own[t]] = np.sqrt(r) * root
            rows.append(row)
            rhs.append(0.0)
        # e_N = Phi^N e0 + sum_t Phi^(N-1-t) Gamma u_t - Phi^(N-j) unit delta
        drift = powers[steps] @ e0
        if j <= steps:
            drift = drift - powers[steps - j] @ unit * delta
        block = np.zeros((order, width))
        for t in range(steps):
            block[:, own.get(t, t)] = powers[steps - 1 - t] @ gamma
        rows.extend(np.sqrt(w) * root * block)
        rhs.extend(-np.sqrt(w) * root * drift)
        if j <= steps:
            column += steps - j
    a, b = np.array(rows), np.array(rhs)
    z, *_ = np.linalg.lstsq(a, b, rcond=None)
    return float(np.sum((a @ z - b) ** 2)), z[0]


def test_jump_lq_solution_is_the_scenario_optimum():
    order, steps, cost_weight, terminal_weight = 3, 8, 1.0, 50.0
    r = cost_weight / (steps * 720)
    probabilities = (0.0, 0.0, 0.3, 0.25, 0.0, 0.2, 0.0, 0.0, 0.05)  # 0.2: no jump
    reach_shifts = [(-0.3, 0.5), (-0.9, 0.5)]
    side_shifts = [(0.7, 0.5), (-0.7, 0.5)]
    mean = sum(d * wd for d, wd in reach_shifts)
    square = sum(d * d * wd for d, wd in reach_shifts)
    side = sum(d * d * wd for d, wd in side_shifts)
    gains, offsets, s_mat, s_vec, const, const_side = jump_lq_solution(
        order, steps, cost_weight, terminal_weight, probabilities, mean, square, side
    )
    e0 = np.array([-1.0, 0.0, 0.0])
    reach_cost, first_input = _scenario_optimum(
        order, steps, r, terminal_weight, e0, probabilities, reach_shifts
    )
    side_cost, side_input = _scenario_optimum(
        order, steps, r, terminal_weight, np.zeros(3), probabilities, side_shifts
    )
    assert e0 @ s_mat @ e0 + 2 * s_vec @ e0 + const == pytest.approx(reach_cost, rel=1e-9)
    assert const_side == pytest.approx(side_cost, rel=1e-9)
    assert -gains[0] @ e0 - offsets[0] == pytest.approx(first_input, rel=1e-9)
    assert abs(side_input) < 1e-12
    # No jump at all: the nominal law and value.
    nominal_gains, p0 = lq_solution(order, steps, cost_weight, terminal_weight)
    gains, offsets, s_mat, s_vec, const, const_side = jump_lq_solution(
        order, steps, cost_weight, terminal_weight, (0.0,) * (steps + 1), mean, square, side
    )
    np.testing.assert_allclose(gains, nominal_gains, rtol=1e-12)
    np.testing.assert_allclose(s_mat, p0, rtol=1e-12)
    assert not np.any(offsets) and not np.any(s_vec) and const == const_side == 0.0


def test_jump_statistics_match_the_environment_draws():
    from envs.point_reach import PointReachBatch, PointReachConfig
    from envs.reaching import DRAWS_PER_EPISODE

    cfg = PointReachConfig.from_kwargs(
        dim=3,
        duration_range=(0.37, 0.37),
        target_jump=True,
        jump_window=(0.0, 0.33),
        jump_angle_range_deg=(10.0, 120.0),
        jump_probability=0.7,
    )
    copies = 40000
    batch = PointReachBatch(cfg, copies, record=False)
    batch.reset(np.arange(copies), np.random.default_rng(0).random((copies, DRAWS_PER_EPISODE)))
    probabilities = cfg.target_jump.step_probabilities(37)
    assert probabilities.sum() == pytest.approx(0.7, rel=1e-12)
    counts = np.bincount(batch.jump_step[batch.jump_step >= 0], minlength=38) / copies
    se = np.sqrt(probabilities * (1 - probabilities) / copies)
    assert np.all(np.abs(counts - probabilities) <= 4 * se + 1e-12)
    jumped = batch.jump_step >= 0
    reach = batch.target[jumped] - batch.start[jumped]
    moved = (batch.jump_target[jumped] - batch.target[jumped]) / batch.amplitude[jumped, None]
    unit = reach / np.linalg.norm(reach, axis=1, keepdims=True)
    along = np.einsum("bd,bd->b", moved, unit)
    side = moved - along[:, None] * unit
    draws = (along, along**2, np.einsum("bd,bd->b", side, side))
    for value, sample in zip(cfg.target_jump.shift_moments(), draws):
        assert abs(sample.mean() - value) <= 4 * sample.std() / np.sqrt(len(sample))
    assert np.abs(side.mean(axis=0)).max() <= 4 * side.std() / np.sqrt(len(side))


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


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"probabilities": (0.5, 0.7, 0.0, 0.0)}, "probabilities must be finite"),
        ({"probabilities": (float("nan"), 0.0, 0.0, 0.0)}, "probabilities must be finite"),
        ({"probabilities": (0.0, -0.1, 0.0, 0.0)}, "probabilities must be finite"),
        ({"probabilities": (0.0, 0.1)}, "probabilities must have 4 entries"),
        ({"shift_square": -1.0}, "shift_square must be"),
        ({"side_square": float("inf")}, "side_square must be"),
        ({"shift_mean": float("nan")}, "shift_mean must be finite"),
        ({"steps": 0, "probabilities": (0.0,)}, "steps must be an integer >= 1"),
    ],
)
def test_jump_lq_solution_refuses_bad_statistics(bad, match):
    options = dict(
        order=3,
        steps=3,
        cost_weight=1.0,
        terminal_weight=10.0,
        probabilities=(0.0, 0.2, 0.0, 0.0),
        shift_mean=-0.1,
        shift_square=0.1,
        side_square=0.1,
    )
    options.update(bad)
    with pytest.raises(ValueError, match=match):
        jump_lq_solution(**options)


@pytest.mark.parametrize(
    "window, steps, match",
    [((0.5, 0.2), 10, "jump_window"), ((0.1, 1.5), 10, "jump_window"), ((0.1, 0.4), 0, "steps")],
)
def test_jump_step_probabilities_refuse_bad_arguments(window, steps, match):
    from envs.variants import TargetJump

    with pytest.raises(ValueError, match=match):
        TargetJump(window=window).step_probabilities(steps)
