"""The MuJoCo arm reaching suite: envs/arm_reach.py and its registration.

Oracles: the arm's closed-form kinematics (envs/arm_model.py), an independent MuJoCo replay of
the jerk measurement, and the analytic minimum-jerk cost 720 A^2/D^5
(docs/science.md#the-cost-720-a2d5).

Tolerances:
- ``EXACT`` 1e-12: one quantity computed two ways in float64 (a few ulps of O(1) numbers).
- ``FLOAT32`` 1e-6 relative: observations are float32 (eps 6e-8) of numbers of order 1-10.
- The jerk-cost convergence: the measured cost (sum of |a_{i+1} - a_i|^2 / h over physics
  steps) differs from 720 A^2/D^5 at second order in h (the acceleration's piecewise-linear
  interpolation and the O(h^2) tracking error of a held command); measured relative errors
  -7.9e-5, -2.0e-5, -5.0e-6 at h = 2, 1, 0.5 ms, so each halving divides the error by 4.

Speed (a benchmark, not a test; scripts/bench_envs.py times it): ``gym.make`` with random
actions, 5 physics steps (RK4, 2 ms) per 10 ms control step, against Gymnasium's Reacher-v5
(2 RK4 steps) in the same run, on the 2-core development machine while two training runs
shared it. Interleaved blocks of 5000 steps: with ``action_space.sample()`` in the loop,
best 14.8k vs 15.4k steps/s (ratio of bests 0.97, median of paired ratios 0.88); with
pre-drawn actions (as bench_envs.py), best 23.7k vs 30.9k (0.77; median paired 0.79; 0.81 in
0.5 s blocks). The physics alone (5 RK4 steps and a forward pass, 31 us) costs as much as a
whole Reacher step (32 us); the Python of a step is about 6 us.
"""

from __future__ import annotations

import ast
import inspect
import math
import pickle
import re
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from envs import arm_model as am
from envs import arm_physics
from envs.analytic import min_jerk, min_jerk_cost
from envs.arm_reach import (
    HAND_ACCELERATION_LIMIT,
    JOINT_SPEED_LIMIT,
    OBS_ACTIVATION,
    OBS_AMPLITUDE,
    OBS_HAND_POSITION,
    OBS_JOINT_ANGLE,
    OBS_JOINT_VELOCITY,
    OBS_SIZE,
    OBS_STEP_FRACTION,
    OBS_TIME_TO_GO,
    ArmReachEnv,
    EpisodeMetrics,
    decode_observation,
)
from envs.metrics import metric_keys
from envs.reaching import reward_term_names
from envs.registration import ARM_ENV_IDS, ARM_TASKS, ENV_IDS, POINT_ENV_IDS

EXACT = 1e-12
FLOAT32 = 1e-6
ARM_IDS = list(ARM_ENV_IDS)
REACH_DURATION = 0.5
AMPLITUDE = 0.10


def _random_episode(env, seed: int, rng: np.random.Generator):
    """Run one episode of uniform random actions; return the (obs, reward, info) of each step."""
    obs, _ = env.reset(seed=seed)
    records = [(obs, None, None)]
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2))
        records.append((obs, reward, info))
        done = terminated or truncated
    return records


def _site(model, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)


# --------------------------------------------------------------------------------------------
# Registration, start state, checkers
# --------------------------------------------------------------------------------------------


def test_registration():
    assert ARM_IDS == [
        "MinJerk/ArmReach-v0",
        "MinJerk/ArmReach-TargetJump-v0",
        "MinJerk/ArmReach-Perturbed-v0",
        "MinJerk/ArmReach-TorqueChange-v0",
    ]
    assert ENV_IDS == POINT_ENV_IDS + ARM_ENV_IDS
    for env_id, kwargs in zip(ARM_IDS, ARM_TASKS.values()):
        spec = gym.spec(env_id)
        assert spec.entry_point == "envs.arm_reach:ArmReachEnv"
        # No registered limit (gym.make would stack a TimeLimit of it): the made env's spec
        # carries the horizon of its configuration.
        assert spec.max_episode_steps is None
        assert spec.kwargs == kwargs
        assert gym.make(env_id).spec.max_episode_steps == 50


