"""The batched core of the point-mass task: B reaches stepped together, and their records.

:class:`PointReachBatch` draws, steps and scores B independent reaches at once; the single
environment (:class:`envs.point_reach.PointReachEnv`, B = 1 for its draws) and the vector
environment (:class:`envs.point_reach_vector.PointReachVectorEnv`) share it, so a seed gives
the same episodes in both. :func:`episode_metrics` and :func:`point_trajectory` turn recorded
episodes into ``info["metrics"]`` and ``info["trajectory"]``.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import numpy as np

from envs import checks
from envs.analytic import chain_integrator, derivative_name
from envs.costs import NOISE_CLIP, unit_min_variance, variance_step_weights
from envs.metrics import metric_keys, movement_metrics
from envs.point_config import PointReachConfig, peak_normalised_input
from envs.reaching import (
    POSITION_TOLERANCE,
    SPEED_TOLERANCE,
    EpisodeMetrics,
    EpisodeTrajectory,
    cost_normaliser,
    draw_uniforms,
    perpendicular_directions,
    reward_term_names,
    step_reward,
    terminal_scale,
    unit_directions,
)
from envs.variants import Draws, variant_metric_keys, variant_metrics


def episode_metrics(
    config: PointReachConfig,
    steps: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    start: np.ndarray,
    target: np.ndarray,
    cost: np.ndarray,
    returns: np.ndarray,
    clipped: np.ndarray,
    event_steps: dict[str, np.ndarray],
    variance: np.ndarray,
) -> dict[str, np.ndarray]:
    """Metrics of E finished episodes from their recorded states (E, T, dim), NaN padded.

    ``variance`` is each episode's endpoint variance over its optimum (``variance_ratio``).
    """
    h = config.control_step
    columns = np.arange(pos.shape[1])[None, :]
    t = np.where(columns <= steps[:, None], columns * h, np.nan)
    # A jump rotates the target about the start, so |target - start| is the initial amplitude.
    amplitude = np.linalg.norm(target - start, axis=-1)
    duration = steps * h
    result = movement_metrics(
        t,
        pos,
        vel,
        start,
        target,
        duration,
        cost,
        order=config.cost_order,
        position_tolerance=POSITION_TOLERANCE * amplitude,
        speed_tolerance=SPEED_TOLERANCE * 1.875 * amplitude / duration,
        returns=returns,
    )
    result["clipped_actions"] = np.asarray(clipped, dtype=np.float64)
    variance = np.asarray(variance, dtype=np.float64)
    result["variance_ratio"] = variance
    result["variance_cost"] = variance * variance_norm(config, amplitude, steps)
    result.update(variant_metrics(config, event_steps, h))
    return result


def variance_norm(config: PointReachConfig, amplitude, steps) -> np.ndarray:
    """The least endpoint variance (m^2) of reaches of ``amplitude`` (m) over ``steps``
    control steps under the task's command noise k: k^2 A^2 V_1 (``envs.costs``; 0 if k = 0).
    """
    n, hold = config.cost_order, config.variance_hold_steps
    lengths, which = np.unique(np.atleast_1d(steps), return_inverse=True)
    unit = np.array([unit_min_variance(n, int(s), hold) for s in lengths])[which.ravel()]
    return config.command_noise**2 * np.asarray(amplitude) ** 2 * unit


def episode_metric_keys(config: PointReachConfig) -> tuple[str, ...]:
    """The keys of :func:`episode_metrics` (and of ``info["metrics"]``) for ``config``."""
    return (
        metric_keys(config.cost_order)
        + ("clipped_actions", "variance_cost", "variance_ratio")
        + variant_metric_keys(config)
    )


def _metrics_values(arguments, scatter: tuple[np.ndarray, int] | None) -> dict[str, Any]:
    """Evaluate :func:`episode_metrics`: floats for one episode, or arrays scattered to copies.

    Scattered, each key ``k`` is followed by its mask ``_k`` (True at the copies whose episode
    ended), as Gymnasium's vector environments merge the infos of their copies.
    """
    values = episode_metrics(*(arguments() if callable(arguments) else arguments))
    if scatter is None:
        return {key: value[0].item() for key, value in values.items()}
    index, size = scatter
    mask = np.zeros(size, dtype=bool)
    mask[index] = True
    out = {}
    for key, value in values.items():
        full = np.zeros(size)
        full[index] = value
        out[key] = full
        out[f"_{key}"] = mask.copy()
    return out


def point_metrics(
    config: PointReachConfig,
    arguments,
    scatter: tuple[np.ndarray, int] | None = None,
    keys: tuple[str, ...] | None = None,
) -> EpisodeMetrics:
    """``info["metrics"]`` of :func:`episode_metrics`'s ``arguments`` (or a function of none
    that returns them): of Python floats for one episode (``scatter=None``), or of arrays of
    length ``scatter[1]`` holding the episodes at positions ``scatter[0]`` (zeros elsewhere),
    each with its mask ``_<key>``, in a vector environment.
    """
    if keys is None:  # the env's cached keys save their computation at every episode's end
        keys = episode_metric_keys(config)
    if scatter is not None:
        keys = tuple(name for key in keys for name in (key, f"_{key}"))
    return EpisodeMetrics(keys, partial(_metrics_values, arguments, scatter))


def single_episode_arguments(config, trajectory, target, summary) -> tuple:
    """:func:`episode_metrics` arguments for one episode of the single environment."""
    steps, start, cost, returns, clipped, event_steps, variance = summary
    return (
        config,
        np.array([steps]),
        trajectory["pos"][None],
        trajectory["vel"][None],
        start[None],
        np.asarray(target, dtype=np.float64)[None],
        np.array([cost]),
        np.array([returns]),
        np.array([clipped]),
        {switch: np.array([step]) for switch, step in event_steps.items()},
        np.array([variance]),
    )


#: The keys of ``info["trajectory"]``.
TRAJECTORY_KEYS = ("t", "pos", "vel", "acc", "jerk", "input", "target")


def _trajectory_arrays(samples: list, step: float, order: int, rows: int) -> dict[str, np.ndarray]:
    """The recorded (state, input, target) samples as the suite's trajectory arrays.

    ``rows`` rows each; the rows after the last sample are NaN.
    """
    count = len(samples)
    states = np.array([z for z, _, _ in samples]).transpose(0, 2, 1)  # (T, n, dim)
    nan_row = np.full(states.shape[2], np.nan)
    # The input (the n-th derivative) held over the step that starts at each sample.
    inputs = np.array([u for _, u, _ in samples[1:]] + [nan_row])
    derivatives = [states[:, k] for k in range(order)] + [inputs]  # orders 0..n
    missing = np.full_like(states[:, 0], np.nan)
    columns = {
        "t": np.arange(count) * step,
        "pos": derivatives[0],
        "vel": derivatives[1],
        "acc": derivatives[2],
        "jerk": derivatives[3] if order >= 3 else missing,  # piecewise linear for n = 2: undefined
        "input": inputs,
        "target": np.array([target for _, _, target in samples]),
    }
    if rows == count:
        return columns
    out = {}
    for key, values in columns.items():
        padded = np.full((rows,) + values.shape[1:], np.nan)
        padded[:count] = values
        out[key] = padded
    return out


def point_trajectory(samples: list, step: float, order: int, rows: int) -> EpisodeTrajectory:
    """``info["trajectory"]`` of one episode from its (state, input, target) samples.

    ``t`` (T,), ``pos``, ``vel``, ``acc``, ``jerk``, ``input`` (the n-th derivative held over
    the step that starts at each sample; NaN at the end) and ``target`` (T, dim), with
    T = ``rows`` = ``max_steps + 1``. For cost order 3 ``jerk`` is the input; for order 2 it
    is NaN (the jerk of a piecewise constant acceleration is a train of impulses).
    """
    return EpisodeTrajectory(
        TRAJECTORY_KEYS, partial(_trajectory_arrays, samples, step, order, rows)
    )


class PointReachBatch:
    """B independent point-mass reaches stepped together (B = 1 for the single environment).

    Holds physical state (SI units) of shape (B, n, dim): position, velocity, ..., the
    (n-1)-th derivative; the input is the n-th derivative held over each control step and the
    state is advanced by the exact zero-order-hold map of :func:`envs.analytic.chain_integrator`.
    """

    def __init__(self, config: PointReachConfig, copies: int, record: bool = True):
        self.config = config
        self.copies = copies
        self.record = record
        n, dim = config.cost_order, config.dim
        self.order, self.dim = n, dim
        self.phi, self.gamma = chain_integrator(n, config.control_step)
        self.peak_input = peak_normalised_input(n)
        #: What the cost term scores: the derivative's name, or the configuration's cost.
        self.cost_name = derivative_name(n) if config.cost == "jerk" else config.cost
        self.term_names = (f"reward_{self.cost_name}",) + reward_term_names(n)[1:]
        self.scores_variance = config.cost == "variance"
        self.noise_scale = config.command_noise
        #: Half-widths (n,) of the kick of the derivatives in units A/D^k; None: no kick.
        self.kick_bounds = config.kick_bounds() if config.kicks else None
        #: Per copy: the step after which its state is kicked (-1: none), and the kick of its
        #: derivatives 0..n-1 (n, B, dim), SI units.
        self.kick_step = np.full(copies, -1, dtype=np.int64)
        self.kick = np.zeros((n, copies, dim))
        self.pulse = config.pulse_profile if config.perturbation else np.zeros(0)
        max_steps = config.steps_for(config.duration_range[1])
        self.max_steps = max_steps
        self.state = np.zeros((n, copies, dim))  # derivative-major: one product per step
        self._transition = np.concatenate([self.phi, self.gamma[:, None]], axis=1)  # (n, n + 1)
        self._augmented = np.zeros((n + 1, copies, dim))  # (state; input)
        self.target = np.zeros((copies, dim))
        self.start = np.zeros((copies, dim))
        self.amplitude = np.ones(copies)
        self.duration = np.ones(copies)
        self.steps = np.ones(copies, dtype=np.int64)
        self.step_index = np.zeros(copies, dtype=np.int64)
        self.input_scale = np.ones(copies)
        self.scale = np.ones((n, copies, 1))
        self.cost_norm = np.ones(copies)
        self.cost_coef = np.ones(copies)  # -cost_weight * h / J_n: reward per unit |u|^2
        self.inv_steps = np.ones(copies)
        self.target_scaled = np.zeros((copies, dim))  # target / A, for the position error
        #: Variant switch -> the step of its event in each copy (-1: none this episode).
        self.event_steps = {
            variant.switch: np.full(copies, -1, dtype=np.int64) for variant in config.VARIANTS
        }
        self.jump_step = self.event_steps["target_jump"]
        self.jump_target = np.zeros((copies, dim))
        self.pulse_step = self.event_steps["perturbation"]
        self.pulse_direction = np.zeros((copies, dim))
        self.potential = np.zeros(copies)
        self.cost = np.zeros(copies)
        self.returns = np.zeros(copies)
        self.clipped = np.zeros(copies, dtype=np.int64)
        #: Per copy: the endpoint variance over its optimum so far, the weights q_j of its
        #: steps (``envs.costs.variance_step_weights``) times (D^n / A)^2, and the
        #: standard normal draws of its command noise (steps, dim), when there is noise.
        self.variance = np.zeros(copies)
        self.variance_norm = np.zeros(copies)  # m^2: the least variance (0 without noise)
        self.variance_weights = np.zeros((copies, max_steps))
        self.noise = np.zeros((copies, max_steps, dim)) if self.noise_scale > 0 else None
        self._rows = np.arange(copies)
        if record:
            # Position and velocity after every step, what the episode metrics need.
            self.recorded = np.full((copies, max_steps + 1, 2, dim), np.nan)

    # ---- episodes --------------------------------------------------------------------------

    def reset(
        self,
        index: np.ndarray,
        uniforms: np.ndarray,
        options: dict | None = None,
        noise: np.ndarray | None = None,
        kick: np.ndarray | None = None,
    ) -> None:
        """Start new episodes in copies ``index`` from their uniform draws (len(index), K).

        With command noise, ``noise`` holds each copy's standard normal draws
        (len(index), max_steps, dim) (:meth:`draw_noise`): the command u of step j is applied
        as u (1 + k eps_j), eps clipped to +-``NOISE_CLIP``. With a kick, ``kick`` holds each
        copy's uniforms of its kick's step and size (:meth:`draw_kick`).
        """
        cfg, dim = self.config, self.dim
        draws = Draws(uniforms)
        self.draws = draws  # of the copies ``index``: what a subclass's variant draws from
        lo, hi = cfg.amplitude_range
        amplitude = lo + (hi - lo) * draws.amplitude
        direction = unit_directions(dim, *draws.direction)
        slo, shi = cfg.start_range
        start = slo + (shi - slo) * draws.start(dim)
        n_lo = cfg.steps_for(cfg.duration_range[0])
        steps = n_lo + np.minimum(
            (draws.duration * (self.max_steps - n_lo + 1)).astype(np.int64), self.max_steps - n_lo
        )
        target = start + amplitude[:, None] * direction
        if options:
            start, target, steps = self._apply_options(options, start, target, steps, len(index))
            amplitude = np.linalg.norm(target - start, axis=-1)
        duration = steps * cfg.control_step
        count = len(index)
        if count == self.copies and np.array_equal(index, self._rows):
            index = slice(None)  # basic indexing is several times cheaper than fancy indexing
        self.start[index] = start
        self.target[index] = target
        self.amplitude[index] = amplitude
        self.duration[index] = duration
        self.steps[index] = steps
        self.step_index[index] = 0
        self.state[:, index] = 0.0
        self.state[0, index] = start
        if self.kick_bounds is not None:
            if kick is None:
                raise ValueError("kick must hold the episodes' draws when the state is kicked")
            n = self.order
            units = amplitude[:, None] / duration[:, None] ** np.arange(n)  # (B, n)
            draws_kick = np.full((count, n, dim), 0.5)  # 0.5: no kick of the position
            moving = kick[:, 1 : 1 + (n - 1) * dim].reshape(count, n - 1, dim)
            draws_kick[:, 1:] = moving
            if cfg.kick_position > 0:
                draws_kick[:, 0] = kick[:, 1 + (n - 1) * dim :]
            sizes = (2.0 * draws_kick - 1.0) * (self.kick_bounds * units)[:, :, None]
            self.kick[:, index] = sizes.transpose(1, 0, 2)
            self.kick_step[index] = cfg.kick_steps(kick[:, 0], steps)
            at_start = np.zeros(self.copies, dtype=bool)
            at_start[index] = self.kick_step[index] == 0
            self.state[:, at_start] += self.kick[:, at_start]
        self._augmented[:-1, index] = self.state[:, index]
        self.input_scale[index] = (
            cfg.action_scale * self.peak_input * amplitude / duration**self.order
        )
        self.scale[:, index, 0] = terminal_scale(self.order, amplitude, duration)
        self.cost_norm[index] = cost_normaliser(self.order, amplitude, duration)
        self.potential[index] = -1.0
        self.cost[index] = 0.0
        self.returns[index] = 0.0
        self.clipped[index] = 0
        if cfg.target_jump:
            reach = target - start
            length = np.linalg.norm(reach, axis=-1, keepdims=True)
            side = perpendicular_directions(reach / length, draws.plane) * length
            self.jump_step[index], self.jump_target[index] = cfg.target_jump.draw(
                draws, start, reach, steps, side
            )
        if cfg.perturbation:
            self.pulse_step[index] = cfg.perturbation.onset_steps(draws, steps)
            self.pulse_direction[index] = cfg.perturbation.directions(draws, dim)
        self.target_scaled[index] = self.target[index] * self.scale[0, index]
        self.cost_coef[index] = -cfg.weights.cost_weight * cfg.control_step / self.cost_norm[index]
        self.inv_steps[index] = 1.0 / steps
        self.variance[index] = 0.0
        hold = cfg.variance_hold_steps
        weights = np.zeros((count, self.max_steps))
        steps_rows = np.broadcast_to(steps, (count,))
        for n_steps in np.unique(steps_rows):  # one table per episode length
            rows = steps_rows == n_steps
            weights[rows, :n_steps] = variance_step_weights(self.order, int(n_steps), hold)
        weights *= ((duration**self.order / amplitude) ** 2)[:, None]
        self.variance_weights[index] = weights
        self.variance_norm[index] = variance_norm(cfg, amplitude, steps)
        if self.noise is not None:
            if noise is None:
                raise ValueError("noise must hold the episodes' draws when command_noise > 0")
            self.noise[index] = np.clip(noise, -NOISE_CLIP, NOISE_CLIP)
        if self.record:
            # No need to clear the rows: metrics read each episode up to its own length.
            self.recorded[index, 0] = self.state[:2, index].transpose(1, 0, 2)

    def episode_draws(
        self, rngs: list[np.random.Generator]
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """One episode's draws from each generator of ``rngs``, in the order every env takes
        them: its block of uniforms, then its command noise's (:meth:`draw_noise`) and its
        kick's (:meth:`draw_kick`); stacked (len(rngs), ...), None for those it has not.
        The arguments ``uniforms``, ``noise`` and ``kick`` of :meth:`reset`."""
        rows = [(draw_uniforms(rng), self.draw_noise(rng), self.draw_kick(rng)) for rng in rngs]
        uniforms, noise, kick = (
            None if column[0] is None else np.stack(column) for column in zip(*rows)
        )
        return uniforms, noise, kick

    def draw_noise(self, rng: np.random.Generator) -> np.ndarray | None:
        """One episode's standard normal noise draws (max_steps, dim) from ``rng``, drawn
        after its uniforms; None without command noise (nothing is drawn)."""
        if self.noise is None:
            return None
        return rng.standard_normal((self.max_steps, self.dim))

    def draw_kick(self, rng: np.random.Generator) -> np.ndarray | None:
        """One episode's uniforms of its kick from ``rng``, drawn after its command noise: the
        step, the derivatives 1..n-1 ((n - 1) dim) and, with ``kick_position``, the position
        (dim); None without a kick (nothing is drawn)."""
        if self.kick_bounds is None:
            return None
        position = self.dim if self.config.kick_position > 0 else 0
        return rng.random(1 + (self.order - 1) * self.dim + position)

    def _apply_options(self, options, start, target, steps, count):
        cfg = self.config
        unknown = set(options) - {"start", "target", "duration"}
        if unknown:
            raise ValueError(
                f"options may hold 'start', 'target' and 'duration', got {sorted(unknown)}"
            )
        reach = target - start  # the drawn reach: kept when only one end is fixed
        if "start" in options:
            start = self._option_point("start", options["start"], count)
            if "target" not in options:
                target = start + reach
        if "target" in options:
            target = self._option_point("target", options["target"], count)
            if "start" not in options:
                start = target - reach
        if "duration" in options:
            try:
                value = float(options["duration"])
            except (TypeError, ValueError) as error:
                raise ValueError(
                    f"options['duration'] must be a number of seconds, got {options['duration']!r}"
                ) from error
            duration = checks.positive("options['duration']", value)
            steps = np.full(count, cfg.steps_for(duration, "options['duration']"))
            if steps[0] > self.max_steps:
                raise ValueError(
                    f"options['duration'] must be <= duration_range max {cfg.duration_range[1]} s"
                )
            if cfg.perturbation:
                cfg.perturbation.check_fits(duration, "options['duration']")
        amplitude = np.linalg.norm(np.asarray(target) - np.asarray(start), axis=-1)
        if np.any(amplitude <= 0):
            raise ValueError("options['start'] and options['target'] must differ (amplitude > 0)")
        if cfg.perturbation and np.any(amplitude < cfg.amplitude_range[0]):
            raise ValueError(
                "with perturbation the amplitude must be >= amplitude_range min "
                f"{cfg.amplitude_range[0]} m"
            )
        return np.array(start, dtype=np.float64), np.array(target, dtype=np.float64), steps

    def _option_point(self, name: str, value, count: int) -> np.ndarray:
        """``options[name]``: a position of shape (dim,) (or (count, dim)), metres."""
        point = checks.finite_array(f"options['{name}']", value)
        dim = self.config.dim
        if point.shape == (dim,):
            return np.broadcast_to(point, (count, dim)).copy()
        if point.shape == (count, dim):
            return point.copy()
        raise ValueError(f"options['{name}'] must have shape ({dim},), got {point.shape}")

    # ---- stepping ----------------------------------------------------------------------------

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """Advance every copy one control step; returns (obs, reward, done, terms)."""
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (self.copies, self.dim):
            raise ValueError(
                f"action must have shape {(self.copies, self.dim)}, got {action.shape}"
            )
        # One pass in the common case: all entries in [-1, 1] (NaN fails the comparison).
        if np.abs(action).max() <= 1.0:
            clipped = action
            n_clipped = np.zeros(self.copies, dtype=np.int64)
        else:
            if not np.isfinite(action).all():
                raise ValueError("action must be finite (no NaN or inf)")
            clipped = np.clip(action, -1.0, 1.0)
            n_clipped = np.count_nonzero(clipped != action, axis=1)
        jerk = clipped * self.input_scale[:, None]
        k = self.step_index
        # The commanded input's square (the variance's); the applied one's after noise and push.
        squared_input = np.einsum("bd,bd->b", jerk, jerk)
        in_step = bool(k[0] == k[-1] and (k == k[0]).all())  # usually all copies are in step
        if in_step:  # then basic indexing reads a column, several times cheaper
            column: Any = (slice(None), min(int(k[0]), self.max_steps - 1))
        else:
            column = (self._rows, np.minimum(k, self.max_steps - 1))
        variance = self.variance_weights[column] * squared_input
        self.variance += variance
        if self.noise is not None:
            jerk = jerk * (1.0 + self.noise_scale * self.noise[column])
            squared_input = np.einsum("bd,bd->b", jerk, jerk)
        if self.config.perturbation:
            jerk = self._pushed(jerk, k)
            squared_input = np.einsum("bd,bd->b", jerk, jerk)
        # [Phi | Gamma] applied to (state; input) in one einsum (a BLAS matmul on these small
        # matrices costs more: it wakes its thread pool).
        self._augmented[-1] = jerk
        state = np.einsum("ij,jbd->ibd", self._transition, self._augmented)
        k = k + 1
        if self.kick_bounds is not None:
            kicked = k == self.kick_step
            if kicked.any():
                state[:, kicked] += self.kick[:, kicked]
        self._augmented[:-1] = state
        self.state = state
        self.step_index = k
        jumped = None
        if self.config.target_jump:
            jumped = k == self.jump_step
            if jumped.any():
                self.target[jumped] = self.jump_target[jumped]
                self.target_scaled[jumped] = self.target[jumped] * self.scale[0, jumped]
        step_cost = squared_input * self.config.control_step
        self.cost += step_cost
        done = k >= self.steps
        weights = self.config.weights
        error = state * self.scale
        error[0] -= self.target_scaled
        distance = np.sqrt(np.einsum("bd,bd->b", error[0], error[0]))
        potential = np.where(done, 0.0, -distance)
        if self.scores_variance:
            reward_cost = -weights.cost_weight * variance
            step_cost = variance * self.variance_norm
        else:
            reward_cost = squared_input * self.cost_coef
        reward_progress = weights.progress_weight * (potential - self.potential)
        self.potential = potential
        if done.any():
            squared = np.einsum("kbd,kbd->b", error, error)
            reward_terminal = np.where(done, -weights.terminal_weight * squared, 0.0)
        else:
            reward_terminal = np.zeros(self.copies)
        reward = step_reward(reward_cost, reward_terminal, reward_progress)
        self.returns += reward
        self.clipped += n_clipped
        obs = self._observation(error, k)
        if self.record:
            self._record(state, k, in_step)
        terms = {
            self.term_names[0]: reward_cost,
            "reward_terminal": reward_terminal,
            "reward_progress": reward_progress,
            f"{self.cost_name}_cost": step_cost,
            "clipped_actions": n_clipped,
        }
        if jumped is not None:
            terms["target_jumped"] = jumped
        return obs, reward, done, terms

    def _pushed(self, jerk: np.ndarray, k: np.ndarray) -> np.ndarray:
        """``jerk`` plus the pulse's jerk in the copies where it acts at step ``k``."""
        offset = k - self.pulse_step
        active = (offset >= 0) & (offset < len(self.pulse))
        if not active.any():
            return jerk
        push = self.pulse[np.clip(offset, 0, len(self.pulse) - 1)][:, None] * self.pulse_direction
        return jerk + np.where(active[:, None], push, 0.0)

    def _record(self, state: np.ndarray, k: np.ndarray, in_step: bool) -> None:
        """Position and velocity of every copy at its own step index k (1..steps); ``in_step``:
        every copy is at the same k."""
        if in_step:
            self.recorded[:, min(int(k[0]), self.max_steps)] = state[:2].transpose(1, 0, 2)
        else:
            self.recorded[self._rows, np.minimum(k, self.max_steps)] = state[:2].transpose(1, 0, 2)

    def observation(self, index: np.ndarray | None = None) -> np.ndarray:
        """Observations of the copies ``index`` (all by default), shape (len, n * dim + 2)."""
        index = slice(None) if index is None else index
        scale = self.scale[:, index]
        error = self.state[:, index] * scale
        error[0] -= self.target_scaled[index]
        return self._observation(error, self.step_index[index], index)

    def _observation(self, error: np.ndarray, k: np.ndarray, index=slice(None)) -> np.ndarray:
        copies = error.shape[1]
        obs = np.empty((copies, self.order * self.dim + 2), dtype=np.float32)
        obs[:, :-2].reshape(copies, self.order, self.dim)[:] = error.transpose(1, 0, 2)
        inv_steps = self.inv_steps[index]
        obs[:, -2] = 1.0 - k * inv_steps
        obs[:, -1] = inv_steps
        return obs

    # ---- episode summary ---------------------------------------------------------------------

    def metrics(self, index: np.ndarray) -> EpisodeMetrics:
        """``info["metrics"]`` of the episodes in copies ``index`` (at their last step; lazy).

        The arrays are copied now, so later steps and resets do not change the result.
        """
        if not self.record:
            raise RuntimeError("metrics need the recorded trajectory (record=True)")
        if len(index) == self.copies and np.array_equal(index, self._rows):
            # All episodes end together (the usual case): hand over the buffer, take a new one.
            recorded, self.recorded = self.recorded, np.empty_like(self.recorded)
        else:
            recorded = self.recorded[index]
        arguments = (
            self.config,
            self.steps[index],
            recorded[:, :, 0],
            recorded[:, :, 1],
            self.start[index],
            self.target[index],
            self.cost[index],
            self.returns[index],
            self.clipped[index],
            {switch: steps[index] for switch, steps in self.event_steps.items()},
            self.variance[index],
        )
        return point_metrics(self.config, arguments, (np.asarray(index), self.copies))
