"""Baseline agents of the point-mass tasks: ``zero``, ``min_jerk``, ``feedback``, ``optimal``.

They act from observations alone (plus the task's published configuration: order, control
step, action scale and reward weights). The observation of :class:`envs.point_reach.PointReachEnv`
is the state error in units of the amplitude A and duration D, the time to go as a fraction of
D and 1/N; the chain of integrators is scale-invariant in those units, so every law below runs
with D = 1, A = 1 and step 1/N, and its input is mapped to the action by the action scale.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np

from agents.controllers import discrete_min_derivative_plan, replanning_control
from envs import _checks
from envs.analytic import chain_integrator, cost_constant
from envs.point_reach import PointReachConfig, peak_normalised_input


class PointAgent:
    """Common part: decode observations, map normalised inputs to actions, SB3's ``predict``."""

    name = "base"

    def __init__(self, config: PointReachConfig):
        self.config = config
        self.order = config.cost_order
        self.dim = config.dim
        self.input_per_action = config.action_scale * peak_normalised_input(self.order)

    def decode(self, observation: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(error (B, n, dim), steps_left (B,), steps (B,)) from observations (B, obs_dim)."""
        n, dim = self.order, self.dim
        error = observation[:, : n * dim].astype(np.float64).reshape(-1, n, dim)
        steps = np.rint(1.0 / observation[:, -1].astype(np.float64)).astype(np.int64)
        steps_left = np.rint(observation[:, -2].astype(np.float64) * steps).astype(np.int64)
        return error, steps_left, steps

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's interface: actions for one observation (obs_dim,) or a batch (B, obs_dim)."""
        observation = np.asarray(observation)
        single = observation.ndim == 1
        batch = observation[None] if single else observation
        if episode_start is not None:
            episode_start = np.atleast_1d(np.asarray(episode_start, dtype=bool))
        inputs = self.normalised_input(batch, episode_start)
        # float64: a float32 cast would cost the plans their exactness (1e-9 m landings).
        actions = np.clip(inputs / self.input_per_action, -1.0, 1.0)
        return (actions[0] if single else actions), state

    def normalised_input(self, observation: np.ndarray, episode_start) -> np.ndarray:
        raise NotImplementedError


class ZeroAgent(PointAgent):
    """Does nothing: the floor of the score."""

    name = "zero"

    def normalised_input(self, observation, episode_start):
        return np.zeros((observation.shape[0], self.dim))


class FeedbackAgent(PointAgent):
    """Hoff & Arbib's law in its exact discrete form, re-planned from every observation.

    Each step applies the first input of the least-cost piecewise-constant plan that lands at
    rest on the current target (:func:`agents.controllers.replanning_control`): it follows
    target jumps and recovers from pushes.
    """

    name = "feedback"

    def normalised_input(self, observation, episode_start):
        error, steps_left, steps = self.decode(observation)
        out = np.zeros((len(steps), self.dim))
        horizon = np.stack([steps_left, steps], axis=1)
        groups, which = np.unique(horizon, axis=0, return_inverse=True)
        for g, (left, count) in enumerate(groups):
            rows = np.flatnonzero(which.ravel() == g)
            state = np.moveaxis(error[rows], 1, 0)  # (n, B, dim)
            out[rows] = replanning_control(self.order, state, 0.0, 1.0 / count, max(int(left), 1))
        return out


class MinJerkAgent(PointAgent):
    """The open-loop analytic plan, made from the first observation and played back.

    The plan is the exact minimum of the cost over the episode's N steps of held input that
    lands at rest on the target (the discrete form of the minimum-jerk quintic: with N = 50 its
    cost is 1.002 J*). It is the seed's feed-forward controller: it does not see later target
    jumps or pushes.
    """

    name = "min_jerk"

    def __init__(self, config: PointReachConfig):
        super().__init__(config)
        self._plans: dict[int, np.ndarray] = {}

    def normalised_input(self, observation, episode_start):
        error, steps_left, steps = self.decode(observation)
        out = np.zeros((observation.shape[0], self.dim))
        for i in range(observation.shape[0]):
            first = steps_left[i] == steps[i]
            if episode_start is not None and episode_start[i % len(episode_start)]:
                first = True
            if first or i not in self._plans or len(self._plans[i]) != steps[i]:
                self._plans[i] = discrete_min_derivative_plan(
                    self.order, error[i], 0.0, 1.0 / steps[i], int(steps[i])
                )
            k = int(steps[i] - steps_left[i])
            out[i] = self._plans[i][min(k, steps[i] - 1)]
        return out


@lru_cache(maxsize=256)
def lq_solution(order: int, steps: int, cost_weight: float, terminal_weight: float):
    """Finite-horizon LQ optimum of the point-mass reward, in units of A and D (per coordinate).

    Minimises sum_k cost_weight * u_k^2 (1/N) / C_n + terminal_weight * |e_N|^2 for the chain
    e_{k+1} = Phi e_k + Gamma u_k with step 1/N (Riccati recursion backwards from
    P_N = terminal_weight * I). Returns (gains (N, n), P_0 (n, n)): u_k = -gains[k] e_k and the
    least cost from e_0 is e_0^T P_0 e_0.
    """
    phi, gamma = chain_integrator(order, 1.0 / steps)
    r = cost_weight / (steps * cost_constant(order))
    p = terminal_weight * np.eye(order)
    gains = np.zeros((steps, order))
    for k in range(steps - 1, -1, -1):
        pg = p @ gamma
        denominator = r + gamma @ pg
        gain = (pg @ phi) / denominator if denominator > 0 else np.zeros(order)
        gains[k] = gain
        closed = phi - np.outer(gamma, gain)
        p = phi.T @ p @ closed
        p = 0.5 * (p + p.T)
    gains.setflags(write=False)
    p.setflags(write=False)
    return gains, p


def optimal_action_gains(config: PointReachConfig, steps: int) -> np.ndarray:
    """The LQ optimum of ``config``'s reward as gains on the observation, in action units.

    (steps, order): the ``optimal`` agent's action on each axis at step k is
    ``sum_j gains[k, j] e^(j)`` (before clipping), with e^(j) the observation's error blocks;
    the same layout as ``AxisSharedPolicy.gain_schedule``.
    """
    weights = config.weights
    gains, _ = lq_solution(
        config.cost_order,
        _checks.integer("steps", steps, 1),
        weights.cost_weight,
        weights.terminal_weight,
    )
    return -np.asarray(gains) / (config.action_scale * peak_normalised_input(config.cost_order))


class OptimalAgent(PointAgent):
    """The exact optimum of the environment's own reward (finite-horizon LQ, Riccati).

    The point mass is linear and the reward quadratic up to the potential-based progress term,
    which adds a constant to every return; so the LQ feedback u_k = -K_k e_k maximises the
    expected return, and :meth:`predicted_return` gives its value before the episode is run.
    On variants it is the optimum given what it sees (it does not know of future jumps or pushes).
    """

    name = "optimal"

    def _solution(self, steps: int):
        weights = self.config.weights
        return lq_solution(self.order, int(steps), weights.cost_weight, weights.terminal_weight)

    def normalised_input(self, observation, episode_start):
        error, steps_left, steps = self.decode(observation)
        out = np.zeros((observation.shape[0], self.dim))
        for i in range(observation.shape[0]):
            gains, _ = self._solution(steps[i])
            k = min(int(steps[i] - steps_left[i]), steps[i] - 1)
            out[i] = -gains[k] @ error[i]
        return out

    def predicted_return(self, observation: np.ndarray) -> float:
        """The return this agent will earn from a first observation (no jump or push)."""
        error, _, steps = self.decode(np.asarray(observation)[None])
        _, p = self._solution(steps[0])
        e = error[0]
        lq_cost = float(np.einsum("id,ij,jd->", e, p, e))
        shaping = self.config.weights.progress_weight * float(np.linalg.norm(e[0]))
        return shaping - lq_cost


POINT_AGENTS = {cls.name: cls for cls in (MinJerkAgent, FeedbackAgent, OptimalAgent, ZeroAgent)}