def test_import_envs_does_not_load_mujoco():
    import subprocess
    import sys

    code = "import sys, envs; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_hand_starts_where_forward_kinematics_puts_it():
    env = ArmReachEnv()
    obs, info = env.reset(seed=0)
    hand = am.forward_kinematics(am.start_angles())
    site = env.data.site_xpos[_site(env.model, am.HAND_SITE)]
    np.testing.assert_allclose(site[:2], hand, rtol=0, atol=EXACT)
    np.testing.assert_allclose(info["start"], hand, rtol=0, atol=EXACT)
    np.testing.assert_allclose(obs[OBS_JOINT_ANGLE], 0.0, atol=0)
    np.testing.assert_array_equal(env.data.qpos, am.start_angles())
    # At rest, no activation, the hand 1 A from the target, all the time to go.
    assert not obs[OBS_JOINT_VELOCITY].any() and not obs[OBS_ACTIVATION].any()
    np.testing.assert_allclose(np.linalg.norm(obs[OBS_HAND_POSITION]), 1.0, rtol=FLOAT32)
    assert obs[OBS_TIME_TO_GO] == 1.0
    assert obs[OBS_STEP_FRACTION] == np.float32(0.01 / REACH_DURATION)
    np.testing.assert_allclose(obs[OBS_AMPLITUDE], 1.0, rtol=FLOAT32)  # 0.1 m / 0.1 m


def test_physics_and_control_steps():
    env = ArmReachEnv()
    assert env.model.opt.timestep == 0.002 and env.config.control_step == 0.01
    assert env.config.substeps == 5
    assert env.metadata["render_fps"] == 100
    env.reset(seed=0)
    env.step(np.zeros(2))
    assert env.data.time == pytest.approx(0.01, abs=EXACT)
    fine = ArmReachEnv(physics_step=0.001, control_step=0.02)
    assert fine.model.opt.timestep == 0.001 and fine.config.substeps == 20


@pytest.mark.parametrize("env_id", ARM_IDS)
def test_gymnasium_check_env_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", ARM_IDS)
def test_sb3_check_env_without_warnings(env_id):
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(env_id)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_id", ARM_IDS)
def test_reset_with_a_seed_is_reproducible(env_id):
    runs = []
    for _ in range(2):
        env = gym.make(env_id)
        runs.append(_random_episode(env, seed=7, rng=np.random.default_rng(3)))
    assert len(runs[0]) == len(runs[1])
    for (obs_a, rew_a, _), (obs_b, rew_b, _) in zip(*runs):
        np.testing.assert_array_equal(obs_a, obs_b)
        assert rew_a == rew_b
    first, second = (dict(run[-1][2]["metrics"]) for run in runs)
    assert first == pytest.approx(second, nan_ok=True)
    # Another seed draws other episodes (centre-out targets out of 8, jump and push times).
    env = gym.make(env_id)
    targets = {tuple(env.reset(seed=s)[1]["target"].round(9)) for s in range(20)}
    assert len(targets) > 3


@pytest.mark.parametrize("env_id", ARM_IDS)
def test_reward_is_exactly_the_sum_of_the_named_terms(env_id):
    env = gym.make(env_id)
    names = reward_term_names(3)
    assert names == ("reward_jerk", "reward_terminal", "reward_progress")
    cost = env.unwrapped.config.cost  # the term of a competing cost is named after it
    names = (f"reward_{cost}",) + names[1:] if cost != "jerk" else names
    rng = np.random.default_rng(0)
    for seed in range(3):
        records = _random_episode(env, seed, rng)
        total = 0.0
        for _, reward, info in records[1:]:
            assert reward == info[names[0]] + info[names[1]] + info[names[2]]
            total += reward
        metrics = records[-1][2]["metrics"]
        assert metrics["return"] == pytest.approx(total, rel=EXACT)


def test_documented_defaults_match_the_signature():
    doc = inspect.getdoc(ArmReachEnv)
    arguments = doc.split("## Arguments")[1].split("## Version History")[0]
    documented = {
        name: ast.literal_eval(value) for name, value in re.findall(r"``(\w+)=([^`]+)``", arguments)
    }
    signature = inspect.signature(ArmReachEnv.__init__)
    defaults = {name: p.default for name, p in signature.parameters.items() if name != "self"}
    assert documented == defaults
    for section in (
        "## Description",
        "## Action Space",
        "## Observation Space",
        "## Rewards",
        "## Starting State",
        "## Episode End",
        "## Arguments",
        "## Version History",
    ):
        assert section in doc


