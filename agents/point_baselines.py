"""Baseline agents of the point-mass tasks: ``zero``, ``min_jerk``, ``feedback``, ``optimal``.

They act from observations alone (plus the task's published configuration: order, control
step, action scale and reward weights). The observation of :class:`envs.point_reach.PointReachEnv`
is the state error in units of the amplitude A and duration D, the time to go as a fraction of
D and 1/N; the chain of integrators is scale-invariant in those units, so every law below runs
with D = 1, A = 1 and step 1/N, and its input is mapped to the action by the action scale.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from agents.controllers import discrete_min_derivative_plan, replanning_control
from envs import checks
from envs.analytic import chain_integrator, cost_constant
from envs.costs import variance_step_weights
from envs.hypotheses import min_variance_command
from envs.memory import DEPARTURE_TOLERANCE, event_window, reach_direction
from envs.point_config import decode_observation
from envs.point_reach import PointReachConfig, peak_normalised_input
from envs.variants import TargetJump


def episode_starts(steps_left: np.ndarray, steps: np.ndarray, episode_start) -> np.ndarray:
    """Rows (B,) at an episode's first step: time to go 1, or SB3's ``episode_start`` flag."""
    first = np.asarray(steps_left) == np.asarray(steps)
    if episode_start is not None:
        flags = np.asarray(episode_start, dtype=bool)
        first = first | flags[np.arange(len(first)) % len(flags)]
    return first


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
        return decode_observation(observation, self.order, self.dim)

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
    cost is 1.002 J*). It is the feed-forward controller that Hoff & Arbib (1993) turned into
    feedback (docs/science.md#the-hoff-arbib-feedback-law): it does not see later target jumps
    or pushes.
    """

    name = "min_jerk"

    def __init__(self, config: PointReachConfig):
        super().__init__(config)
        self._plans: dict[int, np.ndarray] = {}

    def plan(self, error: np.ndarray, steps: int) -> np.ndarray:
        """The N held inputs (N, dim) from the state error (n, dim), in units of A and D."""
        return discrete_min_derivative_plan(self.order, error, 0.0, 1.0 / steps, steps)

    def normalised_input(self, observation, episode_start):
        error, steps_left, steps = self.decode(observation)
        out = np.zeros((observation.shape[0], self.dim))
        first = episode_starts(steps_left, steps, episode_start)
        for i in range(observation.shape[0]):
            if first[i] or i not in self._plans or len(self._plans[i]) != steps[i]:
                self._plans[i] = self.plan(error[i], int(steps[i]))
            k = int(steps[i] - steps_left[i])
            out[i] = self._plans[i][min(k, steps[i] - 1)]
        return out


class MinVarianceAgent(MinJerkAgent):
    """Harris & Wolpert's (1998) open-loop plan: the least endpoint variance, played back.

    From the first observation it plans the N held inputs that land at rest on the target
    (mean) with the least variance under signal-dependent noise summed over the end and the
    task's ``variance_hold`` (the closed form of ``envs.hypotheses.min_variance_command``),
    and plays them back without feedback: what the hypothesis predicts the movement to be.
    The environment's noise then spreads its endpoint as the closed form predicts
    (tests/test_costs.py). It applies to the variance tasks.
    """

    name = "min_variance"

    def plan(self, error: np.ndarray, steps: int) -> np.ndarray:
        return min_variance_command(self.order, error, steps, self.config.variance_hold_steps)


