"""Competing cost hypotheses of reaching and their optima: torque change and endpoint variance.

Minimum jerk (``envs.analytic``) is one hypothesis of what reaching movements optimise. This
module computes the optima of two others on the benchmark's own models, on the same time grid
as the tasks (N steps of h = D / N seconds), so that the three can be compared side by side
(docs/hypotheses.md):

- **Minimum torque change** (Uno, Kawato & Suzuki 1989): minimise the integral of
  sum_i (d tau_i / dt)^2 over the joint torques. Discretely, with torques tau_k at the knots
  t_k = k h, J_tc = sum_k |tau_{k+1} - tau_k|^2 / h (:func:`torque_change_cost`). The
  optimiser is a direct transcription: the hand's jerk is held constant over each step (the
  chain of integrators of ``envs.analytic.chain_integrator``, exact), the hand's position,
  velocity and acceleration at the knots follow linearly from the jerks, the joint states from
  the arm's inverse kinematics and the torques from its inverse dynamics (``envs.arm_model``,
  as the arm's ``min_jerk`` agent maps its plan). Starting and ending at rest on the target are
  linear constraints on the jerks; the jerks are written as the discrete minimum-jerk plan plus
  a combination of an orthonormal basis of the constraints' null space, and the torque-change
  cost is minimised over the combination's coefficients without constraints (a nonlinear least
  squares problem, ``scipy.optimize.least_squares``). The discrete minimum-jerk hand plan is
  the starting point and lies in the same set, so the optimum never costs more than it. On a
  point mass the torque is mass x acceleration, so J_tc = m^2 sum_k u_k^2 h, m^2 times the
  discrete jerk cost, and the optimum is the discrete minimum-jerk plan.
- **Minimum endpoint variance under signal-dependent noise** (Harris & Wolpert 1998): the
  command u_j held over step j carries noise of standard deviation k |u_j|. For the point mass
  (a chain of n integrators driven by the command) the position at knot m is the mean plus
  sum_j c_mj k u_j eps_j with c_mj = e_1^T Phi^(m-1-j) Gamma, so the variance summed over the
  end and a post-movement hold of H steps (knots N..N+H, zero command in the hold) is
  V = k^2 sum_j w_j u_j^2, w_j = sum_m c_mj^2. Minimising V subject to the mean reaching the
  target at rest, G u = d, is a quadratic programme with the closed form
  u = W^-1 G^T (G W^-1 G^T)^-1 d and V = k^2 d^T (G W^-1 G^T)^-1 d (W = diag(w)).

scipy (the project's dev extra) is imported inside the functions that need it, so
``import envs`` stays light. Units are SI; the path measures are at the bottom.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from envs import arm_model as am
from envs import checks
from envs.analytic import chain_integrator

__all__ = [
    "TorqueChangeOptimum",
    "VarianceOptimum",
    "arm_hand_torques",
    "arm_torque_change_optimum",
    "discrete_min_jerk_plan",
    "hand_states",
    "min_variance_command",
    "min_variance_optimum",
    "min_variance_qp",
    "path_curvature",
    "peak_to_mean_speed",
    "point_torque_change_optimum",
    "simulate_variance",
    "simulated_variance_error",
    "torque_change_cost",
    "variance_weights",
]

#: Relative finite-difference steps of the hand state (position, velocity, acceleration), in
#: units of A, A / D and A / D^2, for the Jacobian of the torques.
_FD_STEP = 1e-6
#: Residual value that marks a trial step whose hand path left the arm's reach (rejected).
_OUT_OF_REACH = 1e6


def torque_change_cost(torques, step: float) -> np.ndarray:
    """J_tc = sum_k sum_i (tau_i[k+1] - tau_i[k])^2 / h, the discrete torque-change cost.

    ``torques`` (N m) has shape (..., T, m): T >= 2 samples of m torques, ``step`` h apart
    (s). It is the exact integral of (d tau / dt)^2 for torques linear between the samples
    (units N^2 m^2 / s). Returns shape (...).
    """
    tau = checks.finite_array("torques", torques)
    h = checks.positive("step", step)
    if tau.ndim < 2 or tau.shape[-2] < 2:
        raise ValueError(f"torques must have shape (..., T >= 2, m), got {tau.shape}")
    return np.sum(np.diff(tau, axis=-2) ** 2, axis=(-2, -1)) / h


# --------------------------------------------------------------------------------------------
# The chain of integrators on the grid
# --------------------------------------------------------------------------------------------


def _knot_matrix(order: int, step: float, steps: int) -> np.ndarray:
    """S (N+1, n, N): the state at knot k from inputs held over steps 0..N-1 (zero start)."""
    phi, gamma = chain_integrator(order, step)
    out = np.zeros((steps + 1, order, steps))
    for k in range(1, steps + 1):
        out[k] = phi @ out[k - 1]
        out[k, :, k - 1] += gamma
    return out


def _movement(start, goal, duration, steps) -> tuple[np.ndarray, np.ndarray, float, int]:
    start = np.atleast_1d(checks.finite_array("start", start))
    goal = np.atleast_1d(checks.finite_array("goal", goal))
    checks.same_shape("start", start, "goal", goal)
    if start.ndim != 1:
        raise ValueError(f"start and goal must be scalars or of shape (dim,), got {start.shape}")
    return start, goal, checks.positive("duration", duration), checks.integer("steps", steps, 3)


def discrete_min_jerk_plan(start, goal, duration: float, steps: int) -> np.ndarray:
    """The least sum of u_k^2 h over N held jerks that moves from rest to rest: (N, dim) m/s^3.

    u = G^T (G G^T)^-1 d per coordinate, G the reachability matrix of the chain of three
    integrators (``envs.analytic.reachability_matrix``), d = (goal - start, 0, 0). Its cost is
    ``envs.analytic.discrete_min_jerk_cost``. ``start`` and ``goal`` are scalars or (dim,).
    """
    start, goal, duration, steps = _movement(start, goal, duration, steps)
    reach = _knot_matrix(3, duration / steps, steps)[-1]
    gap = np.zeros((3, start.size))
    gap[0] = goal - start
    return reach.T @ np.linalg.solve(reach @ reach.T, gap)


def hand_states(start, jerk, step: float) -> np.ndarray:
    """Position, velocity, acceleration (3, N+1, dim) at the knots from rest at ``start``.

    ``jerk`` (N, dim) m/s^3 is held over each step of ``step`` s (exact integration).
    """
    start = np.atleast_1d(checks.finite_array("start", start))
    jerk = checks.finite_array("jerk", jerk)
    if jerk.ndim != 2 or jerk.shape[1] != start.size:
        raise ValueError(f"jerk must have shape (N, {start.size}), got {jerk.shape}")
    knots = _knot_matrix(3, checks.positive("step", step), len(jerk))
    states = np.einsum("kij,jd->ikd", knots, jerk)
    states[0] += start
    return states


# --------------------------------------------------------------------------------------------
# Minimum torque change
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TorqueChangeOptimum:
    """A minimum torque-change reach on the grid t_k = k h, k = 0..N.

    Attributes:
        time: t_k (s), (N+1,).
        jerk: the hand's jerk held over each step (m/s^3), (N, dim).
        hand: hand position, velocity, acceleration at the knots (3, N+1, dim), SI.
        joints: joint angles, velocities, accelerations at the knots (3, N+1, m) (rad, rad/s,
            rad/s^2); for the point mass the hand's.
        torque: torques at the knots (N+1, m) (N m; the point mass: N).
        cost: the torque-change cost of the optimum (N^2 m^2/s, the point mass N^2/s).
        reference_cost: the same cost of the discrete minimum-jerk hand plan on this grid.
        optimality: ||J^T r|| / (||J||_2 ||r||) at the optimum, r the cost's residuals, J their
            Jacobian in the null-space coordinates: the cosine between the residual and the
            directions the constraints allow (0 at a stationary point).
        iterations: residual evaluations of the solver.
    """

    time: np.ndarray
    jerk: np.ndarray
    hand: np.ndarray
    joints: np.ndarray
    torque: np.ndarray
    cost: float
    reference_cost: float
    optimality: float
    iterations: int


def arm_hand_torques(hand: np.ndarray, damping: float = am.JOINT_DAMPING):
    """Joint states (3, ..., 2) and torques (..., 2) of the arm for hand states (3, ..., 2).

    Inverse kinematics (elbow-flexed branch), q' = J^-1 v, q'' = J^-1 (a - J' q'), then the
    two-link inverse dynamics with viscous ``damping`` (N m s/rad). Raises ``ValueError``
    naming ``hand`` when a point is out of reach.
    """
    q = am.inverse_kinematics(hand[0])
    qd = am.joint_velocity_from_hand(q, hand[1])
    qdd = am.joint_acceleration_from_hand(q, qd, hand[2])
    return np.stack([q, qd, qdd]), am.inverse_dynamics(q, qd, qdd, damping=damping)


def _solve_torque_change(
    torques: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    start: np.ndarray,
    goal: np.ndarray,
    duration: float,
    steps: int,
    initial: np.ndarray | None,
) -> TorqueChangeOptimum:
    """Minimise J_tc over held hand jerks that go from rest at ``start`` to rest at ``goal``.

    ``torques`` maps hand states (3, K, dim) to (joint states, torques (K, m)).
    """
    from scipy.optimize import least_squares

    h = duration / steps
    dim = start.size
    amplitude = max(float(np.linalg.norm(goal - start)), 1e-300)
    knots = _knot_matrix(3, h, steps)  # (N+1, 3, N)
    particular = discrete_min_jerk_plan(start, goal, duration, steps)  # (N, dim)
    # Orthonormal basis of the null space of the end constraints G u = 0 (one per coordinate).
    _, _, vt = np.linalg.svd(knots[-1])
    null = vt[3:].T  # (N, N-3)
    jerk_unit = amplitude / duration**3
    state_unit = amplitude / duration ** np.arange(3)  # A, A/D, A/D^2

    def jerk_of(coefficients: np.ndarray) -> np.ndarray:
        return particular + null @ coefficients.reshape(steps - 3, dim) * jerk_unit

    def states_of(jerk: np.ndarray) -> np.ndarray:
        states = np.einsum("kij,jd->ikd", knots, jerk)
        states[0] += start
        return states

    scale = 1.0 / np.sqrt(h)
    joints = torques(states_of(particular)[:, :1])[1].shape[-1]  # m

    def residuals(coefficients: np.ndarray) -> np.ndarray:
        try:
            _, tau = torques(states_of(jerk_of(coefficients)))
        except ValueError:
            return np.full(steps * joints, _OUT_OF_REACH)
        return (np.diff(tau, axis=0) * scale).ravel()

    def jacobian(coefficients: np.ndarray) -> np.ndarray:
        states = states_of(jerk_of(coefficients))
        # d tau_k / d state_k by central differences, knot by knot (vectorised over knots).
        local = np.empty((steps + 1, joints, 3, dim))
        for i in range(3):
            for c in range(dim):
                delta = _FD_STEP * state_unit[i]
                up, down = states.copy(), states.copy()
                up[i, :, c] += delta
                down[i, :, c] -= delta
                local[:, :, i, c] = (torques(up)[1] - torques(down)[1]) / (2 * delta)
        # d tau_k / d u_j,c = sum_i local[k, :, i, c] knots[k, i, j]
        dtau = np.einsum("kmic,kij->kmjc", local, knots)  # (N+1, m, N, dim)
        dtau = np.einsum("kmjc,jp->kmpc", dtau, null) * jerk_unit  # (N+1, m, N-3, dim)
        return (np.diff(dtau, axis=0) * scale).reshape(steps * joints, -1)

    if initial is None:
        start_coefficients = np.zeros((steps - 3) * dim)
    else:
        offset = (initial - particular) / jerk_unit
        start_coefficients = (null.T @ offset).ravel()
    solution = least_squares(
        residuals,
        start_coefficients,
        jac=jacobian,
        method="lm",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-12,
        max_nfev=400,
    )
    jerk = jerk_of(solution.x)
    hand = states_of(jerk)
    joint_states, tau = torques(hand)
    r = residuals(solution.x)
    jac = jacobian(solution.x)
    norm = np.sqrt(np.linalg.eigvalsh(jac.T @ jac)[-1]) * np.linalg.norm(r)
    optimality = float(np.linalg.norm(jac.T @ r) / norm) if norm > 0 else 0.0
    _, reference_tau = torques(states_of(particular))
    return TorqueChangeOptimum(
        time=h * np.arange(steps + 1),
        jerk=jerk,
        hand=hand,
        joints=joint_states,
        torque=tau,
        cost=float(torque_change_cost(tau, h)),
        reference_cost=float(torque_change_cost(reference_tau, h)),
        optimality=optimality,
        iterations=int(solution.nfev),
    )


def arm_torque_change_optimum(
    start_angles,
    target,
    duration: float = 0.5,
    steps: int = 50,
    damping: float = am.JOINT_DAMPING,
) -> TorqueChangeOptimum:
    """The minimum torque-change reach of the two-joint arm (Uno, Kawato & Suzuki 1989).

    From rest at ``start_angles`` (rad, (2,)) to rest with the hand on ``target`` (m, (2,)) in
    ``duration`` s over ``steps`` held hand jerks (the module docstring has the method). The
    torques are those of ``envs.arm_model.inverse_dynamics`` with ``damping`` (N m s/rad).
    The discrete minimum-jerk hand plan is the starting point; ``reference_cost`` is its cost.
    """
    start_angles = checks.finite_array("start_angles", start_angles)
    if start_angles.shape != (2,):
        raise ValueError(f"start_angles must have shape (2,), got {start_angles.shape}")
    target = checks.finite_array("target", target)
    if target.shape != (2,):
        raise ValueError(f"target must have shape (2,), got {target.shape}")
    am.inverse_kinematics(target)  # raises naming ``hand`` when out of reach
    start = am.forward_kinematics(start_angles)
    if np.linalg.norm(target - start) == 0:
        raise ValueError("target must differ from the start hand position")
    start, target, duration, steps = _movement(start, target, duration, steps)
    damping = checks.nonnegative("damping", damping)
    return _solve_torque_change(
        lambda hand: arm_hand_torques(hand, damping), start, target, duration, steps, None
    )


def point_torque_change_optimum(
    start, goal, duration: float, steps: int, mass: float = 1.0, initial=None
) -> TorqueChangeOptimum:
    """The same optimiser on a point mass of ``mass`` kg, whose force is mass x acceleration.

    J_tc = m^2 sum_k |a_{k+1} - a_k|^2 / h = m^2 sum_k u_k^2 h: the optimum is the discrete
    minimum-jerk plan (:func:`discrete_min_jerk_plan`), which the solver reaches from
    ``initial`` (held jerks (N, dim), m/s^3; default that plan itself), projected onto the
    jerks that land at rest. ``joints`` is the hand's state, ``torque`` the force (N).
    """
    start, goal, duration, steps = _movement(start, goal, duration, steps)
    if np.linalg.norm(goal - start) == 0:
        raise ValueError("goal must differ from start")
    mass = checks.positive("mass", mass)
    if initial is not None:
        initial = checks.finite_array("initial", initial)
        if initial.shape != (steps, start.size):
            raise ValueError(
                f"initial must have shape ({steps}, {start.size}), got {initial.shape}"
            )
    return _solve_torque_change(
        lambda hand: (hand, mass * hand[2]), start, goal, duration, steps, initial
    )


# --------------------------------------------------------------------------------------------
# Minimum endpoint variance under signal-dependent noise
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class VarianceOptimum:
    """The minimum-variance command of a chain of n integrators (Harris & Wolpert 1998).

    Attributes:
        order: n (the command is the n-th derivative of position).
        step: h (s); the movement has N steps, the hold H.
        command: the mean command u_j (N, dim) (m/s^n), zero in the hold.
        weights: w_j (N,) (s^(2n)): V = k^2 sum_j w_j |u_j|^2.
        states: the mean state at knots 0..N+H (n, N+H+1, dim).
        noise: k, the standard deviation of the command's noise per unit of command.
        variance: predicted V (m^2): the position variance summed over knots N..N+H and over
            the coordinates.
    """

    order: int
    step: float
    command: np.ndarray
    weights: np.ndarray
    states: np.ndarray
    noise: float
    variance: float

    @property
    def steps(self) -> int:
        return len(self.command)

    @property
    def hold_steps(self) -> int:
        return self.states.shape[1] - 1 - self.steps


def variance_weights(order: int, step: float, steps: int, hold_steps: int) -> np.ndarray:
    """w_j = sum_{m=N}^{N+H} (e_1^T Phi^(m-1-j) Gamma)^2, j = 0..N-1 (s^(2n)).

    The position variance summed over the end and the hold that a unit variance of the command
    held over step j adds (the command is zero in the hold).
    """
    n = checks.order(order)
    h = checks.positive("step", step)
    count = checks.integer("steps", steps, n)
    hold = checks.integer("hold_steps", hold_steps, 0)
    knots = _knot_matrix(n, h, count + hold)[count:, 0, :count]  # (H+1, N)
    return np.sum(knots**2, axis=0)


def _variance_problem(order, start, goal, duration, steps, hold_steps, noise):
    n = checks.order(order)
    start, goal, duration, steps = _movement(start, goal, duration, steps)
    if steps < n:
        raise ValueError(f"steps must be an integer >= {n} (the order), got {steps}")
    hold = checks.integer("hold_steps", hold_steps, 0)
    k = checks.positive("noise", noise)
    h = duration / steps
    weights = variance_weights(n, h, steps, hold)
    reach = _knot_matrix(n, h, steps)[-1]  # G (n, N)
    gap = np.zeros((n, start.size))
    gap[0] = goal - start
    return n, start, h, hold, k, weights, reach, gap


def _variance_optimum(n, start, h, hold, k, weights, command) -> VarianceOptimum:
    steps = len(command)
    padded = np.concatenate([command, np.zeros((hold, start.size))])
    states = np.einsum("kij,jd->ikd", _knot_matrix(n, h, steps + hold), padded)
    states[0] += start
    variance = k**2 * float(np.sum(weights[:, None] * command**2))
    return VarianceOptimum(n, h, command, weights, states, k, variance)


def min_variance_optimum(
    start, goal, duration: float, steps: int, hold_steps: int, noise: float, order: int = 3
) -> VarianceOptimum:
    """The closed-form minimum-variance reach: u = W^-1 G^T (G W^-1 G^T)^-1 d.

    A chain of ``order`` integrators from rest at ``start`` to rest at ``goal`` (scalars or
    (dim,), m) in ``duration`` s over ``steps`` held commands, each with noise of standard
    deviation ``noise`` x |command| (independent per coordinate and step), minimising the
    position variance summed over the end and ``hold_steps`` steps after it. The mean path is
    independent of ``noise``; the variance is V = k^2 sum_c d_c^T (G W^-1 G^T)^-1 d_c.
    """
    n, start, h, hold, k, weights, _, gap = _variance_problem(
        order, start, goal, duration, steps, hold_steps, noise
    )
    # In horizon units (time D): the error is the position's alone, the inputs scale as D^-n.
    command = min_variance_command(n, -gap, steps, hold) / (steps * h) ** n
    return _variance_optimum(n, start, h, hold, k, weights, command)


def min_variance_command(order: int, error, steps: int, hold_steps: int) -> np.ndarray:
    """The least-variance inputs (N, dim) that take the state error ``error`` (n, dim; state
    minus target, the target at rest) to rest on the target in unit time (D = 1):
    u = W^-1 G^T (G W^-1 G^T)^-1 (-Phi^N e) per coordinate, G the reachability matrix and
    W = diag(:func:`variance_weights`) of the step 1/N. From rest at -d this is
    :func:`min_variance_optimum`'s command (in its units, times D^-n); from any state it is
    the ``min_variance`` agent's plan.
    """
    n = checks.order(order)
    error = checks.finite_array("error", error)
    if error.ndim != 2 or error.shape[0] != n:
        raise ValueError(f"error must have shape ({n}, dim), got {error.shape}")
    count = checks.integer("steps", steps, n)
    step = 1.0 / count
    knots = _knot_matrix(n, step, count)
    spread = knots[-1] / variance_weights(n, step, count, hold_steps)  # G W^-1
    phi, _ = chain_integrator(n, step)
    gap = -np.linalg.matrix_power(phi, count) @ error
    return spread.T @ np.linalg.solve(spread @ knots[-1].T, gap)


def min_variance_qp(
    start, goal, duration: float, steps: int, hold_steps: int, noise: float, order: int = 3
) -> VarianceOptimum:
    """The same optimum solved numerically: ``scipy.optimize.minimize`` (trust-constr).

    Minimises sum_j w_j u_j^2 subject to G u = d for each coordinate, in horizon units, from
    a zero command; the check of :func:`min_variance_optimum`'s closed form.
    """
    from scipy.optimize import LinearConstraint, minimize

    n, start, h, hold, k, weights, reach, gap = _variance_problem(
        order, start, goal, duration, steps, hold_steps, noise
    )
    duration_s = steps * h
    reach_n = reach / (duration_s ** np.arange(n, 0, -1))[:, None]
    root = np.sqrt(weights / duration_s ** (2 * n))  # y = W^(1/2) u: the cost is |y|^2
    scaled = reach_n / root
    command = np.zeros((steps, start.size))
    for c in range(start.size):
        solution = minimize(
            lambda y: 0.5 * float(y @ y),
            np.zeros(steps),
            jac=lambda y: y,
            hess=lambda y: np.eye(steps),
            constraints=[LinearConstraint(scaled, gap[:, c], gap[:, c])],
            method="trust-constr",
            options={"gtol": 1e-14, "xtol": 1e-14, "maxiter": 2000},
        )
        command[:, c] = solution.x / root / duration_s**n
    return _variance_optimum(n, start, h, hold, k, weights, command)


def simulate_variance(optimum: VarianceOptimum, episodes: int, seed: int) -> float:
    """Monte Carlo of the noisy chain: the sample variance of the position summed over knots
    N..N+H and the coordinates, over ``episodes`` runs of u_j (1 + k eps_j), eps ~ N(0, 1)
    drawn by ``numpy.random.default_rng(seed)`` (same seed, same result).
    """
    episodes = checks.integer("episodes", episodes, 2)
    seed = checks.integer("seed", seed, 0)
    rng = np.random.default_rng(seed)
    steps, dim = optimum.command.shape
    phi, gamma = chain_integrator(optimum.order, optimum.step)
    eps = rng.standard_normal((episodes, steps, dim))
    state = np.zeros((episodes, optimum.order, dim))
    state[:, 0] = optimum.states[0, 0]
    total = 0.0
    for j in range(steps + optimum.hold_steps):
        if j < steps:
            command = optimum.command[j] * (1.0 + optimum.noise * eps[:, j])
            state = np.einsum("il,eld->eid", phi, state) + gamma[:, None] * command[:, None]
        else:
            state = np.einsum("il,eld->eid", phi, state)
        if j >= steps - 1:
            total += float(np.sum(np.var(state[:, 0], axis=0, ddof=1)))
    return total


def simulated_variance_error(optimum: VarianceOptimum, episodes: int) -> float:
    """The standard deviation (m^2) of :func:`simulate_variance`'s estimate over seeds.

    The positions at knots N..N+H are Gaussian with covariance C_mm' = k^2 sum_j c_mj c_m'j
    u_j^2 per coordinate, so the sample variances s_m^2 over E episodes have
    Cov(s_m^2, s_m'^2) = 2 C_mm'^2 / (E - 1): the sum's standard deviation is
    sqrt(2 sum_c sum_mm' C_mm'^2 / (E - 1)), at most sqrt(2 / (E - 1)) of V.
    """
    episodes = checks.integer("episodes", episodes, 2)
    steps = optimum.steps
    gains = _knot_matrix(optimum.order, optimum.step, steps + optimum.hold_steps)
    gains = gains[steps:, 0, :steps]  # c_mj (H+1, N)
    total = 0.0
    for c in range(optimum.command.shape[1]):
        spread = optimum.noise**2 * optimum.command[:, c] ** 2
        covariance = (gains * spread) @ gains.T
        total += float(np.sum(covariance**2))
    return float(np.sqrt(2.0 * total / (episodes - 1)))


# --------------------------------------------------------------------------------------------
# Path measures
# --------------------------------------------------------------------------------------------


def path_curvature(path) -> float:
    """Max distance of the path from its start-end chord divided by the chord's length.

    ``path`` (m) of shape (T, dim), T >= 2 samples, start and end apart: the linearity index of
    Atkeson & Hollerbach (1985); 0 for a straight path.
    """
    path = checks.finite_array("path", path)
    if path.ndim != 2 or len(path) < 2:
        raise ValueError(f"path must have shape (T >= 2, dim), got {path.shape}")
    chord = path[-1] - path[0]
    length = float(np.linalg.norm(chord))
    if length == 0:
        raise ValueError("path must end away from its start (the chord has zero length)")
    relative = path - path[0]
    along = relative @ chord / length
    perpendicular = relative - along[:, None] * chord / length
    return float(np.linalg.norm(perpendicular, axis=1).max() / length)


def peak_to_mean_speed(velocity, duration: float, amplitude: float) -> float:
    """r = max |v| / (A / D), the peak-to-mean speed ratio (15/8 for minimum jerk).

    ``velocity`` (m/s) of shape (T, dim) sampled over the movement, ``duration`` D (s),
    ``amplitude`` A (m); ``envs.analytic.peak_to_mean_speed_ratio`` gives r of the order-n
    minimisers.
    """
    velocity = checks.finite_array("velocity", velocity)
    if velocity.ndim != 2:
        raise ValueError(f"velocity must have shape (T, dim), got {velocity.shape}")
    duration = checks.positive("duration", duration)
    amplitude = checks.positive("amplitude", amplitude)
    return float(np.linalg.norm(velocity, axis=1).max() * duration / amplitude)