# --------------------------------------------------------------------------------------------
# Observations, actions, episode end
# --------------------------------------------------------------------------------------------


def test_observation_decodes_to_the_simulated_state():
    env = ArmReachEnv()
    obs, info = env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(20):
        obs, *_ = env.step(rng.uniform(-1, 1, 2))
    assert obs.shape == (OBS_SIZE,) and obs.dtype == np.float32
    # The observation is what _observe (reset and step alike) reads from the simulated state.
    np.testing.assert_array_equal(obs, np.array(env._observe(20)[0], dtype=np.float32))
    decoded = decode_observation(env.config, obs)
    data = env.data
    target = info["target"]
    mujoco.mj_forward(env.model, data)
    site = _site(env.model, am.HAND_SITE)
    hand_vel = am.hand_velocity(data.qpos, data.qvel)
    hand_acc = am.hand_acceleration(data.qpos, data.qvel, data.qacc)
    scale = AMPLITUDE * 10  # the largest entries are ~10 A
    np.testing.assert_allclose(decoded.joint_angle[0], data.qpos, rtol=FLOAT32, atol=FLOAT32)
    np.testing.assert_allclose(decoded.joint_velocity[0], data.qvel, rtol=FLOAT32, atol=FLOAT32)
    np.testing.assert_allclose(decoded.activation[0], data.act, rtol=FLOAT32, atol=FLOAT32)
    np.testing.assert_allclose(
        decoded.hand_error[0], data.site_xpos[site, :2] - target, atol=FLOAT32 * scale
    )
    np.testing.assert_allclose(decoded.hand_velocity[0], hand_vel, rtol=FLOAT32, atol=1e-6)
    np.testing.assert_allclose(decoded.hand_acceleration[0], hand_acc, rtol=1e-5, atol=1e-5)
    assert decoded.steps[0] == 50 and decoded.steps_left[0] == 30
    assert decoded.duration[0] == pytest.approx(REACH_DURATION)
    assert decoded.amplitude[0] == pytest.approx(AMPLITUDE, rel=FLOAT32)
    assert env.observation_space.contains(obs)
    assert np.all(np.isfinite(env.observation_space.low))
    assert np.all(np.isfinite(env.observation_space.high))


def test_actions_are_clipped_and_nonfinite_actions_rejected():
    env = ArmReachEnv()
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0, -0.5]))
    assert info["clipped_actions"] == 1
    assert env.data.ctrl[0] == 1.0
    for bad in ([np.nan, 0.0], [0.0, np.inf]):
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array(bad))
    with pytest.raises(ValueError, match="2 components"):
        env.step(np.zeros(3))
    env = ArmReachEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))


def test_episode_ends_at_the_movement_duration_with_lazy_metrics():
    env = ArmReachEnv()
    env.reset(seed=0)
    for k in range(1, 51):
        obs, reward, terminated, truncated, info = env.step(np.zeros(2))
        assert terminated == (k == 50) and not truncated
        assert (info["reward_terminal"] != 0.0) == (k == 50)
        assert not info["unstable"]
    assert obs[OBS_TIME_TO_GO] == 0.0
    metrics = info["metrics"]
    assert isinstance(metrics, EpisodeMetrics) and isinstance(metrics, dict)
    assert not metrics.computed  # a lazy dict: computed when first read
    expected = set(metric_keys(3)) | {"clipped_actions", "unstable"}
    expected |= {"torque_change_cost", "torque_change_ratio"}
    assert set(metrics) == expected
    assert {"peak_speed_ratio", "max_path_deviation"} <= set(metrics)
    # The zero agent does not move: the endpoint error is the whole reach.
    assert metrics["endpoint_error"] == pytest.approx(AMPLITUDE, rel=1e-9)
    assert metrics["jerk_cost"] == 0.0 and metrics["success"] == 0.0
    assert pickle.loads(pickle.dumps(metrics))["amplitude"] == pytest.approx(AMPLITUDE)
    trajectory = info["trajectory"]
    assert trajectory["pos"].shape == (51, 2) and trajectory["t"][-1] == pytest.approx(0.5)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))


