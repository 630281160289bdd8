"""The scored cost as a task parameter (envs.costs): the variance and torque-change tasks.

Each cost is checked against a closed form: the least-variance plan scores a variance ratio
of 1, the environment's noise spreads its endpoint as the closed form predicts, the LQ law
with control-dependent noise earns its predicted expected return, the arm's torque change is
the exact integral of the activation filter's, and the least torque-change reach costs less
than the minimum-jerk one on the arm.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import envs  # noqa: F401
from envs.costs import (
    COSTS,
    arm_torque_change_plan,
    filter_torque_change_factor,
    unit_min_variance,
    variance_step_weights,
)
from envs.hypotheses import min_variance_optimum, simulated_variance_error

VARIANCE_ID = "MinJerk/PointReach1D-Variance-v0"
TORQUE_ID = "MinJerk/ArmReach-TorqueChange-v0"
REACH = {"start": [0.0], "target": [0.1], "duration": 0.5}


def _episode(env, agent, seed, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    total, done = 0.0, False
    while not done:
        action, _ = agent.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        done = terminated or truncated
    return total, info


def test_the_variance_weights_put_the_least_variance_reach_at_one():
    optimum = min_variance_optimum(0.0, 1.0, 1.0, 50, 50, 1.0)
    q = variance_step_weights(3, 50, 50)
    assert float(np.sum(q * optimum.command[:, 0] ** 2)) == pytest.approx(1.0, rel=1e-12)
    assert unit_min_variance(3, 50, 50) == pytest.approx(optimum.variance, rel=1e-12)
    assert not q.flags.writeable


def test_the_least_variance_plan_scores_one_and_the_minimum_jerk_plan_more():
    env = gym.make(VARIANCE_ID, command_noise=0.0)
    _, info = _episode(env, agents.make("min_variance", env), 0, REACH)
    assert info["metrics"]["variance_ratio"] == pytest.approx(1.0, abs=1e-9)
    assert info["metrics"]["success"] == 1.0
    total, info = _episode(env, agents.make("min_jerk", env), 0, REACH)
    assert info["metrics"]["variance_ratio"] == pytest.approx(1.8108, abs=1e-3)
    # Every point task reports the variance ratio; the jerk task scores jerk.
    plain = gym.make("MinJerk/PointReach1D-v0")
    _, info = _episode(plain, agents.make("min_jerk", plain), 0, REACH)
    assert info["metrics"]["variance_ratio"] == pytest.approx(1.8108, abs=1e-3)
    assert info["metrics"]["variance_cost"] == 0.0  # no noise: no variance in m^2


def test_the_variance_term_sums_to_the_ratio_and_the_cost_in_metres():
    env = gym.make(VARIANCE_ID)
    env.reset(seed=3)
    terms, costs = 0.0, 0.0
    rng = np.random.default_rng(0)
    done = False
    while not done:
        _, reward, done, _, info = env.step(rng.uniform(-0.3, 0.3, 1))
        terms += info["reward_variance"]
        costs += info["variance_cost"]
        assert reward == info["reward_variance"] + info["reward_terminal"] + info["reward_progress"]
    metrics = info["metrics"]
    assert -terms == pytest.approx(metrics["variance_ratio"], rel=1e-12)
    assert costs == pytest.approx(metrics["variance_cost"], rel=1e-12)
    predicted = 0.02**2 * metrics["amplitude"] ** 2 * unit_min_variance(3, 50, 50)
    assert metrics["variance_cost"] == pytest.approx(metrics["variance_ratio"] * predicted)


def test_the_command_noise_is_seeded_and_the_same_in_the_vector_env():
    def rollout(seed):
        env = gym.make(VARIANCE_ID)
        agent = agents.make("min_variance", env)
        return _episode(env, agent, seed)[1]["trajectory"]["pos"][:, 0]

    np.testing.assert_array_equal(rollout(5), rollout(5))
    assert not np.array_equal(rollout(5), rollout(6))
    vector = gym.make_vec(VARIANCE_ID, num_envs=3, vectorization_mode="vector_entry_point")
    agent = agents.make("min_variance", vector)
    obs, _ = vector.reset(seed=5)
    for _ in range(50):
        obs, _, _, _, info = vector.step(agent.predict(obs)[0])
    single = gym.make(VARIANCE_ID)
    _, single_info = _episode(single, agents.make("min_variance", single), 6)
    assert info["metrics"]["endpoint_error"][1] == single_info["metrics"]["endpoint_error"]


def _hold_variance(env, agent, episodes, hold_steps):
    """The sample variance of the position summed over knots N..N+H (zero input in the hold)
    over ``episodes`` seeded episodes of the fixed reach."""
    ends = np.empty((episodes, 3))
    for seed in range(episodes):
        _, info = _episode(env, agent, seed, REACH)
        trajectory = info["trajectory"]
        ends[seed] = [trajectory[key][50, 0] for key in ("pos", "vel", "acc")]
    t = 0.01 * np.arange(hold_steps + 1)
    positions = ends[:, :1] + ends[:, 1:2] * t + ends[:, 2:3] * t**2 / 2
    return float(np.sum(np.var(positions, axis=0, ddof=1)))


@pytest.mark.slow
def test_the_environment_spreads_the_endpoint_as_the_closed_form_predicts():
    """2000 seeded episodes of the open-loop least-variance plan: the environment's endpoint
    variance over the hold lies within 3 standard deviations of its estimate (about 9.6%) of
    the closed form's V, and is reported against the 5% of the task's bar."""
    env = gym.make(VARIANCE_ID)
    agent = agents.make("min_variance", env)
    optimum = min_variance_optimum(0.0, 0.1, 0.5, 50, 50, 0.02)
    measured = _hold_variance(env, agent, 2000, 50)
    error = simulated_variance_error(optimum, 2000)
    assert abs(measured - optimum.variance) <= 3 * error
    assert abs(measured / optimum.variance - 1) <= 0.05


def test_the_lq_law_with_command_noise_earns_its_predicted_expected_return():
    vector = gym.make_vec(VARIANCE_ID, num_envs=1000, vectorization_mode="vector_entry_point")
    optimal = agents.make("optimal", vector)
    obs, _ = vector.reset(seed=0, options=REACH)
    predicted = optimal.predicted_return(obs[0])
    returns = np.zeros(1000)
    for _ in range(50):
        obs, reward, _, _, info = vector.step(optimal.predict(obs)[0])
        returns += reward
    assert abs(returns.mean() - predicted) <= 3 * returns.std(ddof=1) / np.sqrt(1000)
    # The certainty-equivalent law (the noiseless LQ gains) earns less under the noise.
    noiseless = agents.make("optimal", gym.make(VARIANCE_ID, command_noise=0.0))
    obs, _ = vector.reset(seed=0, options=REACH)
    other = np.zeros(1000)
    for _ in range(50):
        obs, reward, _, _, _ = vector.step(noiseless.predict(obs)[0])
        other += reward
    assert other.mean() < returns.mean()
    assert info["metrics"]["success"].mean() == 1.0


def test_the_noiseless_variance_optimum_is_the_lq_optimum():
    env = gym.make(VARIANCE_ID, command_noise=0.0)
    optimal = agents.make("optimal", env)
    obs, _ = env.reset(seed=2)
    predicted = optimal.predicted_return(obs)
    total, _ = _episode(env, optimal, 2)
    assert total == pytest.approx(predicted, abs=1e-9)
    for name in ("min_variance", "feedback", "min_jerk"):
        assert _episode(env, agents.make(name, env), 2)[0] < total


def test_the_arm_torque_change_is_the_filters_exact_integral():
    env = gym.make(TORQUE_ID).unwrapped
    obs, _ = env.reset(seed=0)
    tau = env.model.actuator_dynprm[:, 0]
    peak = np.array([25.0, 8.0])
    rng = np.random.default_rng(1)
    for _ in range(10):
        before = obs[4:6].astype(np.float64)
        act_before = env.data.act.copy()
        action = rng.uniform(-0.3, 0.3, 2)
        obs, _, _, _, info = env.step(action)
        factor = np.array([filter_torque_change_factor(t, 0.01) for t in tau])
        expected = float(np.sum(peak**2 * factor * (action - act_before) ** 2))
        assert info["torque_change_cost"] == pytest.approx(expected, rel=1e-12)
        # MuJoCo integrates the filter as the exponential it is (RK4: 3e-9 per step).
        decay = np.exp(-0.01 / tau)
        np.testing.assert_allclose(
            env.data.act, action + (act_before - action) * decay, rtol=0, atol=1e-8
        )
        assert np.allclose(before, act_before, atol=1e-6)


def test_the_least_torque_change_reach_scores_about_one_below_the_minimum_jerk_reach():
    env = gym.make(TORQUE_ID)
    mtc = agents.make("min_torque_change", env)
    mj = agents.make("min_jerk", env)
    assert "min_torque_change" in agents.agents_for(env)
    assert "min_torque_change" not in agents.agents_for("MinJerk/ArmReach-v0")
    start = env.unwrapped.config.start_hand
    for angle in (0.0, 90.0, 225.0):
        offset = 0.1 * np.array([np.cos(np.radians(angle)), np.sin(np.radians(angle))])
        options = {"target": start + offset}
        _, info = _episode(env, mtc, 0, options)
        ratio = info["metrics"]["torque_change_ratio"]
        assert 1.0 <= ratio <= 1.01 and info["metrics"]["success"] == 1.0
        _, other = _episode(env, mj, 0, options)
        assert other["metrics"]["torque_change_ratio"] > ratio
        assert other["metrics"]["jerk_ratio"] < info["metrics"]["jerk_ratio"]


def test_every_arm_episode_reports_its_torque_change_ratio():
    env = gym.make("MinJerk/ArmReach-v0")
    target = env.reset(seed=0)[1]["target"]
    _, info = _episode(env, agents.make("feedback", env), 0)
    metrics = info["metrics"]
    plan = arm_torque_change_plan(env.unwrapped.config.start_angles, target, 0.5, 50, 0.05)
    assert metrics["torque_change_ratio"] == pytest.approx(
        metrics["torque_change_cost"] / plan.cost, rel=1e-12
    )
    assert 1.0 < metrics["torque_change_ratio"] < 1.1


@pytest.mark.parametrize(
    ("env_id", "kwargs", "match"),
    [
        ("MinJerk/PointReach1D-v0", {"cost": "snap"}, "cost must be one of"),
        ("MinJerk/PointReach1D-v0", {"cost": "torque_change"}, "cost must be one of"),
        ("MinJerk/ArmReach-v0", {"cost": "variance"}, "cost must be one of"),
        ("MinJerk/PointReach1D-v0", {"command_noise": 0.2}, "command_noise must be in"),
        ("MinJerk/PointReach1D-v0", {"command_noise": -0.1}, "command_noise"),
        ("MinJerk/PointReach1D-v0", {"variance_hold": 0.015}, "variance_hold must be a whole"),
        ("MinJerk/PointReach2D-v0", {"command_noise": 0.01, "target_jump": True}, "command_noise"),
        ("MinJerk/PointReach2D-v0", {"cost": "variance", "perturbation": True}, "cost 'jerk'"),
        ("MinJerk/ArmReach-v0", {"cost": "torque_change", "target_jump": True}, "cost must be"),
    ],
)
def test_bad_cost_parameters_are_refused_by_name(env_id, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(env_id, **kwargs)


def test_the_families_offer_their_costs():
    assert COSTS == {"point": ("jerk", "variance"), "arm": ("jerk", "torque_change")}
    assert gym.spec(VARIANCE_ID).kwargs["cost"] == "variance"
    assert gym.spec(TORQUE_ID).kwargs == {"cost": "torque_change"}


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "ratio", "stages"),
    [
        ("ArmReach-TorqueChange-v0", "torque_change_ratio", ("ArmReach-TorqueChange-v0",)),
        (
            "PointReach1D-Variance-v0",
            "variance_ratio",
            ("PointReach1D-Variance-v0-stage1", "PointReach1D-Variance-v0"),
        ),
    ],
)
def test_the_shipped_policies_of_the_costs_pass_their_bars(name, ratio, stages):
    """100 held-out episodes (seeds 1000000 + j), deterministic: success >= 90% and the cost's
    own ratio <= 1.5 (medians), trained in at most 30 minutes (the stages named here)."""
    import json
    from pathlib import Path

    from agents import training

    models = Path(__file__).resolve().parents[1] / "models"
    result = training.evaluate_bars(models / name, episodes=100, write=False)
    assert result["bars"][ratio]["limit"] == 1.5 and result["bars"]["success"]["limit"] == 0.9
    assert result["all_bars_pass"], result["bars"]
    wall = sum(
        json.loads((models / stage / "training.json").read_text())["wall_time_s"]
        for stage in stages
    )
    assert wall <= 1800


@pytest.mark.slow
def test_the_movements_script_writes_every_cost_of_every_movement(tmp_path):
    import importlib.util
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "hypothesis_movements.py"
    spec = importlib.util.spec_from_file_location("hypothesis_movements", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "hypotheses.json").read_text())
    arm, point = data["arm"], data["point"]
    assert set(arm) == {label for label, _, _ in script.ARM_AGENTS}
    optimum = arm["min torque change"]
    for reach, movement in arm["min jerk"].items():
        assert movement["curvature"] < 1e-4  # straight, up to the tracking error
        # The torque-change optimum costs less torque change and more jerk, and curves.
        assert optimum[reach]["torque_change_ratio"] < movement["torque_change_ratio"]
        assert optimum[reach]["jerk_ratio"] > movement["jerk_ratio"]
        assert optimum[reach]["curvature"] > 0.005
    assert point["min variance (open loop)"]["variance_ratio"] == pytest.approx(1.0, abs=1e-9)
    assert point["min jerk"]["variance_ratio"] > 1.5
    assert (tmp_path / "figures" / "hypotheses_movements.png").stat().st_size > 10_000
    assert "| min torque change | lateral 30 cm |" in (tmp_path / "hypotheses.md").read_text()
    with pytest.raises(SystemExit) as exit_info:
        script.main(["--episodes", "3"])
    assert exit_info.value.code == 2