def _riccati(
    order: int,
    steps: int,
    cost_weight: float,
    terminal_weight: float,
    hold_steps: int | None = None,
    noise: float = 0.0,
):
    """The backward Riccati recursion of :func:`lq_solution`: (gains (N, n), P (N + 1, n, n)).

    ``hold_steps`` None scores the input's square (the jerk cost); an integer scores the
    endpoint variance over that hold (``envs.costs.variance_step_weights``). ``noise`` k
    makes the input u applied as u (1 + k eps): its expected cost adds k^2 u^2 Gamma^T P Gamma.
    """
    phi, gamma = chain_integrator(order, 1.0 / steps)
    if hold_steps is None:
        r = np.full(steps, cost_weight / (steps * cost_constant(order)))
    else:
        r = cost_weight * variance_step_weights(order, steps, hold_steps)
    spread = 1.0 + noise * noise
    p = terminal_weight * np.eye(order)
    gains = np.zeros((steps, order))
    values = np.zeros((steps + 1, order, order))
    values[steps] = p
    for k in range(steps - 1, -1, -1):
        pg = p @ gamma
        denominator = r[k] + spread * (gamma @ pg)
        gain = (pg @ phi) / denominator if denominator > 0 else np.zeros(order)
        gains[k] = gain
        closed = phi - np.outer(gamma, gain)
        p = phi.T @ p @ closed
        p = 0.5 * (p + p.T)
        values[k] = p
    return gains, values


@lru_cache(maxsize=256)
def lq_solution(
    order: int,
    steps: int,
    cost_weight: float,
    terminal_weight: float,
    hold_steps: int | None = None,
    noise: float = 0.0,
):
    """Finite-horizon LQ optimum of the point-mass reward, in units of A and D (per coordinate).

    Minimises sum_k cost_weight * u_k^2 (1/N) / C_n + terminal_weight * |e_N|^2 for the chain
    e_{k+1} = Phi e_k + Gamma u_k with step 1/N (Riccati recursion backwards from
    P_N = terminal_weight * I). Returns (gains (N, n), P_0 (n, n)): u_k = -gains[k] e_k and the
    least cost from e_0 is e_0^T P_0 e_0.

    The variance tasks (``hold_steps`` an integer) score cost_weight * q_k u_k^2 instead, q_k
    of ``envs.costs.variance_step_weights``; with command noise k (``noise``) each input is
    applied as u (1 + k eps) and the law minimises the expected cost (the LQ regulator with
    control-dependent noise: the certainty-equivalent law is not optimal there).
    """
    gains, values = _riccati(order, steps, cost_weight, terminal_weight, hold_steps, noise)
    p = values[0].copy()
    gains.setflags(write=False)
    p.setflags(write=False)
    return gains, p


