"""Oracles for the competing cost hypotheses (envs.hypotheses, docs/hypotheses.md).

Tolerances: exact linear algebra in float64 to 1e-10 relative; the torque-change optimum is a
stationary point to OPTIMALITY (the cosine between the cost's residual and the directions the
constraints allow, with a central-difference Jacobian accurate to about 1e-10); the point mass
reaches the discrete minimum-jerk plan to 1e-6 of the amplitude; the Monte Carlo of 2000
episodes is held to 3 of its own standard deviations (about 3.1% of V, computed in closed
form), 20000 episodes to 5%.
"""

from __future__ import annotations

import numpy as np
import pytest

from envs import arm_model as am
from envs import hypotheses as hy
from envs.analytic import discrete_min_jerk_cost, min_jerk, peak_to_mean_speed_ratio
from envs.arm_config import DURATION, ArmReachConfig

EXACT = 1e-10
OPTIMALITY = 1e-7
A, D, N = 0.1, 0.5, 50

CONFIG = ArmReachConfig()
START_ANGLES = np.asarray(CONFIG.start_angles)
TARGETS = CONFIG.centre_out_targets()


# --- the cost and the grid ------------------------------------------------------------------


def test_torque_change_cost_of_a_ramp():
    # tau = (c1 t, c2 t) sampled every h over T: the integral of |tau'|^2 is (c1^2 + c2^2) T.
    h, t = 0.01, 0.01 * np.arange(51)
    torques = np.stack([3.0 * t, -2.0 * t], -1)
    assert hy.torque_change_cost(torques, h) == pytest.approx(13.0 * 0.5, rel=EXACT)
    batch = np.stack([torques, 2 * torques])
    np.testing.assert_allclose(hy.torque_change_cost(batch, h), [6.5, 26.0], rtol=EXACT)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: hy.torque_change_cost(np.zeros((1, 2)), 0.01), "torques"),
        (lambda: hy.torque_change_cost(np.zeros((3, 2)), 0.0), "step"),
        (lambda: hy.discrete_min_jerk_plan(0.0, 0.1, 0.5, 2), "steps"),
        (lambda: hy.discrete_min_jerk_plan(0.0, 0.1, -0.5, 50), "duration"),
        (lambda: hy.point_torque_change_optimum(0.0, 0.1, 0.5, 50, mass=0.0), "mass"),
        (lambda: hy.point_torque_change_optimum(0.0, 0.0, 0.5, 50), "goal"),
        (lambda: hy.arm_torque_change_optimum(START_ANGLES, [2.0, 0.0]), "hand"),
        (lambda: hy.arm_torque_change_optimum([1.0], TARGETS[0]), "start_angles"),
        (lambda: hy.min_variance_optimum(0.0, 0.1, 0.5, 50, -1, 0.1), "hold_steps"),
        (lambda: hy.min_variance_optimum(0.0, 0.1, 0.5, 50, 10, 0.0), "noise"),
        (lambda: hy.min_variance_optimum(0.0, 0.1, 0.5, 50, 10, 0.1, order=7), "order"),
        (lambda: hy.path_curvature(np.zeros((5, 2))), "path"),
        (lambda: hy.peak_to_mean_speed(np.ones((5, 2)), 0.5, 0.0), "amplitude"),
    ],
)
def test_bad_input_names_the_parameter(call, name):
    with pytest.raises(ValueError, match=name):
        call()


def test_discrete_min_jerk_plan_lands_at_rest_with_the_discrete_cost():
    start, goal = np.array([0.1, -0.2]), np.array([0.16, -0.12])
    jerk = hy.discrete_min_jerk_plan(start, goal, D, N)
    states = hy.hand_states(start, jerk, D / N)
    np.testing.assert_allclose(states[:, -1], [goal, [0, 0], [0, 0]], atol=1e-14)
    amplitude = np.linalg.norm(goal - start)
    cost = np.sum(jerk**2) * D / N
    assert cost == pytest.approx(discrete_min_jerk_cost(amplitude, D, N), rel=EXACT)


# --- minimum torque change ------------------------------------------------------------------


def test_point_mass_torque_change_optimum_is_the_minimum_jerk_plan():
    mass = 1.5
    plan = hy.discrete_min_jerk_plan(0.0, A, D, N)
    rng = np.random.default_rng(0)
    initial = plan + 10.0 * A / D**3 * rng.standard_normal(plan.shape)  # far from it
    optimum = hy.point_torque_change_optimum(0.0, A, D, N, mass=mass, initial=initial)
    expected = hy.hand_states(0.0, plan, D / N)
    assert np.abs(optimum.hand[0] - expected[0]).max() <= 1e-6 * A
    assert optimum.optimality <= OPTIMALITY
    # torque change = mass x jerk: m^2 times the discrete jerk cost
    assert optimum.cost == pytest.approx(mass**2 * discrete_min_jerk_cost(A, D, N), rel=1e-9)
    # the discrete plan is within 2e-4 A of the quintic sampled at the knots
    quintic = min_jerk(0.0, A, D, optimum.time)[0]
    assert np.abs(optimum.hand[0, :, 0] - quintic).max() <= 2e-4 * A


@pytest.fixture(scope="module")
def centre_out():
    return [hy.arm_torque_change_optimum(START_ANGLES, target, DURATION, N) for target in TARGETS]