def test_hold_after_the_movement():
    env = ArmReachEnv(hold_duration=0.1)
    env.reset(seed=0)
    rewards = []
    for k in range(1, 61):
        _, reward, terminated, _, info = env.step(np.full(2, 0.1))
        rewards.append((info["reward_jerk"], info["reward_terminal"], info["reward_progress"]))
        assert terminated == (k == 60)
    assert all(r == (0.0, 0.0, 0.0) for r in rewards[50:])
    assert rewards[49][1] != 0.0  # the terminal term scores t = D
    trajectory = info["trajectory"]
    assert len(trajectory["t"]) == 61
    assert info["metrics"]["duration"] == pytest.approx(REACH_DURATION)


def test_random_targets_and_reset_options():
    env = ArmReachEnv(random_targets=True)
    distances = [env.reset(seed=s)[1]["amplitude"] for s in range(30)]
    assert min(distances) >= 0.05 and max(distances) <= 0.15
    assert np.std(distances) > 0.01
    start = am.start_hand_position() + [0.02, -0.03]
    target = start + [0.12, 0.05]
    obs, info = env.reset(options={"start": start, "target": target, "duration": 0.4})
    np.testing.assert_allclose(info["start"], start, atol=EXACT)
    np.testing.assert_allclose(
        env.data.site_xpos[_site(env.model, am.HAND_SITE), :2], start, atol=EXACT
    )
    assert info["duration"] == pytest.approx(0.4) and obs[OBS_STEP_FRACTION] == np.float32(1 / 40)
    decoded = decode_observation(env.config, obs)
    np.testing.assert_allclose(decoded.hand_error[0], start - target, rtol=FLOAT32)
    # Centre-out: each seed picks one of the 8 targets.
    env = ArmReachEnv()
    seen = {tuple(env.reset(seed=s)[1]["target"].round(12)) for s in range(60)}
    expected = {tuple(t.round(12)) for t in am.centre_out_targets()}
    assert seen == expected


@pytest.mark.parametrize(
    "options, name",
    [
        ({"target": [0.9, 0.0]}, r"options\['target'\]"),
        ({"target": [0.509, 0.282]}, r"options\['target'\]"),  # the path leaves the workspace
        ({"start": [0.0, 0.0]}, r"options\['start'\]"),
        ({"duration": 0.505}, r"options\['duration'\]"),
        ({"duration": 0.8}, r"options\['duration'\]"),
        ({"duration": -1.0}, r"options\['duration'\]"),
        ({"target": am.start_hand_position() + 0.001}, r"options\['target'\]"),
        ({"speed": 1.0}, "options may hold"),
    ],
)
def test_bad_reset_options_raise_value_error(options, name):
    env = ArmReachEnv()
    with pytest.raises(ValueError, match=name):
        env.reset(options=options)


# --------------------------------------------------------------------------------------------
# Jerk measurement
# --------------------------------------------------------------------------------------------


def _replayed_step_costs(env: ArmReachEnv, actions: np.ndarray) -> np.ndarray:
    """Per-control-step jerk cost from an independent MuJoCo replay of the same commands.

    The arm26 model (no added sensors), stepped one physics step at a time; after each step
    mj_forward gives the post-step state's qacc and the closed-form hand acceleration
    J qdd + dJ/dt qd (envs.arm_model) gives a_i; cost = sum |a_{i+1} - a_i|^2 / h.
    """
    model = am.load_model(timestep=env.config.physics_step)
    data = mujoco.MjData(model)
    data.qpos[:] = am.start_angles()
    mujoco.mj_forward(model, data)
    previous = am.hand_acceleration(data.qpos, data.qvel, data.qacc)
    costs = []
    for action in actions:
        data.ctrl[:] = action
        cost = 0.0
        for _ in range(env.config.substeps):
            mujoco.mj_step(model, data)
            mujoco.mj_forward(model, data)
            acc = am.hand_acceleration(data.qpos, data.qvel, data.qacc)
            cost += float(np.sum((acc - previous) ** 2)) / model.opt.timestep
            previous = acc
        costs.append(cost)
    return np.array(costs)