@lru_cache(maxsize=256)
def jump_lq_solution(
    order: int,
    steps: int,
    cost_weight: float,
    terminal_weight: float,
    probabilities: tuple[float, ...],
    shift_mean: float,
    shift_square: float,
    side_square: float,
):
    """The optimum of the same reward when the target may jump (exact, in units of A and D).

    ``probabilities[j]`` (j = 0..N) is the chance that the target jumps when the step index
    becomes j; a jump moves the target by delta along the reach (E delta = ``shift_mean``,
    E delta^2 = ``shift_square``) and sideways by a zero-mean amount (E |side|^2 =
    ``side_square``), so the position error e^(0) drops by the move. After the jump nothing
    is random, and the optimum is :func:`lq_solution`'s law from the new error. Before it,
    the cost to go is quadratic with a linear term along the reach,
    V_k(e) = e^T S_k e + 2 s_k^T e + c_k (per axis, e along the reach; the sideways axes have
    no linear term), and the backward recursion mixes, at each step, the post-jump value
    E V^post_{k+1}(e - delta 1) with weight h_{k+1} (the chance of a jump at k + 1 given none
    so far) and V_{k+1} with weight 1 - h_{k+1}. Since the mode is known to an agent that
    remembers its observations (the jump moves the error), this is the optimum over all
    agents that do not foresee the jump.

    Returns (gains (N, n), offsets (N,), S_0, s_0, c_0 (reach axis), c_side_0): before the
    jump u_k = -gains[k] e_k - offsets[k] r along the reach direction r (unit, start to
    target) and -gains[k] e_k sideways; the least expected cost from an error e_0 along the
    reach is e_0^T S_0 e_0 + 2 s_0^T e_0 + c_0 + c_side_0.
    """
    steps = checks.integer("steps", steps, 1)
    phi, gamma = chain_integrator(order, 1.0 / steps)
    r = cost_weight / (steps * cost_constant(order))
    _, post = _riccati(order, steps, cost_weight, terminal_weight)
    p = np.asarray(probabilities, dtype=np.float64)
    if p.shape != (steps + 1,):
        raise ValueError(f"probabilities must have {steps + 1} entries, got {p.shape}")
    if not (np.all(np.isfinite(p)) and np.all(p >= 0) and p.sum() <= 1 + 1e-9):
        raise ValueError(f"probabilities must be finite, >= 0 and sum to <= 1, got {p!r}")
    for name, value in (("shift_square", shift_square), ("side_square", side_square)):
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    if not np.isfinite(shift_mean):
        raise ValueError(f"shift_mean must be finite, got {shift_mean!r}")
    survival = 1.0 - np.concatenate([[0.0], np.cumsum(p[1:])])  # P(no jump by step k)
    s_mat = terminal_weight * np.eye(order)
    s_vec = np.zeros(order)
    const, const_side = 0.0, 0.0
    unit = np.zeros(order)
    unit[0] = 1.0
    gains = np.zeros((steps, order))
    offsets = np.zeros(steps)
    for k in range(steps - 1, -1, -1):
        hazard = p[k + 1] / survival[k] if survival[k] > 1e-15 else 0.0
        pc = post[k + 1] @ unit
        mix = hazard * post[k + 1] + (1.0 - hazard) * s_mat
        lin = -hazard * shift_mean * pc + (1.0 - hazard) * s_vec
        mg = mix @ gamma
        denominator = r + gamma @ mg
        row = mg @ phi  # gamma^T M phi (M symmetric)
        b = gamma @ lin
        gain = row / denominator if denominator > 0 else np.zeros(order)
        offset = b / denominator if denominator > 0 else 0.0
        gains[k] = gain
        offsets[k] = offset
        s_mat = phi.T @ mix @ phi - np.outer(row, gain)
        s_mat = 0.5 * (s_mat + s_mat.T)
        s_vec = phi.T @ lin - row * offset
        const = hazard * shift_square * (unit @ pc) + (1.0 - hazard) * const - b * offset
        const_side = hazard * side_square * (unit @ pc) + (1.0 - hazard) * const_side
    for array in (gains, offsets, s_mat, s_vec):
        array.setflags(write=False)
    return gains, offsets, s_mat, s_vec, float(const), float(const_side)


def jump_solution(
    order: int,
    steps: int,
    cost_weight: float,
    terminal_weight: float,
    jump: TargetJump,
):
    """:func:`jump_lq_solution` for a task's published jump statistics (both families' draw)."""
    return jump_lq_solution(
        order,
        steps,
        cost_weight,
        terminal_weight,
        tuple(float(p) for p in jump.step_probabilities(steps)),
        *jump.shift_moments(),
    )


def optimal_action_gains(config: PointReachConfig, steps: int) -> np.ndarray:
    """The LQ optimum of ``config``'s plain reward as gains on the observation, in action units.

    The ``optimal`` agent's law on tasks without jumps (under jumps it hedges first, see
    :func:`jump_lq_solution`; under pushes it adds the cancellation of a seen pulse).

    (steps, order): the ``optimal`` agent's action on each axis at step k is
    ``sum_j gains[k, j] e^(j)`` (before clipping), with e^(j) the observation's error blocks;
    the same layout as ``AxisSharedPolicy.gain_schedule``.
    """
    gains, _ = lq_solution(config.cost_order, checks.integer("steps", steps, 1), *lq_costs(config))
    return -np.asarray(gains) / (config.action_scale * peak_normalised_input(config.cost_order))


def lq_costs(config: PointReachConfig) -> tuple[float, float, int | None, float]:
    """:func:`lq_solution`'s arguments after ``(order, steps)`` for ``config``'s reward."""
    weights = config.weights
    hold = config.variance_hold_steps if config.cost == "variance" else None
    return weights.cost_weight, weights.terminal_weight, hold, float(config.command_noise)


