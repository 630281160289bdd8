"""Feedback controllers of the analytic core: Hoff & Arbib's law and its exact discrete form.

Continuous time (Hoff & Arbib 1993, docs/science.md#the-hoff-arbib-feedback-law): with time to
go D = t_f - t,

    jerk = 60/D^3 (x_f - x) - 36/D^2 v - 9/D a,

the initial jerk of the quintic re-planned from the current state to rest at x_f.

Discrete time: a controller that holds its jerk over control steps of length h cannot use the
continuous gains to the end: a small error a few steps before the end yields a huge jerk and a
miss (docs/science.md#in-discrete-time). :func:`replanning_control` instead solves, at every
step, the exact discrete problem (the least sum of u_k^2 h over the remaining steps that lands
exactly at rest on the goal) and applies its first input. Its gains tend to (60, 36, 9) as
h/D -> 0 and it lands on the goal to round-off.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from envs import checks
from envs.analytic import chain_integrator, normalised_reachability

__all__ = [
    "discrete_min_derivative_plan",
    "discrete_min_jerk_plan",
    "hoff_arbib_jerk",
    "hoff_arbib_system",
    "replanning_control",
    "replanning_gains",
    "replanning_jerk",
]


def hoff_arbib_jerk(x, v, a, goal, time_to_go) -> np.ndarray:
    """Hoff & Arbib's control law: jerk = 60/D^3 (goal - x) - 36/D^2 v - 9/D a (m/s^3).

    Args broadcast: x, goal (m), v (m/s), a (m/s^2), time_to_go D (s, > 0).
    """
    x = checks.finite_array("x", x)
    v = checks.finite_array("v", v)
    a = checks.finite_array("a", a)
    goal = checks.finite_array("goal", goal)
    d = checks.positive_array("time_to_go", time_to_go)
    return 60.0 / d**3 * (goal - x) - 36.0 / d**2 * v - 9.0 / d * a


def hoff_arbib_system(time_to_go) -> tuple[np.ndarray, np.ndarray]:
    """Hoff & Arbib's closed loop q' = A q + B x_f with q = (x, v, a).

    A = [[0, 1, 0], [0, 0, 1], [-60/D^3, -36/D^2, -9/D]], B = [0, 0, 60/D^3]^T.

    Returns:
        ``A`` of shape (..., 3, 3) and ``B`` of shape (..., 3, 1) for time_to_go of shape ``...``.
    """
    d = checks.positive_array("time_to_go", time_to_go)
    a_matrix = np.zeros(d.shape + (3, 3))
    a_matrix[..., 0, 1] = 1.0
    a_matrix[..., 1, 2] = 1.0
    a_matrix[..., 2, 0] = -60.0 / d**3
    a_matrix[..., 2, 1] = -36.0 / d**2
    a_matrix[..., 2, 2] = -9.0 / d
    b_matrix = np.zeros(d.shape + (3, 1))
    b_matrix[..., 2, 0] = 60.0 / d**3
    return a_matrix, b_matrix


@lru_cache(maxsize=4096)
def _normalised_gains(order: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """First-input gains and the full plan map of the discrete problem, in horizon units.

    With the remaining horizon T = N h as time unit (h' = 1/N), the least-squares minimum-norm
    input sequence that moves the final state by ``d`` is u = pinv(G) d; the final-state gap
    is d = Phi^N (z_goal - z) because the goal at rest is a fixed point of Phi. Returns
    (L, P): u_0 = L (z_goal - z) and u = P (z_goal - z), both in horizon units. With N >= n
    steps pinv(G) = G^T (G G^T)^-1, the exact minimum-energy plan; with fewer it lands as
    close as possible (exactly when the goal is still reachable, as on the plan).
    """
    reach = normalised_reachability(order, steps)
    phi, _ = chain_integrator(order, 1.0 / steps)
    plan = np.linalg.pinv(reach, rcond=1e-13) @ np.linalg.matrix_power(phi, steps)
    plan.setflags(write=False)
    gains = plan[0].copy()
    gains.setflags(write=False)
    return gains, plan


def replanning_gains(order: int, steps_left: int) -> np.ndarray:
    """Gains L_k (horizon units) of the discrete re-planning law for n-th order chains.

    u = sum_k L_k (z_goal,k - z_k) / T^(n-k), T = steps_left * h the time to go. For the jerk
    (n = 3) they tend to the Hoff-Arbib gains (60, 36, 9) as steps_left grows.
    """
    n = checks.order(order)
    count = checks.integer("steps_left", steps_left, 1)
    return _normalised_gains(n, count)[0]


def _horizon_scaled_gap(order, state, goal, step, steps_left, steps_name="steps_left"):
    n = checks.order(order)
    state = checks.finite_array("state", state)
    if state.ndim == 0 or state.shape[0] != n:
        raise ValueError(f"state must have shape ({n}, ...) for order {n}, got {state.shape}")
    goal = checks.finite_array("goal", goal)
    h = checks.positive("step", step)
    count = checks.integer(steps_name, steps_left, 1)
    horizon = count * h
    try:
        batch = np.broadcast_shapes(state.shape[1:], goal.shape)
    except ValueError as error:
        raise ValueError(
            f"goal of shape {goal.shape} does not broadcast against the state"
        ) from error
    # Align the state's batch axes on the right, as numpy broadcasting does.
    state = state.reshape((n,) + (1,) * (len(batch) - state.ndim + 1) + state.shape[1:])
    gap = -np.broadcast_to(state, (n,) + batch).copy()
    gap[0] = goal + gap[0]
    scale = np.array([horizon**k for k in range(n)]).reshape((n,) + (1,) * len(batch))
    return n, count, horizon, gap * scale


def replanning_control(order: int, state, goal, step: float, steps_left: int) -> np.ndarray:
    """The input to hold over the next step: first move of the exact discrete optimal plan.

    Solves min sum_k u_k^2 h over the ``steps_left`` remaining steps subject to landing at
    (goal, 0, ..., 0), for the chain x^(n) = u with u held over steps of ``step`` seconds,
    and returns u_0 (m/s^n). Stable to the last step; with ``steps_left < order`` the plan
    lands as close as it can (exactly when the goal is still reachable in that many steps).

    Args:
        order: n in 2..6 (3: state (x, v, a), input jerk).
        state: shape (n, *batch), the derivatives 0..n-1 of position (SI units).
        goal: shape broadcastable to ``batch`` (m).
        step: h (s) > 0; steps_left: N >= 1.
    """
    n, count, horizon, gap = _horizon_scaled_gap(order, state, goal, step, steps_left)
    gains = _normalised_gains(n, count)[0]
    return np.tensordot(gains, gap, axes=(0, 0)) / horizon**n


def replanning_jerk(x, v, a, goal, step: float, steps_left: int) -> np.ndarray:
    """Discrete, stable Hoff-Arbib law: the jerk (m/s^3) to hold over the next step.

    The exact minimum-cost piecewise-constant-jerk plan from (x, v, a) to (goal, 0, 0) over
    ``steps_left`` steps of ``step`` seconds, first input. See :func:`replanning_control`.
    """
    x, v, a = np.broadcast_arrays(
        checks.finite_array("x", x), checks.finite_array("v", v), checks.finite_array("a", a)
    )
    return replanning_control(3, np.stack([x, v, a]), goal, step, steps_left)


def discrete_min_derivative_plan(order: int, state, goal, step: float, steps: int) -> np.ndarray:
    """The whole open-loop plan: inputs u_0..u_{N-1} of shape (N, *batch) (m/s^n).

    The exact minimum of sum u_k^2 h over N steps that lands at (goal, 0, ..., 0). Played back
    without disturbance it reproduces :func:`replanning_control` step by step.
    """
    n, count, horizon, gap = _horizon_scaled_gap(order, state, goal, step, steps, "steps")
    plan = _normalised_gains(n, count)[1]
    return np.tensordot(plan, gap, axes=(1, 0)) / horizon**n


def discrete_min_jerk_plan(x, v, a, goal, step: float, steps: int) -> np.ndarray:
    """Piecewise-constant jerk plan (N, *batch) from (x, v, a) to rest at ``goal``, N steps."""
    x, v, a = np.broadcast_arrays(
        checks.finite_array("x", x), checks.finite_array("v", v), checks.finite_array("a", a)
    )
    return discrete_min_derivative_plan(3, np.stack([x, v, a]), goal, step, steps)