def test_jerk_is_measured_from_post_step_states_at_every_physics_step():
    env = ArmReachEnv()
    env.reset(seed=0)
    actions = np.random.default_rng(5).uniform(-0.3, 0.3, (30, 2))
    measured = [env.step(a)[4]["jerk_cost"] for a in actions]
    np.testing.assert_allclose(measured, _replayed_step_costs(env, actions), rtol=1e-9)
    # A control-step difference of accelerations would see much less of the jerk (the
    # filter's response to a new command is mostly inside the step).
    traj = env._trajectory_arrays()
    coarse = np.sum(np.diff(traj["acc"], axis=0) ** 2, axis=1) / env.config.control_step
    assert np.all(coarse[1:] < np.asarray(measured)[1:])


@pytest.mark.parametrize("step", [0.002, 0.001, 0.0005])
def test_measured_jerk_cost_of_an_imposed_minimum_jerk_reach(step):
    """A known smooth hand motion: the minimum-jerk reach imposed by inverse dynamics.

    The command is refreshed every physics step (control step = physics step h) so that the
    filter lands exactly on the planned activation at every step; the hand then follows the
    straight minimum-jerk path up to O(h^2), and the measured cost tends to 720 A^2/D^5
    (docs/science.md#the-cost-720-a2d5: 230.4 m^2/s^5 for 0.1 m in 0.5 s) at second order in h.
    """
    cost = _imposed_reach_cost(step)
    optimum = float(min_jerk_cost(AMPLITUDE, REACH_DURATION))
    assert optimum == pytest.approx(230.4)
    relative = cost / optimum - 1
    assert abs(relative) < 25 * step**2  # measured -7.9e-5 at 2 ms: 19.8 h^2


def test_measured_jerk_cost_converges_at_second_order():
    errors = [_imposed_reach_cost(h) / 230.4 - 1 for h in (0.002, 0.001, 0.0005)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    np.testing.assert_allclose(ratios, 4.0, rtol=0.05)  # measured 4.00 and 4.00


def _imposed_reach_cost(step: float) -> float:
    env = ArmReachEnv(control_step=step, physics_step=step)
    target = am.centre_out_targets()[0]
    env.reset(options={"target": target, "duration": REACH_DURATION})
    steps = round(REACH_DURATION / step)
    t = step * np.arange(steps + 1)
    pos, vel, acc, _ = min_jerk(am.start_hand_position(), target, REACH_DURATION, t)
    q = am.inverse_kinematics(pos)
    qd = am.joint_velocity_from_hand(q, vel)
    qdd = am.joint_acceleration_from_hand(q, qd, acc)
    act = am.inverse_dynamics(q, qd, qdd) / am.max_torque()
    decay = np.exp(-step / am.ACTIVATION_TIME_CONSTANT)
    commands = (act[1:] - decay * act[:-1]) / (1 - decay)
    for command in commands:
        _, _, terminated, _, info = env.step(command)
    assert terminated
    assert info["metrics"]["endpoint_error"] < 1e-4
    return info["metrics"]["jerk_cost"]


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"control_step": 0.002}, {"perturbation": True}, {"target_jump": True}],
    ids=["default", "one-physics-step", "perturbed", "jump"],
)
def test_fast_stepping_changes_no_result(kwargs):
    """One mj_RungeKutta + one mj_step(n - 1) + the sensor history = n plain mj_step calls."""
    runs = []
    for fast in (True, False):
        env = ArmReachEnv(**kwargs)
        # The fast path applies to this MuJoCo and model.
        assert type(env._stepper) is arm_physics.FastStepper
        if not fast:
            plain = arm_physics.Stepper(mujoco, env.model, env.data, env.config.substeps)
            env._advance = plain.advance
        rng = np.random.default_rng(4)
        runs.append([r for s in range(4) for r in _random_episode(env, s, rng)])
    for (obs_a, rew_a, info_a), (obs_b, rew_b, info_b) in zip(*runs):
        np.testing.assert_array_equal(obs_a, obs_b)
        assert rew_a == rew_b
        if info_a is not None:
            assert info_a["jerk_cost"] == info_b["jerk_cost"]


