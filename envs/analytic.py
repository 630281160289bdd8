"""The analytic core: minimum-jerk (and minimum n-th derivative) trajectories and their costs.

Every formula of the benchmark lives here once; environments, agents, metrics and tests call
these functions rather than re-deriving them. Units are SI (metres, seconds). ``A`` is the
amplitude ``|goal - start|`` and ``D`` the movement duration.

Shapes: functions broadcast over batches of movements. A "batch shape" is the broadcast shape
of ``start``, ``goal`` and ``duration`` (for example ``(dim,)`` for one movement in ``dim``
dimensions, ``(B, dim)`` for ``B`` movements; pass durations of shape ``(B, 1)`` for one
duration per movement). Time arrays ``t`` of shape ``T`` give results of shape
``T + batch``.

References: Hogan 1984; Flash & Hogan 1985 (minimum jerk); Richardson & Flash 2002 (minimum
n-th derivative); Hoff & Arbib 1993 (the re-planned quintic); the derivations are in
docs/science.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from math import comb, factorial

import numpy as np

from envs import checks

__all__ = [
    "DERIVATIVE_NAMES",
    "QuinticPlan",
    "chain_integrator",
    "cost_constant",
    "derivative_name",
    "discrete_min_derivative_cost",
    "discrete_min_jerk_cost",
    "discrete_transfer_cost",
    "min_derivative",
    "min_derivative_cost",
    "min_derivative_shape",
    "min_jerk",
    "min_jerk_cost",
    "peak_to_mean_speed_ratio",
    "quintic_to_rest",
    "reachability_matrix",
]

#: Name of the n-th time derivative of position, n = 0..6.
DERIVATIVE_NAMES = ("position", "velocity", "acceleration", "jerk", "snap", "crackle", "pop")


def derivative_name(order: int) -> str:
    """``'acceleration'``, ``'jerk'``, ``'snap'``, ... for order 2, 3, 4, ..."""
    return DERIVATIVE_NAMES[checks.order(order)]


# --------------------------------------------------------------------------------------------
# Rest-to-rest minimisers of integral (d^n x / dt^n)^2 dt
# --------------------------------------------------------------------------------------------


@cache
def _shape_fractions(order: int) -> tuple[Fraction, ...]:
    """Exact coefficients c_0..c_{2n-1} of P_n(s) = sum c_k s^k, the normalised minimiser.

    P_n' is proportional to s^(n-1) (1-s)^(n-1) (the Euler-Lagrange equation x^(2n) = 0 with
    rest-to-rest conditions), normalised so that P_n(0) = 0 and P_n(1) = 1. For n = 3 this is
    10 s^3 - 15 s^4 + 6 s^5.
    """
    n = order
    beta = Fraction(factorial(n - 1) ** 2, factorial(2 * n - 1))  # B(n, n) = int_0^1 P_n'
    coefficients = [Fraction(0)] * (2 * n)
    for k in range(n):
        coefficients[n + k] = Fraction(comb(n - 1, k) * (-1) ** k, n + k) / beta
    return tuple(coefficients)


@cache
def _shape_derivative_coefficients(order: int) -> tuple[np.ndarray, ...]:
    """Float coefficients of d^j P_n / ds^j for j = 0..n (lowest power first)."""
    poly = np.polynomial.Polynomial([float(c) for c in _shape_fractions(order)])
    return tuple(poly.deriv(j).coef.copy() for j in range(order + 1))


def min_derivative_shape(order: int, s, derivatives: int | None = None) -> tuple[np.ndarray, ...]:
    """The normalised profile P_n(s) and its s-derivatives on s in [0, 1].

    Outside [0, 1] the profile rests: P = 0 before 0, P = 1 after 1, all derivatives 0.
    Returns ``derivatives + 1`` arrays (default ``order + 1``: up to d^n P / ds^n).
    """
    n = checks.order(order)
    count = n if derivatives is None else checks.integer("derivatives", derivatives, 0, n)
    s = np.asarray(s, dtype=np.float64)
    inside = (s >= 0.0) & (s <= 1.0)
    clipped = np.clip(s, 0.0, 1.0)
    coefficients = _shape_derivative_coefficients(n)
    out = [np.polynomial.polynomial.polyval(clipped, coefficients[0])]
    for j in range(1, count + 1):
        out.append(
            np.where(inside, np.polynomial.polynomial.polyval(clipped, coefficients[j]), 0.0)
        )
    return tuple(out)


def _movement_arrays(start, goal, duration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    start = checks.finite_array("start", start)
    goal = checks.finite_array("goal", goal)
    checks.same_shape("start", start, "goal", goal)
    duration = checks.positive_array("duration", duration)
    try:
        np.broadcast_shapes(start.shape, duration.shape)
    except ValueError as error:
        raise ValueError(
            f"duration of shape {duration.shape} does not broadcast against start/goal of shape "
            f"{start.shape}; pass one duration per movement with a trailing axis of size 1"
        ) from error
    return start, goal, duration


def min_derivative(order: int, start, goal, duration, t) -> tuple[np.ndarray, ...]:
    """Rest-to-rest minimiser of integral_0^D (d^n x/dt^n)^2 dt and its derivatives up to n.

    x(t) = start + (goal - start) P_n(t / D), with P_n of degree 2n - 1 and
    P_n'(s) proportional to s^(n-1) (1 - s)^(n-1) (Richardson & Flash 2002). The k-th time
    derivative is (goal - start) P_n^(k)(t/D) / D^k. Before t = 0 the point rests at ``start``,
    after ``D`` at ``goal``.

    Args:
        order: n in 2..6 (2 acceleration, 3 jerk, 4 snap, 5 crackle, 6 pop).
        start, goal: positions (m), scalars or arrays of the same shape.
        duration: D (s) > 0, broadcastable against ``start``.
        t: times (s), any shape ``T``.

    Returns:
        ``n + 1`` arrays of shape ``T + batch``: position (m), velocity (m/s), ...,
        the n-th derivative (m/s^n).
    """
    n = checks.order(order)
    start, goal, duration = _movement_arrays(start, goal, duration)
    t = checks.finite_array("t", t)
    batch = np.broadcast_shapes(start.shape, duration.shape)
    expand = (Ellipsis,) + (None,) * len(batch)
    s = t[expand] / duration
    amplitude = goal - start
    shape = min_derivative_shape(n, s)
    out = [start + amplitude * shape[0]]
    for k in range(1, n + 1):
        out.append(amplitude * shape[k] / duration**k)
    return tuple(np.broadcast_to(x, t.shape + batch).copy() for x in out)


def min_jerk(start, goal, duration, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The minimum-jerk trajectory x(t) = x_i + (x_f - x_i)(10 s^3 - 15 s^4 + 6 s^5), s = t/D.

    Flash & Hogan 1985: every coordinate follows the same profile, so in N-D the path is a
    straight line. Before 0 the point rests at ``start``, after ``duration`` at ``goal``.

    Returns:
        position (m), velocity (m/s), acceleration (m/s^2), jerk (m/s^3), each of shape
        ``t.shape + batch`` (see the module docstring).
    """
    return min_derivative(3, start, goal, duration, t)  # type: ignore[return-value]