@pytest.mark.parametrize("index", range(len(TARGETS)))
def test_arm_torque_change_optimum_beats_the_minimum_jerk_plan(centre_out, index):
    optimum = centre_out[index]
    assert optimum.optimality <= OPTIMALITY
    # starts and ends at rest on the target
    np.testing.assert_allclose(optimum.hand[0, 0], am.forward_kinematics(START_ANGLES), atol=1e-12)
    np.testing.assert_allclose(optimum.hand[0, -1], TARGETS[index], atol=1e-12)
    np.testing.assert_allclose(optimum.hand[1:, [0, -1]], 0.0, atol=1e-10)
    # the minimum-jerk hand path is straight; the torque-change optimum curves and costs less
    plan = hy.discrete_min_jerk_plan(optimum.hand[0, 0], TARGETS[index], DURATION, N)
    straight = hy.hand_states(optimum.hand[0, 0], plan, DURATION / N)
    assert hy.path_curvature(straight[0]) <= 1e-12
    _, torques = hy.arm_hand_torques(straight)
    reference = hy.torque_change_cost(torques, DURATION / N)
    assert optimum.reference_cost == pytest.approx(reference, rel=EXACT)
    curvature = hy.path_curvature(optimum.hand[0])
    assert 0.005 <= curvature <= 0.05
    assert optimum.cost <= reference * (1 - 1e-3)
    # the speed profile stays close to the minimum-jerk one
    r = hy.peak_to_mean_speed(optimum.hand[1], DURATION, CONFIG.target_distance)
    assert abs(r - 15 / 8) <= 0.03


def test_arm_torques_match_the_min_jerk_agents_pipeline():
    # arm_hand_torques on the quintic is the feed-forward torque of the arm's min_jerk plan
    start = am.forward_kinematics(START_ANGLES)
    t = DURATION / N * np.arange(N + 1)
    hand = np.stack(min_jerk(start, TARGETS[2], DURATION, t)[:3])
    joints, torques = hy.arm_hand_torques(hand)
    np.testing.assert_allclose(am.forward_kinematics(joints[0]), hand[0], atol=1e-14)
    expected = am.inverse_dynamics(joints[0], joints[1], joints[2])
    np.testing.assert_allclose(torques, expected, rtol=EXACT, atol=1e-14)


# --- minimum endpoint variance --------------------------------------------------------------


def test_variance_weights_closed_form():
    # Order 2, end only: the position at N from a unit command over step j is
    # h^2 / 2 + h (N - 1 - j) h = h^2 (N - j - 1/2).
    h = D / N
    weights = hy.variance_weights(2, h, N, 0)
    j = np.arange(N)
    np.testing.assert_allclose(weights, (h**2 * (N - j - 0.5)) ** 2, rtol=EXACT)


@pytest.mark.parametrize("hold", [0, 10, N])
def test_closed_form_is_the_numerical_qp(hold):
    optimum = hy.min_variance_optimum(0.0, A, D, N, hold, 0.1)
    qp = hy.min_variance_qp(0.0, A, D, N, hold, 0.1)
    scale = np.abs(optimum.command).max()
    assert np.abs(qp.command - optimum.command).max() <= 1e-8 * scale
    assert qp.variance == pytest.approx(optimum.variance, rel=1e-8)
    # the mean lands at rest on the target and stays there through the hold
    np.testing.assert_allclose(optimum.states[0, N:, 0], A, rtol=1e-12)
    np.testing.assert_allclose(optimum.states[1:, N:], 0.0, atol=1e-12)


def test_variance_closed_form_in_two_dimensions_is_the_sum_of_its_axes():
    start, goal = np.array([0.0, 0.0]), np.array([0.06, 0.08])
    both = hy.min_variance_optimum(start, goal, D, N, N, 0.2)
    axes = [hy.min_variance_optimum(0.0, g, D, N, N, 0.2) for g in goal]
    assert both.variance == pytest.approx(sum(a.variance for a in axes), rel=EXACT)
    # the whole-reach variance: k^2 d^T (G W^-1 G^T)^-1 d with |d| = A = 0.1
    line = hy.min_variance_optimum(0.0, 0.1, D, N, N, 0.2)
    assert both.variance == pytest.approx(line.variance, rel=EXACT)


def test_monte_carlo_variance_matches_the_prediction():
    optimum = hy.min_variance_optimum(0.0, A, D, N, N, 0.1)
    error = hy.simulated_variance_error(optimum, 2000)
    assert error <= np.sqrt(2 / 1999) * optimum.variance
    simulated = hy.simulate_variance(optimum, 2000, seed=0)
    assert simulated == hy.simulate_variance(optimum, 2000, seed=0)  # same seed, same result
    assert abs(simulated - optimum.variance) <= 3 * error
    many = hy.simulate_variance(optimum, 20000, seed=0)
    assert abs(many / optimum.variance - 1) <= 0.05


def test_variance_optimum_speed_is_bell_shaped_near_minimum_jerk():
    optimum = hy.min_variance_optimum(0.0, A, D, N, N, 0.1)
    speed = np.abs(optimum.states[1, : N + 1, 0])
    peak = int(np.argmax(speed))
    assert np.all(np.diff(speed[: peak + 1]) > 0) and np.all(np.diff(speed[peak:]) < 0)
    assert speed[0] == 0 and speed[-1] <= 1e-12 * speed[peak]
    r = hy.peak_to_mean_speed(optimum.states[1, : N + 1], D, A)
    # 1.933 at a hold as long as the movement (the peak at 0.62 D); 15/8 for minimum jerk
    assert abs(r - peak_to_mean_speed_ratio(3)) <= 0.1
    # longer holds weigh the steps alike and tend to the minimum-jerk plan
    long = hy.min_variance_optimum(0.0, A, D, N, 20 * N, 0.1)
    plan = hy.hand_states(0.0, hy.discrete_min_jerk_plan(0.0, A, D, N), D / N)
    assert np.abs(long.states[0, : N + 1] - plan[0]).max() <= 0.02 * A
