"""Oracles for the Hoff-Arbib law and its discrete re-planning form.

See docs/science.md#the-hoff-arbib-feedback-law and docs/science.md#in-discrete-time.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from agents.controllers import (
    discrete_min_jerk_plan,
    hoff_arbib_jerk,
    hoff_arbib_system,
    replanning_control,
    replanning_gains,
    replanning_jerk,
)
from envs.analytic import chain_integrator, discrete_min_jerk_cost, min_jerk

AMPLITUDE, DURATION, STEP = 0.1, 0.5, 0.01
STEPS = round(DURATION / STEP)


def test_hoff_arbib_on_the_min_jerk_state_returns_its_jerk():
    t = np.linspace(0, DURATION * 0.99, 200)
    pos, vel, acc, jerk = min_jerk(0.0, AMPLITUDE, DURATION, t)
    law = hoff_arbib_jerk(pos, vel, acc, AMPLITUDE, DURATION - t)
    # Exact algebra; the 60/D^3 gain (~5e8 at D = 5 ms) amplifies round-off of x (~1e-17 m).
    np.testing.assert_allclose(law, jerk, rtol=1e-9, atol=1e-7)


def test_hoff_arbib_system_matrices_are_the_seed_law():
    a_matrix, b_matrix = hoff_arbib_system(np.array([0.5, 0.2]))
    assert a_matrix.shape == (2, 3, 3) and b_matrix.shape == (2, 3, 1)
    q = np.array([0.02, 0.3, -1.0])
    qdot = a_matrix[0] @ q + b_matrix[0, :, 0] * AMPLITUDE
    np.testing.assert_allclose(qdot, [0.3, -1.0, hoff_arbib_jerk(*q, AMPLITUDE, 0.5)], rtol=1e-14)


def test_closed_loop_ode_reproduces_min_jerk():
    # Integrate q' = A(D(t)) q + B x_f from rest with a tight adaptive ODE step; the gains
    # diverge at t_f, so stop just before it (the law is singular at zero time to go).
    t_end = DURATION * (1 - 1e-3)

    def rhs(t, q):
        a_matrix, b_matrix = hoff_arbib_system(DURATION - t)
        return a_matrix @ q + b_matrix[:, 0] * AMPLITUDE

    t_eval = np.linspace(0, t_end, 101)
    solution = solve_ivp(
        rhs, (0, t_end), np.zeros(3), t_eval=t_eval, rtol=1e-11, atol=1e-13, method="DOP853"
    )
    pos, vel, acc, _ = min_jerk(0.0, AMPLITUDE, DURATION, t_eval)
    np.testing.assert_allclose(solution.y[0], pos, atol=1e-9 * AMPLITUDE * 100)
    np.testing.assert_allclose(solution.y[1], vel, atol=1e-7)
    np.testing.assert_allclose(solution.y[2], acc, atol=1e-5)


def _run_replanning(goal_at, steps=STEPS, step=STEP, start=0.0):
    """Simulate the discrete law on the exact jerk chain; goal_at(k) is the goal at step k."""
    phi, gamma = chain_integrator(3, step)
    state = np.array([start, 0.0, 0.0])
    cost = 0.0
    for k in range(steps):
        jerk = float(replanning_jerk(state[0], state[1], state[2], goal_at(k), step, steps - k))
        cost += jerk**2 * step
        state = phi @ state + gamma * jerk
    return state, cost


def test_discrete_controller_cost_equals_discrete_bound_and_lands():
    state, cost = _run_replanning(lambda k: AMPLITUDE)
    bound = float(discrete_min_jerk_cost(AMPLITUDE, DURATION, STEPS))
    assert cost == pytest.approx(bound, rel=1e-10)
    np.testing.assert_allclose(state, [AMPLITUDE, 0, 0], atol=1e-13)


def test_discrete_controller_lands_after_a_mid_movement_goal_change():
    new_goal = -0.07
    state, _ = _run_replanning(lambda k: AMPLITUDE if k < 20 else new_goal)
    np.testing.assert_allclose(state, [new_goal, 0, 0], atol=1e-12)


def test_continuous_gains_in_discrete_time_miss_the_target():
    # The pitfall that the discrete law fixes: the continuous gains with a zero-order hold,
    # after a small error a few steps before the end, overshoot wildly.
    phi, gamma = chain_integrator(3, STEP)
    state = np.array([0.0, 0.0, 0.0])
    for k in range(STEPS):
        if k == STEPS - 5:
            state[0] += 1e-3
        jerk = float(hoff_arbib_jerk(*state, AMPLITUDE, (STEPS - k) * STEP))
        state = phi @ state + gamma * jerk
    continuous_miss = abs(state[0] - AMPLITUDE)

    phi_state = np.array([0.0, 0.0, 0.0])
    for k in range(STEPS):
        if k == STEPS - 5:
            phi_state[0] += 1e-3
        jerk = float(replanning_jerk(*phi_state, AMPLITUDE, STEP, STEPS - k))
        phi_state = phi @ phi_state + gamma * jerk
    assert abs(phi_state[0] - AMPLITUDE) < 1e-12
    assert continuous_miss > 1e-3  # worse than the error it was given


def test_gains_tend_to_hoff_arbib():
    # First-order convergence in h/D: the error of the position gain is about 180/N.
    errors = []
    for steps in (200, 2000, 20000):
        gains = replanning_gains(3, steps)
        np.testing.assert_allclose(gains, [60, 36, 9], atol=200 / steps)
        errors.append(abs(gains[0] - 60))
    assert errors[0] / errors[1] == pytest.approx(10, rel=0.05)
    assert errors[1] / errors[2] == pytest.approx(10, rel=0.05)


def test_open_loop_plan_matches_replanning_and_is_vectorised():
    goals = np.array([[0.1, -0.05], [0.2, 0.3]])
    plan = discrete_min_jerk_plan(np.zeros(2), np.zeros(2), np.zeros(2), goals, STEP, STEPS)
    assert plan.shape == (STEPS, 2, 2)
    first = replanning_jerk(np.zeros(2), np.zeros(2), np.zeros(2), goals, STEP, STEPS)
    np.testing.assert_allclose(plan[0], first, rtol=1e-12)
    single = discrete_min_jerk_plan(0.0, 0.0, 0.0, 0.2, STEP, STEPS)
    np.testing.assert_allclose(plan[:, 1, 0], single, rtol=1e-12)
    cost = (plan[:, 0, 0] ** 2).sum() * STEP
    assert cost == pytest.approx(float(discrete_min_jerk_cost(0.1, DURATION, STEPS)), rel=1e-10)


@pytest.mark.parametrize("order", [2, 3, 4, 5, 6])
def test_replanning_lands_for_every_order(order):
    phi, gamma = chain_integrator(order, STEP)
    state = np.zeros(order)
    state[1] = 0.3  # start moving
    for k in range(STEPS):
        u = float(replanning_control(order, state, AMPLITUDE, STEP, STEPS - k))
        state = phi @ state + gamma * u
    expected = np.zeros(order)
    expected[0] = AMPLITUDE
    np.testing.assert_allclose(state, expected, atol=1e-9)


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: hoff_arbib_jerk(0, 0, 0, 1, 0.0), "time_to_go must be > 0"),
        (lambda: hoff_arbib_jerk(np.nan, 0, 0, 1, 0.5), "x must be finite"),
        (lambda: hoff_arbib_system(-1.0), "time_to_go must be > 0"),
        (lambda: replanning_jerk(0, 0, 0, 1, 0.0, 5), "step must be > 0"),
        (lambda: replanning_jerk(0, 0, 0, 1, 0.01, 0), "steps_left must be an integer >= 1"),
        (lambda: replanning_jerk(0, 0, 0, np.inf, 0.01, 5), "goal must be finite"),
        (lambda: replanning_control(3, np.zeros(2), 1, 0.01, 5), r"state must have shape \(3"),
        (
            lambda: replanning_control(7, np.zeros(7), 1, 0.01, 5),
            r"order must be an integer in 2\.\.6",
        ),
        (lambda: discrete_min_jerk_plan(0, 0, 0, 1, 0.01, 0), "steps must be an integer >= 1"),
    ],
)
def test_bad_input_names_the_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()