@dataclass
class EpisodeMemory:
    """What the ``optimal`` agent has seen of one row's episode so far."""

    steps: int
    #: The reach's direction at the start (for the hedge before a jump), None after a gap.
    reach: np.ndarray | None
    #: Whether the target has jumped (or the agent stopped hedging for it).
    jumped: bool = False
    #: Whether a push has shown, and the push's inputs still to come, one per step.
    seen: bool = False
    pushes: list = field(default_factory=list)
    #: The last step answered: its index, observed error, applied input, push and answer.
    step: int = -1
    error: np.ndarray | None = None
    input: np.ndarray | None = None
    push: np.ndarray | None = None
    value: np.ndarray | None = None


class OptimalAgent(PointAgent):
    """The exact optimum of the environment's own reward (finite-horizon LQ, Riccati).

    The point mass is linear and the reward quadratic up to the potential-based progress term,
    which adds a constant to every return; so on the plain task the LQ feedback u_k = -K_k e_k
    maximises the return, and :meth:`predicted_return` gives its value before the episode is
    run.

    It knows the task's published statistics and remembers what it saw in the episode:

    - ``target_jump``: it plays :func:`jump_lq_solution`, which hedges towards where the
      target is expected to be, until it sees the jump (the observed position error departs
      from the one its input predicts), then the nominal law to the new target;
    - ``perturbation``: a push adds the pulse's jerk to the agent's, and the reward scores the
      sum, so once the push is seen (the first pulse step moves the state off the prediction,
      which gives its direction and size) the rest of the pulse is known and cancelled: the
      sum plays the nominal law. Before it, the push's direction is symmetric, and the nominal
      law is the optimum (certainty equivalence); no agent can cancel the first step.

    That is the optimum of the expected return over every agent without foresight of the jump
    or push, up to the action's bound, which the LQ law ignores: its input is clipped there
    (the registered tasks stay below it, peak |action| 0.5-0.6 on the variants; a variant
    with a late jump window or a small action scale may not, and then it is not optimal).
    It assumes its inputs are applied as it computes them: noise added to its actions (as
    ``imitate_noise`` does) reads as a push within the pulse window.
    """

    name = "optimal"

    #: Departure (units of A and D) of the observed error from the predicted one that marks
    #: a jump or a push (``envs.memory``'s, which keeps the same memory for a policy).
    DEPARTURE_TOLERANCE = DEPARTURE_TOLERANCE

    def __init__(self, config: PointReachConfig):
        super().__init__(config)
        self._memory: dict[int, EpisodeMemory] = {}
        self._jump_solutions: dict[int, tuple] = {}
        self._chains: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._tracks = config.target_jump or config.perturbation
        if config.perturbation:
            profile = np.asarray(config.pulse_profile, dtype=np.float64)
            self._pulse_shape = profile / profile[0]

    def _solution(self, steps: int):
        return lq_solution(self.order, int(steps), *lq_costs(self.config))

    def _jump_solution(self, steps: int):
        """:func:`jump_solution` of this task, kept per episode length (it runs every step)."""
        if steps not in self._jump_solutions:
            cfg, weights = self.config, self.config.weights
            self._jump_solutions[steps] = jump_solution(
                self.order,
                int(steps),
                weights.cost_weight,
                weights.terminal_weight,
                cfg.target_jump,
            )
        return self._jump_solutions[steps]

    def _chain(self, steps: int):
        """(Phi, Gamma) of one step in units of D, kept per episode length."""
        if steps not in self._chains:
            self._chains[steps] = chain_integrator(self.order, 1.0 / steps)
        return self._chains[steps]

    def normalised_input(self, observation, episode_start):
        error, steps_left, steps = self.decode(observation)
        out = np.zeros((observation.shape[0], self.dim))
        first = episode_starts(steps_left, steps, episode_start)
        for i in range(observation.shape[0]):
            k = min(int(steps[i] - steps_left[i]), steps[i] - 1)
            if self._tracks:
                out[i] = self._tracked_input(i, error[i], k, int(steps[i]), bool(first[i]))
            else:
                gains, _ = self._solution(steps[i])
                out[i] = -gains[k] @ error[i]
        return out

    def _tracked_input(self, i: int, error: np.ndarray, k: int, steps: int, first: bool):
        """Input of row ``i`` at step ``k``, from what the row has seen since its episode began.

        The agent assumes its inputs are applied as it computed them (clipped to the action
        bound): a departure of the observed error from the prediction at a step where a jump
        or a push can first show is taken for one. Asked again for the same step and
        observation, it answers the same; met mid-episode without its memory (a gap), it
        plays the nominal law from there.
        """
        memory = self._memory.get(i)
        known = memory is not None and memory.steps == steps and not first
        if known and memory.step == k and np.array_equal(memory.error, error):
            return memory.value
        if first:
            reach = reach_direction(error[0])
            memory = EpisodeMemory(steps, reach)
        elif not known or memory.step != k - 1:
            memory = EpisodeMemory(steps, None, jumped=True, seen=True)
        else:
            phi, gamma = self._chain(steps)
            total = memory.input + memory.push
            departure = error - (phi @ memory.error + np.outer(gamma, total))
            tolerance = self.DEPARTURE_TOLERANCE
            cfg = self.config
            if cfg.perturbation and not memory.seen:
                lo, hi = event_window(cfg.perturbation.window, steps, 0, 1)
                # A jump moves only the position error; a push's first step moves them all.
                if lo <= k <= hi and np.abs(departure[-1]).max() > tolerance:
                    first_step = gamma @ departure / (gamma @ gamma)
                    memory.pushes = [first_step * c for c in self._pulse_shape[1:]]
                    memory.seen = True
                    departure = departure - np.outer(gamma, first_step)
            if cfg.target_jump and not memory.jumped:
                lo, hi = event_window(cfg.target_jump.window, steps, 1, 0)
                if lo <= k <= hi and np.abs(departure[0]).max() > tolerance:
                    memory.jumped = True
        push = memory.pushes.pop(0) if memory.pushes else np.zeros(self.dim)
        if self.config.target_jump and not memory.jumped:
            gains, offsets, *_ = self._jump_solution(steps)
            value = -gains[k] @ error - offsets[k] * memory.reach
        else:
            gains, _ = self._solution(steps)
            value = -gains[k] @ error
        value = value - push
        # What the environment applies (the action is clipped to [-1, 1]).
        applied = np.clip(value / self.input_per_action, -1.0, 1.0) * self.input_per_action
        memory.step, memory.error, memory.input = k, error.copy(), applied
        memory.push, memory.value = push, value
        self._memory[i] = memory
        return value

    def predicted_return(self, observation: np.ndarray) -> float:
        """The return this agent earns from a first observation.

        Exact on the plain task; under target jumps its expectation. A push's cost depends
        on the amplitude and duration in metres and seconds, which the observation does not
        give, so under pushes this is the return of an episode without one.
        """
        error, _, steps = self.decode(np.asarray(observation)[None])
        e = error[0]
        shaping = self.config.weights.progress_weight * float(np.linalg.norm(e[0]))
        if self.config.target_jump:
            _, _, s_mat, s_vec, const, const_side = self._jump_solution(int(steps[0]))
            along = e @ reach_direction(e[0])
            lq_cost = float(np.einsum("id,ij,jd->", e, s_mat, e)) + 2.0 * float(s_vec @ along)
            return shaping - lq_cost - const - const_side
        _, p = self._solution(steps[0])
        lq_cost = float(np.einsum("id,ij,jd->", e, p, e))
        return shaping - lq_cost


POINT_AGENTS = {
    cls.name: cls
    for cls in (MinJerkAgent, FeedbackAgent, OptimalAgent, ZeroAgent, MinVarianceAgent)
}
