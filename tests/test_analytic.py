"""Oracles for the analytic core (docs/science.md, and Hogan's example there).

Tolerances: exact rational algebra evaluated in float64 is checked to ~1e-12 relative (a few
hundred ulps of the largest term); quadrature with scipy's adaptive quad to 1e-9 relative.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from envs.analytic import (
    QuinticPlan,
    cost_constant,
    discrete_min_derivative_cost,
    discrete_min_jerk_cost,
    min_derivative,
    min_jerk,
    min_jerk_cost,
    peak_to_mean_speed_ratio,
    quintic_to_rest,
)

EXACT = 1e-12  # float64 evaluation of exact polynomial identities
QUADRATURE = 1e-9  # scipy quad on smooth polynomials

# Hogan's example: 0 -> 10 cm in 0.5 s (x in cm).
SEED_START, SEED_GOAL, SEED_DURATION = 0.0, 10.0, 0.5


def test_seed_coefficients_800_2400_1920():
    plan = quintic_to_rest(SEED_START, 0.0, 0.0, SEED_GOAL, SEED_DURATION)
    # The plan is in tau = t/D; the a_k of Hogan's example multiply t^k, so divide by D^k.
    per_second = plan.coefficients.ravel() / SEED_DURATION ** np.arange(6)
    np.testing.assert_allclose(per_second, [0, 0, 0, 800, -2400, 1920], rtol=EXACT, atol=EXACT)


def test_min_jerk_is_the_seed_polynomial():
    t = np.linspace(0, SEED_DURATION, 101)
    pos, vel, acc, jerk = min_jerk(SEED_START, SEED_GOAL, SEED_DURATION, t)
    np.testing.assert_allclose(pos, 800 * t**3 - 2400 * t**4 + 1920 * t**5, atol=1e-11)
    np.testing.assert_allclose(vel, 2400 * t**2 - 9600 * t**3 + 9600 * t**4, atol=1e-10)
    np.testing.assert_allclose(acc, 4800 * t - 28800 * t**2 + 38400 * t**3, atol=1e-9)
    np.testing.assert_allclose(jerk, 4800 - 57600 * t + 115200 * t**2, atol=1e-8)


@pytest.mark.parametrize("order", [2, 3, 4, 5, 6])
def test_boundary_conditions_rest_to_rest(order):
    start, goal, duration = np.array([0.1, -0.2]), np.array([0.4, 0.3]), 0.7
    at_ends = min_derivative(order, start, goal, duration, np.array([0.0, duration]))
    np.testing.assert_allclose(at_ends[0][0], start, atol=EXACT)
    np.testing.assert_allclose(at_ends[0][1], goal, atol=EXACT)
    for k in range(1, order):  # derivatives 1..n-1 vanish at both ends
        np.testing.assert_allclose(at_ends[k], 0.0, atol=1e-9 * duration**-k)


def test_rest_outside_the_movement():
    t = np.array([-1.0, -1e-9, 0.5 + 1e-9, 3.0])
    pos, vel, acc, jerk = min_jerk(0.0, 0.1, 0.5, t)
    np.testing.assert_array_equal(pos, [0, 0, 0.1, 0.1])
    for derivative in (vel, acc, jerk):
        np.testing.assert_array_equal(derivative, 0.0)


def test_peak_speed_and_acceleration_and_jerk_values():
    amplitude, duration = 0.1, 0.5
    s_peak_acc = (3 - np.sqrt(3)) / 6
    t = np.array([0.0, s_peak_acc * duration, duration / 2, duration])
    _, vel, acc, jerk = min_jerk(0.0, amplitude, duration, t)
    assert vel[2] == pytest.approx(1.875 * amplitude / duration, rel=EXACT)
    assert acc[1] == pytest.approx(10 / np.sqrt(3) * amplitude / duration**2, rel=EXACT)
    np.testing.assert_allclose(
        jerk[[0, 2, 3]] / (amplitude / duration**3), [60, -30, 60], rtol=EXACT
    )
    fine = np.linspace(0, duration, 20001)
    assert min_jerk(0.0, amplitude, duration, fine)[1].max() == pytest.approx(vel[2], rel=EXACT)


@pytest.mark.parametrize("amplitude,duration", [(0.1, 0.5), (0.3, 1.0), (0.05, 0.4)])
def test_jerk_cost_by_quadrature(amplitude, duration):
    def jerk_squared(t):
        return float(min_jerk(0.0, amplitude, duration, np.array(t))[3]) ** 2

    measured, _ = quad(jerk_squared, 0.0, duration, epsabs=0, epsrel=1e-12)
    assert measured == pytest.approx(float(min_jerk_cost(amplitude, duration)), rel=QUADRATURE)


def test_seed_example_cost_230_4():
    assert float(min_jerk_cost(0.10, 0.5)) == pytest.approx(230.4, rel=EXACT)


@pytest.mark.parametrize(
    "order,ratio,constant",
    [
        (2, Fraction(3, 2), 12),
        (3, Fraction(15, 8), 720),
        (4, Fraction(35, 16), 100800),
        (5, Fraction(315, 128), 25401600),
        (6, Fraction(693, 256), 10059033600),
    ],
)
def test_ratio_and_cost_constant_exact(order, ratio, constant):
    assert peak_to_mean_speed_ratio(order, exact=True) == ratio
    assert cost_constant(order) == constant
    # And the trajectory agrees: peak speed / mean speed, cost by quadrature.
    amplitude, duration = 0.2, 0.8
    peak = min_derivative(order, 0.0, amplitude, duration, np.array([duration / 2]))[1][0]
    assert peak / (amplitude / duration) == pytest.approx(float(ratio), rel=EXACT)

    def nth_squared(t):
        return float(min_derivative(order, 0.0, amplitude, duration, np.array(t))[order]) ** 2

    measured, _ = quad(nth_squared, 0.0, duration, epsabs=0, epsrel=1e-12, limit=200)
    assert measured == pytest.approx(
        constant * amplitude**2 / duration ** (2 * order - 1), rel=QUADRATURE
    )


def test_n_d_path_is_a_straight_line():
    start, goal = np.array([0.1, -0.2, 0.05]), np.array([-0.3, 0.25, 0.2])
    pos = min_jerk(start, goal, 0.6, np.linspace(0, 0.6, 301))[0]
    direction = (goal - start) / np.linalg.norm(goal - start)
    offsets = pos - start
    perpendicular = offsets - np.outer(offsets @ direction, direction)
    assert np.abs(perpendicular).max() < 1e-15 * 10
    along = offsets @ direction
    assert np.all(np.diff(along) >= 0)  # monotone progress along the line


def test_batches_broadcast():
    starts = np.zeros((4, 2))
    goals = np.arange(8.0).reshape(4, 2)
    durations = np.array([[0.4], [0.5], [0.6], [0.7]])
    t = np.linspace(0, 1, 11)
    pos, vel, acc, jerk = min_jerk(starts, goals, durations, t)
    assert pos.shape == jerk.shape == (11, 4, 2)
    for b in range(4):
        single = min_jerk(starts[b], goals[b], durations[b, 0], t)
        for batched, one in zip((pos, vel, acc, jerk), single):
            np.testing.assert_allclose(batched[:, b], one, rtol=EXACT, atol=EXACT)


@pytest.mark.parametrize("steps,ratio", [(25, 1.008054), (50, 1.002003), (100, 1.000500)])
def test_discrete_limit_published_ratios(steps, ratio):
    exact = float(discrete_min_jerk_cost(1.0, 1.0, steps) / min_jerk_cost(1.0, 1.0))
    assert exact == pytest.approx(ratio, abs=5e-7)  # the table is rounded to 6 decimals


@pytest.mark.parametrize("steps", [3, 4, 10, 50, 200])
def test_discrete_cost_closed_form_matches_gramian(steps):
    # Two derivations: the N^4/((N^2-1)(N^2-4)) formula and the reachability Gramian.
    closed = float(discrete_min_jerk_cost(0.1, 0.5, steps))
    gramian = float(discrete_min_derivative_cost(3, 0.1, 0.5, steps))
    assert gramian == pytest.approx(closed, rel=1e-10)


@pytest.mark.parametrize("order", [2, 3, 4, 5])
def test_discrete_cost_tends_to_continuous_from_above(order):
    continuous = cost_constant(order)
    previous = np.inf
    for steps in (order + 1, 20, 80, 320):
        value = float(discrete_min_derivative_cost(order, 1.0, 1.0, steps))
        assert continuous < value < previous
        previous = value
    assert previous / continuous - 1 < 0.05


@settings(max_examples=200, deadline=None)
@given(
    x0=st.floats(-1, 1),
    v0=st.floats(-5, 5),
    a0=st.floats(-50, 50),
    goal=st.floats(-1, 1),
    duration=st.floats(0.05, 2.0),
)
def test_quintic_to_rest_meets_all_six_boundary_conditions(x0, v0, a0, goal, duration):
    plan = quintic_to_rest(x0, v0, a0, goal, duration)
    pos, vel, acc, _ = plan.evaluate(np.array([0.0, duration]))
    scale = abs(x0) + abs(goal) + abs(v0) * duration + abs(a0) * duration**2 + 1.0
    tol = 1e-12 * scale
    assert pos[0] == pytest.approx(x0, abs=tol)
    assert vel[0] == pytest.approx(v0, abs=tol / duration)
    assert acc[0] == pytest.approx(a0, abs=tol / duration**2)
    assert pos[1] == pytest.approx(goal, abs=tol)
    assert vel[1] == pytest.approx(0.0, abs=tol / duration)
    assert acc[1] == pytest.approx(0.0, abs=tol / duration**2)


def test_quintic_from_rest_is_min_jerk():
    t = np.linspace(0, 0.5, 51)
    plan = quintic_to_rest(np.zeros(2), np.zeros(2), np.zeros(2), np.array([0.1, -0.05]), 0.5)
    assert isinstance(plan, QuinticPlan)
    for ours, reference in zip(
        plan.evaluate(t), min_jerk(np.zeros(2), np.array([0.1, -0.05]), 0.5, t)
    ):
        np.testing.assert_allclose(ours, reference, rtol=1e-12, atol=1e-12)


# ---- bad input -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: min_jerk(0, 1, 0.0, [0.1]), "duration must be > 0"),
        (lambda: min_jerk(0, 1, -1.0, [0.1]), "duration must be > 0"),
        (lambda: min_jerk(0, np.nan, 0.5, [0.1]), "goal must be finite"),
        (lambda: min_jerk(np.inf, 1, 0.5, [0.1]), "start must be finite"),
        (lambda: min_jerk(0, 1, 0.5, [np.nan]), "t must be finite"),
        (
            lambda: min_jerk(np.zeros(2), np.zeros(3), 0.5, [0.1]),
            "start and goal must have the same shape",
        ),
        (lambda: min_derivative(1, 0, 1, 0.5, [0.1]), r"order must be an integer in 2\.\.6"),
        (lambda: min_derivative(7, 0, 1, 0.5, [0.1]), r"order must be an integer in 2\.\.6"),
        (lambda: peak_to_mean_speed_ratio(0), r"order must be an integer in 2\.\.6"),
        (lambda: cost_constant(2.5), r"order must be an integer in 2\.\.6"),
        (lambda: discrete_min_jerk_cost(0.1, 0.5, 2), r"steps must be an integer >= 3"),
        (lambda: discrete_min_jerk_cost(0.1, 0.0, 50), "duration must be > 0"),
        (lambda: min_jerk_cost(0.1, -0.5), "duration must be > 0"),
        (lambda: min_jerk_cost(np.nan, 0.5), "amplitude must be finite"),
        (lambda: quintic_to_rest(0, 0, 0, 1, 0), "duration must be > 0"),
        (lambda: quintic_to_rest(0, np.inf, 0, 1, 1), "v0 must be finite"),
    ],
)
def test_bad_input_names_the_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()