def test_constraint_switching_changes_no_result():
    """The solver is skipped away from the joint limits; random actions hit them often."""
    runs = []
    for toggle in (True, False):
        env = ArmReachEnv()
        env._toggle_constraints = toggle
        rng = np.random.default_rng(11)
        runs.append([r for s in range(6) for r in _random_episode(env, s, rng)])
    for (obs_a, rew_a, _), (obs_b, rew_b, _) in zip(*runs):
        np.testing.assert_array_equal(obs_a, obs_b)
        assert rew_a == rew_b
    at_limit = [
        np.any(
            (decode_observation(env.config, o).joint_angle[0] < am.joint_limits()[:, 0])
            | (decode_observation(env.config, o).joint_angle[0] > am.joint_limits()[:, 1])
        )
        for o, _, _ in runs[0]
    ]
    assert any(at_limit)  # the comparison covered steps with active limits


# --------------------------------------------------------------------------------------------
# Variants
# --------------------------------------------------------------------------------------------


def test_target_jump_happens_once_in_the_window():
    env = gym.make("MinJerk/ArmReach-TargetJump-v0").unwrapped
    config = env.config
    for seed in range(10):
        _, info = env.reset(seed=seed)
        start, target = info["start"], info["target"]
        jumped = []
        for k in range(1, 51):
            obs, _, terminated, _, step_info = env.step(np.zeros(2))
            if step_info["target_jumped"]:
                jumped.append(k)
                new_target = am.forward_kinematics(decode_observation(config, obs).joint_angle[0])
                new_target = new_target - decode_observation(config, obs).hand_error[0]
                np.testing.assert_allclose(env.data.mocap_pos[0, :2], new_target, atol=1e-6)
        assert len(jumped) == 1
        assert 0.1 * 50 - 1e-9 <= jumped[0] <= 0.4 * 50 + 1e-9
        metrics = step_info["metrics"]
        assert metrics["jump_time"] == pytest.approx(jumped[0] * 0.01)
        # The start-target vector rotated by 30-90 deg: same length, angle in range.
        moved = new_target - start
        assert np.linalg.norm(moved) == pytest.approx(AMPLITUDE, rel=1e-5)
        cosine = np.dot(moved, target - start) / AMPLITUDE**2
        assert np.cos(np.deg2rad(90)) - 1e-5 <= cosine <= np.cos(np.deg2rad(30)) + 1e-5


def test_perturbation_is_a_force_pulse_on_the_hand():
    env = gym.make("MinJerk/ArmReach-Perturbed-v0").unwrapped
    forearm = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, "forearm")
    for seed in range(5):
        _, info = env.reset(seed=seed)
        reach = info["target"] - info["start"]
        forces = []
        for _ in range(50):
            _, _, _, _, step_info = env.step(np.zeros(2))
            wrench = env.data.xfrc_applied[forearm].copy()
            forces.append(wrench[:3])
            if np.any(wrench):
                # The wrench on the forearm's centre of mass equals the force at the hand:
                # its generalised force is J_hand^T F.
                data = mujoco.MjData(env.model)
                data.qpos[:] = env.data.qpos
                data.xfrc_applied[forearm] = wrench
                mujoco.mj_forward(env.model, data)
                expected = am.hand_jacobian(data.qpos).T @ wrench[:2]
                np.testing.assert_allclose(data.qfrc_smooth, expected, rtol=1e-9, atol=1e-12)
        forces = np.array(forces)
        magnitude = np.linalg.norm(forces, axis=1)
        active = np.flatnonzero(magnitude > 0)
        assert magnitude.max() == pytest.approx(4.0)  # N, the hold of the trapezoid
        assert 0.05 <= (active[-1] - active[0] + 1) * 0.01 <= 0.08  # 70 ms in all
        np.testing.assert_allclose(forces[active, :2] @ reach, 0.0, atol=1e-9)  # perpendicular
        time = step_info["metrics"]["perturbation_time"]
        assert 0.1 * REACH_DURATION - 1e-9 <= time <= 0.5 * REACH_DURATION + 1e-9
        assert forces[-1].any() == False  # noqa: E712  (the pulse is over at the end)


def test_perturbation_shapes_follow_the_config():
    env = ArmReachEnv(perturbation=True, perturbation_force=2.0, perturbation_hold=0.0)
    assert env.config.perturbation.duration == pytest.approx(0.04)
    assert env.config.perturbation.force_at(0.02) == pytest.approx(2.0)
    assert env.config.perturbation.force_at(0.01) == pytest.approx(1.0)
    assert env.config.perturbation.force_at(0.05) == 0.0