def peak_to_mean_speed_ratio(order: int, exact: bool = False) -> float | Fraction:
    """r_n = v_peak / v_mean = (2n-1)! / ((n-1)!^2 4^(n-1)) of the order-n minimiser.

    3/2 (acceleration), 15/8 (jerk), 35/16 (snap), 315/128 (crackle), 693/256 (pop). The speed
    peaks at mid-movement; the mean speed is A/D. ``exact=True`` returns a ``Fraction``.
    """
    n = checks.order(order)
    ratio = Fraction(factorial(2 * n - 1), factorial(n - 1) ** 2 * 4 ** (n - 1))
    return ratio if exact else float(ratio)


@cache
def cost_constant(order: int) -> int:
    """C_n = (2n-1)! (2n-2)! / ((n-1)!)^2, so that J_n = C_n A^2 / D^(2n-1).

    12 (acceleration), 720 (jerk), 100800 (snap), 25401600 (crackle). Exact integer.
    """
    n = checks.order(order)
    value = Fraction(factorial(2 * n - 1) * factorial(2 * n - 2), factorial(n - 1) ** 2)
    assert value.denominator == 1
    return int(value)


def min_derivative_cost(order: int, amplitude, duration) -> np.ndarray:
    """J_n = C_n A^2 / D^(2n-1): the least integral of (d^n x/dt^n)^2 over a rest-to-rest move.

    ``amplitude`` A (m, >= 0) and ``duration`` D (s, > 0) broadcast. Units m^2/s^(2n-1).
    """
    n = checks.order(order)
    amplitude = checks.finite_array("amplitude", amplitude)
    if np.any(amplitude < 0):
        raise ValueError(f"amplitude must be >= 0, got {amplitude!r}")
    duration = checks.positive_array("duration", duration)
    return unchecked_min_derivative_cost(n, amplitude, duration)


