"""Point-mass reaching: a chain of integrators in 1-3 D, scored by the cost of its n-th derivative.

The single environment :class:`PointReachEnv` and the vector environment
:class:`envs.point_reach_vector.PointReachVectorEnv` share one batched core,
:class:`PointReachBatch`, so a seed gives the same episodes in both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from math import factorial
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs import checks, point_render
from envs.analytic import chain_integrator, derivative_name, min_derivative_shape
from envs.metrics import metric_keys, movement_metrics
from envs.reaching import (  # noqa: F401  (MAX_STEPS: re-exported)
    MAX_STEPS,
    POSITION_TOLERANCE,
    SPEED_TOLERANCE,
    EpisodeMetrics,
    EpisodeTrajectory,
    HorizonSpec,
    RewardWeights,
    control_steps,
    cost_normaliser,
    draw_uniforms,
    perpendicular_directions,
    reward_term_names,
    step_reward,
    terminal_scale,
    unit_directions,
)
from envs.task_config import KeywordConfig
from envs.variants import Draws, ForcePulse, TargetJump, variant_metric_keys

#: Default amplitude range (m) of a reach.
AMPLITUDE_RANGE = (0.05, 0.30)
#: Default range (m) of each coordinate of the start position.
START_RANGE = (-0.10, 0.10)
#: Default movement duration (s).
DURATION = 0.5
#: Default control step (s): the action is held constant over it.
CONTROL_STEP = 0.01
#: Mass (kg) of the point that a perturbation force pushes.
POINT_MASS = 1.0


def peak_normalised_input(order: int) -> float:
    """max over s of |P_n^(n)(s)|: peak optimal input in units A/D^n (60 for jerk)."""
    s = np.linspace(0.0, 1.0, 2001)
    return float(np.abs(min_derivative_shape(order, s)[order]).max())


@dataclass(frozen=True)
class PointReachConfig(KeywordConfig):
    """Validated constructor arguments of the point-mass task (see :class:`PointReachEnv`).

    ``target_jump`` and ``perturbation`` hold the task's variants (or None);
    :meth:`from_kwargs` builds the configuration from the environment's flat keywords.
    """

    WEIGHTS: ClassVar[RewardWeights] = RewardWeights(terminal_weight=1000.0)
    VARIANTS: ClassVar[tuple] = (TargetJump(), ForcePulse(force=1.0))

    dim: int = 2
    cost_order: int = 3
    amplitude_range: tuple[float, float] = AMPLITUDE_RANGE
    start_range: tuple[float, float] = START_RANGE
    duration_range: tuple[float, float] = (DURATION, DURATION)
    control_step: float = CONTROL_STEP
    action_scale: float = 2.0
    weights: RewardWeights = WEIGHTS
    target_jump: TargetJump | None = None
    perturbation: ForcePulse | None = None

    def __post_init__(self) -> None:
        checks.integer("dim", self.dim, 1, 3)
        checks.order(self.cost_order, "cost_order")
        lo, hi = checks.interval("amplitude_range", self.amplitude_range, 0.0)
        if lo <= 0:
            raise ValueError(f"amplitude_range must have min > 0, got {self.amplitude_range!r}")
        checks.interval("start_range", self.start_range)
        dlo, dhi = checks.interval("duration_range", self.duration_range, 0.0)
        h = checks.positive("control_step", self.control_step)
        if dlo <= 0:
            raise ValueError(f"duration_range must have min > 0, got {self.duration_range!r}")
        self.steps_for(dlo, "duration_range")
        self.steps_for(dhi, "duration_range")
        checks.positive("action_scale", self.action_scale)
        if not isinstance(self.weights, RewardWeights):
            raise ValueError(f"weights must be a RewardWeights, got {self.weights!r}")
        self.check_variants()
        if self.target_jump and self.dim < 2:
            raise ValueError("target_jump needs dim 2 or 3 (the target jumps sideways)")
        pulse = self.perturbation
        if pulse:
            if self.cost_order != 3:
                raise ValueError("perturbation needs cost_order 3 (a force pulse has finite jerk)")
            for name, value in (
                ("perturbation_ramp", pulse.ramp),
                ("perturbation_hold", pulse.hold),
            ):
                if abs(value / h - round(value / h)) > 1e-9:
                    raise ValueError(f"{name} must be a whole number of control steps ({h} s)")
            for duration in (dlo, dhi):
                pulse.check_fits(duration, "duration_range")

    def steps_for(self, duration: float, name: str = "duration") -> int:
        """Number of control steps of a movement of ``duration`` s (a whole number >= order)."""
        return control_steps(duration, self.control_step, name, self.cost_order)

    @property
    def max_steps(self) -> int:
        """Control steps of the longest episode (``duration_range`` max): the horizon."""
        return self.steps_for(self.duration_range[1])

    @property
    def pulse_profile(self) -> np.ndarray:
        """Jerk (m/s^3) that the trapezoidal force pulse adds at each step (unit direction)."""
        pulse = self.perturbation
        ramp = round(pulse.ramp / self.control_step)
        hold = round(pulse.hold / self.control_step)
        slope = pulse.force / (POINT_MASS * pulse.ramp)
        return np.concatenate([np.full(ramp, slope), np.zeros(hold), np.full(ramp, -slope)])

    def observation_bounds(self) -> np.ndarray:
        """Finite bounds on |e_k| (dimensionless state error) that no action sequence can leave.

        In units of A and D, |u| <= U = action_scale * peak and the pulse adds at most W, so
        |e_k(t)| <= E_k + (U + W) / (n - k)! over t <= 1, with E_0 = 1 (3 after a jump).
        """
        n = self.cost_order
        drive = self.action_scale * peak_normalised_input(n)
        if self.perturbation:
            worst = (
                self.perturbation.force
                / (POINT_MASS * self.perturbation.ramp)
                * self.duration_range[1] ** 3
                / self.amplitude_range[0]
            )
            drive += worst
        start_error = 3.0 if self.target_jump else 1.0
        bounds = [start_error + drive / factorial(n)]
        bounds += [drive / factorial(n - k) for k in range(1, n)]
        for k in range(n):  # E_0 carried into higher derivatives adds nothing (rest start)
            bounds[k] = bounds[k] * 1.5 + 1.0  # margin for round-off and float32
        return np.asarray(bounds)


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
    jump_step: np.ndarray,
    pulse_step: np.ndarray,
) -> dict[str, np.ndarray]:
    """Metrics of E finished episodes from their recorded states (E, T, dim), NaN padded."""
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
    if config.target_jump:
        result.update(config.target_jump.metrics(jump_step, h))
    if config.perturbation:
        result.update(config.perturbation.metrics(pulse_step, h))
    return result


def episode_metric_keys(config: PointReachConfig) -> tuple[str, ...]:
    """The keys of :func:`episode_metrics` (and of ``info["metrics"]``) for ``config``."""
    return metric_keys(config.cost_order) + ("clipped_actions",) + variant_metric_keys(config)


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
    config: PointReachConfig, arguments, scatter: tuple[np.ndarray, int] | None = None
) -> EpisodeMetrics:
    """``info["metrics"]`` of :func:`episode_metrics`'s ``arguments`` (or a function of none
    that returns them): of Python floats for one episode (``scatter=None``), or of arrays of
    length ``scatter[1]`` holding the episodes at positions ``scatter[0]`` (zeros elsewhere),
    each with its mask ``_<key>``, in a vector environment.
    """
    keys = episode_metric_keys(config)
    if scatter is not None:
        keys = tuple(name for key in keys for name in (key, f"_{key}"))
    return EpisodeMetrics(keys, partial(_metrics_values, arguments, scatter))


def _single_episode_arguments(config, trajectory, target, summary) -> tuple:
    """:func:`episode_metrics` arguments for one episode of the single environment."""
    steps, start, cost, returns, clipped, jump_step, pulse_step = summary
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
        np.array([jump_step]),
        np.array([pulse_step]),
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
        self.cost_name = derivative_name(n)
        self.term_names = reward_term_names(n)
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
        self.jump_step = np.full(copies, -1, dtype=np.int64)
        self.jump_target = np.zeros((copies, dim))
        self.pulse_step = np.full(copies, -1, dtype=np.int64)
        self.pulse_direction = np.zeros((copies, dim))
        self.potential = np.zeros(copies)
        self.cost = np.zeros(copies)
        self.returns = np.zeros(copies)
        self.clipped = np.zeros(copies, dtype=np.int64)
        self._rows = np.arange(copies)
        if record:
            # Position and velocity after every step, what the episode metrics need.
            self.recorded = np.full((copies, max_steps + 1, 2, dim), np.nan)

    # ---- episodes --------------------------------------------------------------------------

    def reset(self, index: np.ndarray, uniforms: np.ndarray, options: dict | None = None) -> None:
        """Start new episodes in copies ``index`` from their uniform draws (len(index), K)."""
        cfg, dim = self.config, self.dim
        draws = Draws(uniforms)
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
        if self.record:
            # No need to clear the rows: metrics read each episode up to its own length.
            self.recorded[index, 0] = self.state[:2, index].transpose(1, 0, 2)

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
        if self.config.perturbation:
            offset = k - self.pulse_step
            active = (offset >= 0) & (offset < len(self.pulse))
            if active.any():
                jerk = jerk + np.where(
                    active[:, None],
                    self.pulse[np.clip(offset, 0, len(self.pulse) - 1)][:, None]
                    * self.pulse_direction,
                    0.0,
                )
        # [Phi | Gamma] applied to (state; input) in one einsum (a BLAS matmul on these small
        # matrices costs more: it wakes its thread pool).
        self._augmented[-1] = jerk
        state = np.einsum("ij,jbd->ibd", self._transition, self._augmented)
        self._augmented[:-1] = state
        self.state = state
        k = k + 1
        self.step_index = k
        jumped = None
        if self.config.target_jump:
            jumped = k == self.jump_step
            if jumped.any():
                self.target[jumped] = self.jump_target[jumped]
                self.target_scaled[jumped] = self.target[jumped] * self.scale[0, jumped]
        squared_input = np.einsum("bd,bd->b", jerk, jerk)
        step_cost = squared_input * self.config.control_step
        self.cost += step_cost
        done = k >= self.steps
        weights = self.config.weights
        error = state * self.scale
        error[0] -= self.target_scaled
        distance = np.sqrt(np.einsum("bd,bd->b", error[0], error[0]))
        potential = np.where(done, 0.0, -distance)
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
            # Every copy records at its own step index k (1..steps); usually they are in step.
            if k[0] == k[-1] and (k == k[0]).all():
                self.recorded[:, min(int(k[0]), self.max_steps)] = state[:2].transpose(1, 0, 2)
            else:
                self.recorded[self._rows, np.minimum(k, self.max_steps)] = state[:2].transpose(
                    1, 0, 2
                )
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
            self.jump_step[index],
            self.pulse_step[index],
        )
        return point_metrics(self.config, arguments, (np.asarray(index), self.copies))


class PointReachEnv(HorizonSpec, gym.Env):
    """Reach a target with a point in 1-3 D whose n-th position derivative is the action.

    ## Description
    A point of mass 1 kg moves in ``dim`` dimensions as a chain of ``cost_order`` integrators
    (default 3: the state is position, velocity and acceleration, the action is jerk;
    ``cost_order=2`` makes the action an acceleration, 4 a snap). The action is held constant
    over each control step and the state is advanced by the exact solution, so the cost of a
    step is exactly ``|u|^2 h``. Each episode asks for a reach from a start to a target in a
    movement time D; the reward scores the integrated squared n-th derivative against the
    analytic optimum C_n A^2 / D^(2n-1) (720 A^2/D^5 for jerk, Hogan 1984) and the error of the
    final state. The exact optimum of this reward is known (agent ``optimal``), and so is the
    discrete limit of any stepped controller (``envs.analytic.discrete_min_jerk_cost``).

    ## Action Space
    ``Box(-1, 1, (dim,), float32)``: the n-th derivative in units of
    ``action_scale * P_n^(n)(0) * A / D^n`` (for jerk, ``action_scale * 60 A/D^3``, twice the
    peak jerk of the minimum-jerk reach at the default ``action_scale=2``). Actions outside
    [-1, 1] are clipped; ``info["clipped_actions"]`` counts the clipped components. A NaN or
    infinite action raises ``ValueError``.

    ## Observation Space
    ``Box(float32)`` of size ``cost_order * dim + 2``: the state error relative to the current
    target, ``(x^(k) - target^(k)) D^k / A`` for k = 0..n-1 (position, velocity, acceleration
    for jerk; each block ``dim`` long; the target is at rest), then the time to go as a
    fraction of D (1 at the start, 0 at the end), then the control step as a fraction of D
    (1/N for an episode of N steps; constant within an episode, it tells a controller the
    horizon when durations vary). A is the episode's initial amplitude. The
    bounds are finite: no action sequence can leave them (``PointReachConfig.observation_bounds``).
    This is the state an optimal controller needs: the observation is Markov.

    ## Rewards
    ``reward = reward_<cost> + reward_terminal + reward_progress`` (``reward_jerk`` for jerk):
    - ``reward_jerk = -cost_weight * |u|^2 h / (C_n A^2 / D^(2n-1))``, every step;
    - ``reward_terminal = -terminal_weight * sum_k |x^(k) - target^(k)|^2 (D^k/A)^2``, last step;
    - ``reward_progress = progress_weight * (Phi(s') - Phi(s))`` with ``Phi = -|x - target|/A`` and
      ``Phi = 0`` once the episode ends: potential-based shaping, which adds the constant
      ``progress_weight * |x_0 - target|/A`` to every return and keeps the optimal policy.
    ``info`` carries the three terms, the raw cost of the step ``<cost>_cost``
    (``jerk_cost``, m^2/s^5) and ``clipped_actions``; at the last step ``info["metrics"]``
    (``jerk_cost``, ``jerk_ratio``, ``endpoint_error``, ``terminal_speed``, ``success``,
    ``movement_time``, ``peak_speed``, ``peak_speed_ratio``, ``max_path_deviation``, ``ldlj``,
    ``sparc``, ``amplitude``, ``duration``, ``return``, ``clipped_actions``; for other orders
    ``snap_cost``/``snap_ratio`` etc.), a dict of Python floats (JSON-serialisable), and
    ``info["trajectory"]``, a dict of arrays (:class:`EpisodeTrajectory`); both are computed
    when first read (:class:`envs.reaching.LazyDict`). ``success`` means an endpoint error
    <= 1% of A and a terminal speed <= 5% of 1.875 A/D.

    ## Starting State
    At rest at a start drawn uniformly in ``start_range`` per coordinate; the target lies at
    a distance drawn uniformly in ``amplitude_range`` in a uniformly drawn direction; the
    duration is drawn uniformly (in whole control steps) from ``duration_range``.
    ``reset(options={"start": ..., "target": ..., "duration": ...})`` fixes any of them
    (metres, seconds), e.g. Hogan's example ``{"start": [0.0], "target": [0.1],
    "duration": 0.5}`` in 1-D.

    ## Episode End
    The episode terminates at t = D (``round(D / control_step)`` steps); the terminal term
    scores the state there (there is no hold period). ``max_episode_steps`` is the longest
    episode that ``duration_range`` allows (50 steps for the registered tasks); the env's
    ``spec`` (set by ``gym.make``) carries it, and no time limit cuts an episode short.

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a ``(height, width, 3)`` uint8 frame
    drawn with numpy (about 0.05-0.1 ms a frame at 256 x 256): the straight start-target
    line (grey), the start (small grey disc), the target (green; after a jump the pre-jump
    target stays as a pale ring), the path of the hand so far (blue) and the hand (red), with
    the push of a perturbation as a dark red line from the hand while it lasts. 1-D reaches
    lie on a horizontal line, 2-D ones in the plane (y up), 3-D ones are projected
    orthographically (azimuth 30 deg, elevation 20 deg). The view is fixed for the episode:
    centred on the start, 2.5 amplitudes wide, so it shows every jumped target and gives away
    none before its jump. ``render_mode="human"`` shows the frames in a matplotlib window at
    every step and reset; it needs a display and an interactive matplotlib backend
    (``RuntimeError`` otherwise). With ``render_mode=None`` nothing is drawn or recorded for
    rendering.

    ## Copies
    The environment pickles, deep-copies and cloudpickles (``gym.make``'s wrappers included);
    the copy continues the episode exactly (the same state, draws and rewards), and a render
    window is not copied (the copy opens its own).

    ## Arguments
    - ``dim=2``: 1, 2 or 3 dimensions.
    - ``cost_order=3``: n in 2..6, the derivative that is the action and that is scored.
    - ``amplitude_range=(0.05, 0.3)``: reach distances (m), min > 0.
    - ``start_range=(-0.1, 0.1)``: range (m) of each start coordinate.
    - ``duration_range=(0.5, 0.5)``: movement durations (s), whole control steps.
    - ``control_step=0.01``: the control step h (s).
    - ``action_scale=2.0``: action 1 means ``action_scale`` times the optimum's peak input.
    - ``cost_weight=1.0``, ``terminal_weight=1000.0``, ``progress_weight=1.0``: reward weights
      (>= 0).
    - ``target_jump=False``: at a step drawn uniformly in ``jump_window=(0.1, 0.4)`` (fractions
      of D) the target jumps to the start-target vector rotated by an angle drawn from
      ``jump_angle_range_deg=(30.0, 90.0)`` (either sign); ``info["target_jumped"]`` is True
      on that step and ``info["metrics"]["jump_time"]`` (s) says when. Needs dim >= 2.
      ``jump_probability=1.0``: the fraction of episodes whose target jumps; the others are
      catch trials, as in double-step experiments (``jump_time`` is NaN there), so a policy
      cannot bank on the jump.
    - ``perturbation=False``: a trapezoidal force pulse of ``perturbation_force=1.0`` N on the
      1 kg point in a uniformly drawn direction, ramping up over ``perturbation_ramp=0.02`` s,
      holding ``perturbation_hold=0.03`` s and ramping down, starting at a step drawn in
      ``perturbation_window=(0.1, 0.5)`` (fractions of D); ``info["metrics"]["perturbation_time"]``
      (s) says when. The pulse's jerk counts in the cost. Needs cost_order 3.
    - ``render_mode=None``: ``None``, ``"rgb_array"`` or ``"human"`` (see Rendering).
    - ``width=256``, ``height=256``: frame size (pixels), 16..4096 each.

    ## Version History
    - v0: initial version.
    """

    #: ``render_fps`` is 1 / control_step (100 by default) on each instance.
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(
        self,
        dim: int = 2,
        cost_order: int = 3,
        amplitude_range: tuple[float, float] = AMPLITUDE_RANGE,
        start_range: tuple[float, float] = START_RANGE,
        duration_range: tuple[float, float] = (DURATION, DURATION),
        control_step: float = CONTROL_STEP,
        action_scale: float = 2.0,
        cost_weight: float = 1.0,
        terminal_weight: float = 1000.0,
        progress_weight: float = 1.0,
        target_jump: bool = False,
        jump_window: tuple[float, float] = (0.1, 0.4),
        jump_angle_range_deg: tuple[float, float] = (30.0, 90.0),
        jump_probability: float = 1.0,
        perturbation: bool = False,
        perturbation_force: float = 1.0,
        perturbation_window: tuple[float, float] = (0.1, 0.5),
        perturbation_ramp: float = 0.02,
        perturbation_hold: float = 0.03,
        render_mode: str | None = None,
        width: int = 256,
        height: int = 256,
    ):
        # The constructor's arguments, as given: what a copy is rebuilt from.
        self._init_kwargs = {key: value for key, value in locals().items() if key != "self"}
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        self._width = checks.integer("width", width, 16, 4096)
        self._height = checks.integer("height", height, 16, 4096)
        self.config = PointReachConfig.from_env_kwargs(self._init_kwargs)
        # The single env keeps its own scalar state and trajectory; the batch draws episodes.
        self._batch = PointReachBatch(self.config, 1, record=False)
        bounds = np.repeat(self.config.observation_bounds(), dim)
        high = np.concatenate([bounds, [1.0, 1.0 / self.config.cost_order]]).astype(np.float32)
        low = np.concatenate([-bounds, [0.0, 0.0]]).astype(np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (dim,), dtype=np.float32)
        self._index = np.zeros(1, dtype=np.int64)
        self._needs_reset = True
        self._dim, self._order, self._h = dim, self.config.cost_order, self.config.control_step
        phi, gamma = self._batch.phi, self._batch.gamma
        self._c2, self._c3 = self._h**2 / 2, self._h**3 / 6
        # Row r of the exact update: z_r += sum_j phi[r, j] z_j (j > r) + gamma[r] u.
        self._update = [
            ([(j, float(phi[r, j])) for j in range(r + 1, self._order)], float(gamma[r]))
            for r in range(self._order)
        ]
        self._pulse = self._batch.pulse.tolist()
        weights = self.config.weights
        self._cost_weight = weights.cost_weight
        self._terminal_weight = weights.terminal_weight
        self._progress_weight = weights.progress_weight
        self._term_names = self._batch.term_names
        self._cost_key = f"{self._batch.cost_name}_cost"
        self._trajectory_rows = self.config.max_steps + 1
        fps = 1.0 / self._h
        self.metadata = {**self.metadata, "render_fps": round(fps) if _whole(fps) else fps}
        self._canvas: point_render.Canvas | None = None
        self._window = None

    @property
    def cost_order(self) -> int:
        return self.config.cost_order

    @property
    def max_episode_steps(self) -> int:
        """Control steps of the longest episode (``duration_range`` max): the horizon."""
        return self.config.max_steps

    @property
    def control_step(self) -> float:
        return self.config.control_step

    def step(self, action):
        # A scalar twin of PointReachBatch.step (tested to agree step by step): for one copy,
        # plain Python floats are several times faster than numpy on arrays of 2-18 numbers.
        if self._needs_reset:
            raise RuntimeError("call reset() before step(); the episode has ended")
        if type(action) is np.ndarray and action.ndim == 1:
            values = action.tolist()
        else:
            values = np.asarray(action, dtype=np.float64).ravel().tolist()
        dim, n = self._dim, self._order
        if len(values) != dim:
            raise ValueError(f"action must have {dim} components, got {len(values)}")
        clipped = 0
        scale = self._input_scale
        jerk = []
        for value in values:
            if not -1.0 <= value <= 1.0:
                if not math.isfinite(value):
                    raise ValueError(f"action must be finite (no NaN or inf), got {values}")
                value = 1.0 if value > 0 else -1.0
                clipped += 1
            jerk.append(value * scale)
        k = self._k
        if self._pulse_step >= 0:
            offset = k - self._pulse_step
            if 0 <= offset < len(self._pulse):
                push = self._pulse[offset]
                jerk = [u + push * w for u, w in zip(jerk, self._pulse_direction)]
        # State: one tuple (x, x', ..., x^(n-1)) per coordinate; exact zero-order-hold update.
        h = self._h
        if n == 3:
            c2, c3 = self._c2, self._c3
            z = [
                (x + h * v + c2 * a + c3 * u, v + h * a + c2 * u, a + h * u)
                for (x, v, a), u in zip(self._z, jerk)
            ]
        else:
            z = [
                tuple(
                    sum(c * zd[j] for j, c in couplings) + zd[r] + g * u
                    for r, (couplings, g) in enumerate(self._update)
                )
                for zd, u in zip(self._z, jerk)
            ]
        self._z = z
        k += 1
        self._k = k
        info: dict[str, Any] = {}
        target = self._target
        if self._jump_step == k:
            self._target = target = self._jump_target
            info["target_jumped"] = True
        elif self.config.target_jump:
            info["target_jumped"] = False
        squared_input = math.hypot(*jerk) ** 2
        step_cost = squared_input * h
        self._cost += step_cost
        done = k >= self._steps
        scales = self._scales
        s0 = scales[0]
        errors = [(zd[0] - td) * s0 for zd, td in zip(z, target)]
        potential = 0.0 if done else -math.hypot(*errors)
        for r in range(1, n):
            sr = scales[r]
            errors += [zd[r] * sr for zd in z]
        reward_cost = squared_input * self._cost_coef
        reward_progress = self._progress_weight * (potential - self._potential)
        self._potential = potential
        reward_terminal = -self._terminal_weight * math.hypot(*errors) ** 2 if done else 0.0
        reward = step_reward(reward_cost, reward_terminal, reward_progress)
        self._return += reward
        self._clipped += clipped
        errors.append(1.0 - k * self._step_fraction)
        errors.append(self._step_fraction)
        obs = np.array(errors, dtype=np.float32)
        self._trajectory.append((z, jerk, target))
        info[self._term_names[0]] = reward_cost
        info["reward_terminal"] = reward_terminal
        info["reward_progress"] = reward_progress
        info[self._cost_key] = step_cost
        info["clipped_actions"] = clipped
        if done:
            self._needs_reset = True
            trajectory = point_trajectory(
                self._trajectory, self._h, self._order, self._trajectory_rows
            )
            info["trajectory"] = trajectory
            arguments = partial(
                _single_episode_arguments, self.config, trajectory, target, self._summary()
            )
            info["metrics"] = point_metrics(self.config, arguments)
        if self.render_mode == "human":
            self.render()
        return obs, reward, done, False, info

    def _summary(self) -> tuple:
        """What the episode's metrics need besides the trajectory and target (a snapshot)."""
        return (
            self._steps,
            self._start.copy(),
            self._cost,
            self._return,
            self._clipped,
            self._jump_step,
            self._pulse_step,
        )

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        batch = self._batch
        batch.reset(self._index, draw_uniforms(self.np_random)[None, :], options)
        self._needs_reset = False
        # Load the episode into the scalar state of step().
        self._z = [tuple(column) for column in batch.state[:, 0].T.tolist()]
        self._target = batch.target[0].tolist()
        self._start = batch.start[0].copy()
        self._steps = int(batch.steps[0])
        self._step_fraction = 1.0 / self._steps
        self._input_scale = float(batch.input_scale[0])
        self._cost_coef = float(batch.cost_coef[0])
        self._scales = batch.scale[:, 0, 0].tolist()
        self._cost_norm = float(batch.cost_norm[0])
        self._jump_step = int(batch.jump_step[0]) if self.config.target_jump else -1
        self._jump_target = batch.jump_target[0].tolist()
        self._pulse_step = int(batch.pulse_step[0]) if self.config.perturbation else -1
        self._pulse_direction = batch.pulse_direction[0].tolist()
        self._k = 0
        self._cost = 0.0
        self._return = 0.0
        self._clipped = 0
        self._potential = -1.0
        self._trajectory = [(self._z, [np.nan] * self._dim, self._target)]
        if self.render_mode == "human":
            self.render()
        return batch.observation()[0], self._reset_info()

    def _reset_info(self) -> dict[str, Any]:
        batch = self._batch
        info = {
            "start": batch.start[0].copy(),
            "target": batch.target[0].copy(),
            "duration": float(batch.duration[0]),
            "amplitude": float(batch.amplitude[0]),
        }
        return info

    # ---- rendering -------------------------------------------------------------------------

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human'"
            )
            return None
        frame = point_render.frame(self)
        if self.render_mode == "rgb_array":
            return frame
        point_render.show(self, frame)
        return None

    def close(self) -> None:
        point_render.close(self)

    # ---- copies ------------------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_window"] = None  # a render window stays with the original
        state["_canvas"] = None  # rebuilt from the trajectory at the next render
        return state


def _whole(value: float) -> bool:
    return abs(value - round(value)) <= 1e-9 * max(1.0, abs(value))