# --------------------------------------------------------------------------------------------
# Sim safety
# --------------------------------------------------------------------------------------------


def _corrupt_velocity(env, value):
    env.data.qvel[:] = value


def _huge_push(env, value):
    forearm = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, "forearm")
    env.data.xfrc_applied[forearm, :2] = value


@pytest.mark.parametrize(
    "corrupt, value",
    [
        (_corrupt_velocity, np.nan),  # MuJoCo warns and resets the state
        (_corrupt_velocity, 1e12),  # huge: MuJoCo's own reset
        (_corrupt_velocity, 2 * JOINT_SPEED_LIMIT),  # beyond the joint speed limit
        (_huge_push, 1e6),  # joint-limit blow-up
    ],
)
def test_unstable_simulation_truncates_with_finite_observation(corrupt, value, capfd):
    env = ArmReachEnv()
    env.reset(seed=0)
    env.step(np.zeros(2))
    corrupt(env, value)
    obs, reward, terminated, truncated, info = env.step(np.zeros(2))
    assert truncated and not terminated
    assert info["unstable"] is True
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    assert math.isfinite(reward)
    assert reward == info["reward_jerk"] + info["reward_terminal"] + info["reward_progress"]
    assert info["metrics"]["unstable"] == 1.0
    assert math.isfinite(info["metrics"]["jerk_cost"])
    capfd.readouterr()  # MuJoCo prints its warning to stderr
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=1)  # and the environment is usable again
    assert not env.step(np.zeros(2))[4]["unstable"]


def test_full_torque_stays_stable():
    """Bang-bang commands drive the arm hard into its joint limits: still no instability."""
    env = ArmReachEnv(duration_range=(3.0, 3.0))
    env.reset(seed=0)
    for k in range(300):
        sign = 1.0 if (k // 20) % 2 == 0 else -1.0
        obs, _, terminated, truncated, info = env.step(np.array([sign, -sign]))
        assert not truncated, f"unstable at step {k}"
    assert terminated
    assert np.abs(decode_observation(env.config, obs).hand_acceleration).max() < (
        HAND_ACCELERATION_LIMIT
    )


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ARM_IDS)
def test_random_actions_never_produce_nonfinite_values(env_id):
    env = gym.make(env_id)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    worst = 0.0
    for _ in range(100_000):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and math.isfinite(reward)
        worst = max(worst, abs(reward))
        if terminated or truncated:
            assert not info["unstable"]
            obs, _ = env.reset()
    assert env.observation_space.contains(obs)


# --------------------------------------------------------------------------------------------
# Arguments
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"control_step": 0.0}, "control_step"),
        ({"control_step": -0.01}, "control_step"),
        ({"physics_step": 0.0}, "physics_step"),
        ({"physics_step": -0.002}, "physics_step"),
        ({"physics_step": 0.003}, "physics_step"),  # does not divide the control step
        ({"physics_step": 0.02}, "physics_step"),  # longer than the control step
        ({"duration_range": (0.0, 0.5)}, "duration_range"),
        ({"duration_range": (0.5, -0.5)}, "duration_range"),
        ({"duration_range": (0.505, 0.505)}, "duration_range"),
        ({"duration_range": (0.5, 20.0)}, "duration_range"),
        ({"hold_duration": -0.1}, "hold_duration"),
        ({"target_distance": 0.0}, "target_distance"),
        ({"target_distance": -0.1}, "target_distance"),
        ({"target_distance": 0.3}, "target_distance"),  # unreachable
        ({"target_count": 0}, "target_count"),
        ({"random_targets": True, "amplitude_range": (0.05, 0.4)}, "amplitude_range"),
        ({"random_targets": True, "amplitude_range": (0.0, 0.1)}, "amplitude_range"),
        ({"cost_weight": -1.0}, "cost_weight"),
        ({"terminal_weight": -1.0}, "terminal_weight"),
        ({"progress_weight": -0.5}, "progress_weight"),
        ({"position_tolerance": -0.001}, "position_tolerance"),
        ({"target_jump": True, "jump_window": (0.5, 0.2)}, "jump_window"),
        ({"target_jump": True, "jump_angle_range_deg": (30.0, 200.0)}, "jump_angle_range_deg"),
        ({"perturbation": True, "perturbation_force": 0.0}, "perturbation_force"),
        ({"perturbation": True, "perturbation_ramp": -0.01}, "perturbation_ramp"),
        ({"perturbation": True, "perturbation_window": (0.1, 0.95)}, "perturbation_window"),
        # a variant's parameters are checked with the variant off too
        ({"jump_window": (0.5, 0.2)}, "jump_window"),
        ({"jump_angle_range_deg": (-10.0, 90.0)}, "jump_angle_range_deg"),
        ({"perturbation_force": float("inf")}, "perturbation_force"),
        ({"perturbation_ramp": 0.0}, "perturbation_ramp"),
        ({"render_mode": "ansi"}, "render_mode"),
        ({"width": 0}, "width"),
        ({"height": 10_000}, "height"),
    ],
)
def test_bad_arguments_raise_value_error_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ArmReachEnv(**kwargs)