def unchecked_min_derivative_cost(order: int, amplitude, duration):
    """:func:`min_derivative_cost` without the argument checks (for validated hot paths)."""
    return cost_constant(order) * amplitude**2 / duration ** (2 * order - 1)


def min_jerk_cost(amplitude, duration) -> np.ndarray:
    """J* = integral of jerk^2 dt of the minimum-jerk reach = 720 A^2 / D^5 (m^2/s^5).

    It is a lower bound for every trajectory that starts and ends at rest with these end
    points and duration. Hogan (1984) writes the cost with a factor 1/2 in front, half of this.
    0.10 m in 0.5 s gives 230.4 (Hogan's example, docs/science.md#hogans-example).
    """
    return min_derivative_cost(3, amplitude, duration)


# --------------------------------------------------------------------------------------------
# Discrete time: a chain of n integrators driven by an input held over each step
# --------------------------------------------------------------------------------------------


def chain_integrator(order: int, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation of x^(n) = u over a step h.

    State z = (x, x', ..., x^(n-1)); with u held constant over the step,
    z(t + h) = Phi z(t) + Gamma u, Phi[i, j] = h^(j-i) / (j-i)! (j >= i),
    Gamma[i] = h^(n-i) / (n-i)!. No integration error: the state after a step is exact.

    Returns:
        ``Phi`` of shape (n, n) and ``Gamma`` of shape (n,).
    """
    n = checks.order(order)
    h = checks.positive("step", step)
    phi = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            phi[i, j] = h ** (j - i) / factorial(j - i)
    gamma = np.array([h ** (n - i) / factorial(n - i) for i in range(n)])
    return phi, gamma


@cache
def normalised_reachability(order: int, steps: int) -> np.ndarray:
    """Reachability matrix G of the chain with step 1/steps (the horizon is the time unit).

    Column k is Phi^(N-1-k) Gamma: the effect on the final state of a unit input held over
    step k. Working in horizon units keeps G well conditioned for any N.
    """
    phi, gamma = chain_integrator(order, 1.0 / steps)
    columns = np.empty((order, steps))
    column = gamma.copy()
    for k in range(steps - 1, -1, -1):
        columns[:, k] = column
        column = phi @ column
    columns.setflags(write=False)
    return columns


def reachability_matrix(order: int, step: float, steps: int) -> np.ndarray:
    """G (n, N): final state = Phi^N z0 + G u for N inputs u_k held over steps of length h."""
    n = checks.order(order)
    h = checks.positive("step", step)
    count = checks.integer("steps", steps, 1)
    horizon = count * h
    # Row i of G has units of time^(n-i); rescale from horizon units.
    scale = np.array([horizon ** (n - i) for i in range(n)])
    return normalised_reachability(n, count) * scale[:, None]


def discrete_min_derivative_cost(order: int, amplitude, duration, steps: int) -> np.ndarray:
    """Least sum of u_k^2 h over N equal steps (h = D/N) of a rest-to-rest move of amplitude A.

    Exact minimum over piecewise-constant n-th derivatives that land at rest:
    J_N = d^T W^-1 d with W = G G^T / h and d = (A, 0, ..., 0). Needs N >= n steps
    (fewer cannot land at rest in general). Tends to C_n A^2 / D^(2n-1) as N grows.
    """
    n = checks.order(order)
    count = checks.integer("steps", steps, n)
    base = min_derivative_cost(n, amplitude, duration)
    reach = normalised_reachability(n, count)
    gramian = reach @ reach.T * count  # W in horizon units (h = 1/N)
    unit = np.zeros(n)
    unit[0] = 1.0
    factor = float(unit @ np.linalg.solve(gramian, unit)) / cost_constant(n)
    return base * factor


def discrete_transfer_cost(
    order: int, initial_state, final_state, step: float, steps: int
) -> np.ndarray:
    """Least sum of u_k^2 h that moves the chain from ``initial_state`` to ``final_state``.

    States have shape (n, *batch) (derivatives 0..n-1, SI units); N = ``steps`` >= n inputs
    held over steps of h seconds. J = d^T (G G^T / h)^-1 d with d = z_N - Phi^N z_0. Every
    stepped trajectory between these states costs at least this much; with rest-to-rest end
    states it is :func:`discrete_min_derivative_cost`.
    """
    n = checks.order(order)
    count = checks.integer("steps", steps, n)
    h = checks.positive("step", step)
    z0 = checks.finite_array("initial_state", initial_state)
    z1 = checks.finite_array("final_state", final_state)
    checks.same_shape("initial_state", z0, "final_state", z1)
    if z0.ndim == 0 or z0.shape[0] != n:
        raise ValueError(f"initial_state must have shape ({n}, ...) for order {n}, got {z0.shape}")
    phi, _ = chain_integrator(n, h)
    gap = z1 - np.tensordot(np.linalg.matrix_power(phi, count), z0, axes=(1, 0))
    reach = reachability_matrix(n, h, count)
    gramian = reach @ reach.T / h
    solved = np.linalg.solve(gramian, gap.reshape(n, -1)).reshape(gap.shape)
    return np.sum(gap * solved, axis=0)


def discrete_min_jerk_cost(amplitude, duration, steps: int) -> np.ndarray:
    """J_N = 720 A^2/D^5 * N^4 / ((N^2 - 1)(N^2 - 4)), N >= 3 steps of piecewise-constant jerk.

    The smallest jerk cost a controller that holds the jerk over each of N equal steps can
    achieve on a rest-to-rest reach (docs/science.md#the-discrete-limit): 1.008054 J* at N = 25,
    1.002003 J* at N = 50.
    """
    count = checks.integer("steps", steps, 3)
    n2 = count * count
    return min_jerk_cost(amplitude, duration) * (n2 * n2 / ((n2 - 1) * (n2 - 4)))


# --------------------------------------------------------------------------------------------
# The quintic from any state to rest at the goal (Hoff & Arbib)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class QuinticPlan:
    """x(tau) = sum_k a_k tau^k, tau = t / D in [0, 1]: a quintic that ends at rest at the goal.

    Attributes:
        coefficients: a_0..a_5 (m), shape (6, *batch), in normalised time tau.
        duration: D (s), broadcastable against the batch shape.
    """

    coefficients: np.ndarray
    duration: np.ndarray

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration and jerk at times ``t`` (s) since the plan began.

        Returns arrays of shape ``t.shape + batch``. After ``D`` the point rests at the goal.
        """
        t = checks.finite_array("t", t)
        if np.any(t < 0):
            raise ValueError("t must be >= 0 (time since the plan began)")
        batch = self.coefficients.shape[1:]
        expand = (Ellipsis,) + (None,) * len(batch)
        tau = np.minimum(t[expand] / self.duration, 1.0)
        moving = t[expand] <= self.duration
        out = []
        poly = self.coefficients
        for k in range(4):
            value = (
                sum(
                    poly[j] * (factorial(j) // factorial(j - k)) * tau ** (j - k)
                    for j in range(k, 6)
                )
                / self.duration**k
            )
            out.append(value if k == 0 else np.where(moving, value, 0.0))
        return tuple(np.broadcast_to(x, t.shape + batch).copy() for x in out)  # type: ignore


def quintic_to_rest(x0, v0, a0, goal, duration) -> QuinticPlan:
    """The minimum-jerk quintic from (x0, v0, a0) to (goal, 0, 0) in ``duration`` seconds.

    With tau = t/D (the general-initial-condition solution of Hoff & Arbib 1993,
    docs/science.md#the-hoff-arbib-feedback-law):
    a0' = x0, a1 = D v0, a2 = D^2 a0 / 2,
    a3 = -3/2 D^2 a0 - 6 D v0 + 10 (goal - x0),
    a4 =  3/2 D^2 a0 + 8 D v0 - 15 (goal - x0),
    a5 = -1/2 D^2 a0 - 3 D v0 +  6 (goal - x0).
    Hogan's example, 0 -> 10 (cm) in 0.5 s from rest, gives a3, a4, a5 = 800, -2400, 1920
    in powers of t (s), i.e. 100, -150, 60 in powers of tau.

    Args: positions in m, v0 in m/s, a0 in m/s^2 (broadcasting arrays), duration D > 0 (s).
    """
    x0 = checks.finite_array("x0", x0)
    v0 = checks.finite_array("v0", v0)
    a0 = checks.finite_array("a0", a0)
    goal = checks.finite_array("goal", goal)
    duration = checks.positive_array("duration", duration)
    try:
        x0, v0, a0, goal, _ = np.broadcast_arrays(x0, v0, a0, goal, duration)
    except ValueError as error:
        raise ValueError("x0, v0, a0, goal and duration must broadcast to one shape") from error
    d = duration
    gap = goal - x0
    coefficients = np.stack(
        [
            x0,
            d * v0,
            d**2 * a0 / 2,
            -1.5 * d**2 * a0 - 6 * d * v0 + 10 * gap,
            1.5 * d**2 * a0 + 8 * d * v0 - 15 * gap,
            -0.5 * d**2 * a0 - 3 * d * v0 + 6 * gap,
        ]
    )
    return QuinticPlan(coefficients=coefficients, duration=duration)