def test_unknown_argument_is_a_type_error():
    with pytest.raises(TypeError):
        ArmReachEnv(speed=1.0)
    with pytest.raises(TypeError):
        gym.make("MinJerk/ArmReach-v0", not_an_argument=True)


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------


def _render_or_skip(env):
    try:
        return env.render()
    except RuntimeError as error:
        if "OpenGL" in str(error) or "renderer" in str(error):
            pytest.skip(f"no headless OpenGL backend on this machine: {error}")
        raise


def test_rgb_array_frame_shows_the_hand_path():
    env = gym.make("MinJerk/ArmReach-v0", render_mode="rgb_array")
    env.reset(seed=2)
    first = _render_or_skip(env)
    assert first.shape == (480, 640, 3) and first.dtype == np.uint8
    for _ in range(25):
        env.step(np.array([0.3, 0.2]))
    frame = env.render()
    assert frame.shape == (480, 640, 3)
    changed = np.any(frame != first, axis=-1)
    assert changed.mean() > 0.001  # the arm moved and the path is drawn
    blue = (frame[..., 2] > 150) & (frame[..., 0] < 80)  # the path's colour
    assert blue.sum() > 20
    env.close()
    small = ArmReachEnv(render_mode="rgb_array", width=320, height=240)
    small.reset(seed=0)
    assert _render_or_skip(small).shape == (240, 320, 3)
    small.close()


def test_render_without_mode_warns_and_returns_none():
    env = ArmReachEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_record_video(tmp_path):
    pytest.importorskip(
        "moviepy", reason="RecordVideo needs moviepy: pip install 'minjerk-bench[video]'"
    )
    from gymnasium.wrappers import RecordVideo

    env = gym.make("MinJerk/ArmReach-v0", render_mode="rgb_array")
    try:
        env.unwrapped.reset(seed=0)
        _render_or_skip(env.unwrapped)
    finally:
        pass
    folder = tmp_path / "videos"
    env = RecordVideo(env, str(folder), episode_trigger=lambda episode: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(np.array([0.2, 0.1]))
        done = terminated or truncated
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_human_mode_needs_a_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = ArmReachEnv(render_mode="human")
    with pytest.raises(RuntimeError, match="display"):
        env.reset(seed=0)


def test_renders_headless_when_mujoco_was_imported_first():
    """MuJoCo imported before the env (no MUJOCO_GL, so GLFW): the frame comes from EGL/OSMesa."""
    import os
    import subprocess
    import sys

    code = (
        "import mujoco, numpy as np\n"
        "from envs.arm_reach import ArmReachEnv\n"
        "env = ArmReachEnv(render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "try:\n"
        "    frame = env.render()\n"
        "except RuntimeError as error:\n"
        "    print('NO-GL', error)\n"
        "else:\n"
        "    print(frame.shape, frame.dtype)\n"
    )
    environment = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    environment.pop("PYOPENGL_PLATFORM", None)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=environment, timeout=120
    )
    assert out.returncode == 0, out.stderr
    if out.stdout.startswith("NO-GL"):
        pytest.skip(f"no headless OpenGL backend on this machine: {out.stdout}")
    assert out.stdout.strip() == "(480, 640, 3) uint8"
