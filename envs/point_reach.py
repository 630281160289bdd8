"""Point-mass reaching: a chain of integrators in 1-3 D, scored by the cost of its n-th derivative.

The single environment :class:`PointReachEnv` and the vector environment
:class:`envs.point_reach_vector.PointReachVectorEnv` share one batched core,
:class:`envs.point_batch.PointReachBatch`, so a seed gives the same episodes in both; the
configuration is :class:`envs.point_config.PointReachConfig`.
"""

from __future__ import annotations

import math
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs import checks, point_render
from envs.point_batch import (  # noqa: F401  (re-exported)
    TRAJECTORY_KEYS,
    PointReachBatch,
    episode_metric_keys,
    episode_metrics,
    point_metrics,
    point_trajectory,
    single_episode_arguments,
)
from envs.point_config import (  # noqa: F401  (re-exported)
    AMPLITUDE_RANGE,
    CONTROL_STEP,
    DURATION,
    MAX_STEPS,
    POINT_MASS,
    START_RANGE,
    PointReachConfig,
    peak_normalised_input,
)
from envs.reaching import HorizonSpec, step_reward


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
    - ``reward_jerk = -cost_weight * |u|^2 h / (C_n A^2 / D^(2n-1))``, every step; with
      ``cost="variance"`` instead ``reward_variance = -cost_weight * w_j |u_j|^2 / V*``: the
      endpoint variance that command noise of standard deviation k |u| would add
      (Harris & Wolpert 1998; w_j sums it over the end and ``variance_hold`` s after it) over
      its least value V* for the episode's reach (``envs.costs``, docs/hypotheses.md), with u
      the commanded input (before noise and pushes);
    - ``reward_terminal = -terminal_weight * sum_k |x^(k) - target^(k)|^2 (D^k/A)^2``, last step;
    - ``reward_progress = progress_weight * (Phi(s') - Phi(s))`` with ``Phi = -|x - target|/A`` and
      ``Phi = 0`` once the episode ends: potential-based shaping, which adds the constant
      ``progress_weight * |x_0 - target|/A`` to every return and keeps the optimal policy.
    ``info`` carries the three terms, the raw cost of the step ``<cost>_cost``
    (``jerk_cost``, m^2/s^5) and ``clipped_actions``; at the last step ``info["metrics"]``
    (``jerk_cost``, ``jerk_ratio``, ``endpoint_error``, ``terminal_speed``, ``success``,
    ``movement_time``, ``peak_speed``, ``peak_speed_ratio``, ``max_path_deviation``, ``ldlj``,
    ``sparc``, ``amplitude``, ``duration``, ``return``, ``clipped_actions``,
    ``variance_cost`` (m^2: k^2 sum_j w_j |u_j|^2, 0 without noise) and ``variance_ratio``
    (over its optimum, whatever k; scored in every task); for other orders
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
    - ``cost='jerk'``: what the cost term scores: ``"jerk"`` (the ``cost_order``-th
      derivative) or ``'variance'`` (see Rewards).
    - ``command_noise=0.0``: k in [0, 0.1]: the command u of each step is applied as
      u (1 + k eps), eps standard normal per coordinate and step (clipped to +-8), drawn at
      reset after the episode's draws from ``self.np_random``. Needs no jump or pulse.
    - ``variance_hold=0.5``: the hold H (s, whole control steps) after D over which the
      variance is summed (the command is 0 there).
    - ``kick_spread=0.0``, ``kick_window=(0.0, 0.0)``: a training option that shows a learner
      states off the rest-to-rest path (the benchmark scores none). With s = ``kick_spread``
      in (0, 1], after a number of steps drawn uniform in ``kick_window`` (fractions of D in
      [0, 1); 0 steps: a start in motion) each coordinate of the state's velocity,
      acceleration, ... (derivatives 1 to n-1) jumps by a uniform draw in +-s times that
      derivative's peak on the optimal rest-to-rest reach (1.875 A/D and 5.77 A/D^2 for
      jerk), observed at that step. Drawn at reset after the command noise's draws from
      ``self.np_random``; 0 kicks nothing.
    - ``kick_position=0.0``: in [0, 2]: at the same step each coordinate of the position
      jumps by a uniform draw in +-``kick_position`` A as well (to the policy, which observes
      the error to the target, the same as a target jump; a training option too).
    - ``render_mode=None``: ``None``, ``"rgb_array"`` or ``"human"`` (see Rendering).
    - ``width=256``, ``height=256``: frame size (pixels), 16..4096 each.
    - ``**extra``: the keywords of a subclass's own variants (its ``config_class``'s
      parameters); any other keyword is a ``TypeError``.

    ## Version History
    - v0: initial version.
    """

    #: ``render_fps`` is 1 / control_step (100 by default) on each instance.
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}
    #: The configuration class: a subclass with variants of its own names its subclass of
    #: :class:`PointReachConfig` here, and takes their keywords through ``**extra``.
    config_class = PointReachConfig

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
        cost: str = "jerk",
        command_noise: float = 0.0,
        variance_hold: float = 0.5,
        kick_spread: float = 0.0,
        kick_position: float = 0.0,
        kick_window: tuple[float, float] = (0.0, 0.0),
        render_mode: str | None = None,
        width: int = 256,
        height: int = 256,
        **extra: Any,
    ):
        # The constructor's arguments, as given: what a copy is rebuilt from.
        arguments = locals()
        self._init_kwargs = {
            key: value for key, value in arguments.items() if key not in ("self", "extra")
        }
        self._init_kwargs.update(extra)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        self._width = checks.integer("width", width, 16, 4096)
        self._height = checks.integer("height", height, 16, 4096)
        self.config = self.config_class.from_env_kwargs(self._init_kwargs)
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
        self._advance = self._advance_jerk if self._order == 3 else self._advance_chain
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
        self._scores_variance = self._batch.scores_variance
        self._noise_scale = self.config.command_noise
        self._cost_key = f"{self._batch.cost_name}_cost"
        self._trajectory_rows = self.config.max_steps + 1
        self._metric_keys = episode_metric_keys(self.config)
        fps = 1.0 / self._h
        self.metadata = {**self.metadata, "render_fps": round(fps) if _whole(fps) else fps}
        self._canvas: point_render.Canvas | None = None
        self._window = None

    @property
    def batch(self) -> PointReachBatch:
        """The batched core that draws this env's episodes (one copy): its ``draws`` of the
        current episode and its ``event_steps``, for variants of a subclass."""
        return self._batch

    def terminal_errors(self) -> np.ndarray:
        """The scaled state errors that the terminal term scores, now, in float64.

        (x^(k) - target^(k)) D^k / A for k = 0..n-1, position block first: the observation's
        first ``n * dim`` entries before their float32 cast.
        """
        scales = self._scales
        s0 = scales[0]
        errors = [(zd[0] - td) * s0 for zd, td in zip(self._z, self._target)]
        for r in range(1, len(scales)):
            sr = scales[r]
            errors += [zd[r] * sr for zd in self._z]
        return np.array(errors, dtype=np.float64)

    @property
    def elapsed_steps(self) -> int:
        """Control steps taken in the current episode."""
        return self._k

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
        jerk, clipped = self._input(action)
        k = self._k
        # The commanded input's square (the variance's); the applied one's after noise and push.
        squared_input = math.hypot(*jerk) ** 2
        variance = self._variance_weights[k] * squared_input
        self._variance += variance
        if self._noise is not None:
            scale = self._noise_scale
            jerk = [u * (1.0 + scale * e) for u, e in zip(jerk, self._noise[k])]
            squared_input = math.hypot(*jerk) ** 2
        if self._pulse_step >= 0:
            offset = k - self._pulse_step
            if 0 <= offset < len(self._pulse):
                push = self._pulse[offset]
                jerk = [u + push * w for u, w in zip(jerk, self._pulse_direction)]
                squared_input = math.hypot(*jerk) ** 2
        z = self._z = self._advance(jerk)
        n, h = self._order, self._h
        k += 1
        if k == self._kick_step:
            z = self._z = [tuple(map(sum, zip(zd, kick))) for zd, kick in zip(z, self._kick)]
        self._k = k
        info: dict[str, Any] = {}
        target = self._target
        if self._jump_step == k:
            self._target = target = self._jump_target
            info["target_jumped"] = True
        elif self.config.target_jump:
            info["target_jumped"] = False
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
        if self._scores_variance:
            reward_cost = -self._cost_weight * variance
            step_cost = variance * self._variance_norm
        else:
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
            self._end_episode(info, target)
        if self.render_mode == "human":
            self.render()
        return obs, reward, done, False, info

    def _input(self, action) -> tuple[list[float], int]:
        """The action as the input (n-th derivative) of each coordinate, and its clipped count."""
        if type(action) is np.ndarray and action.ndim == 1:
            values = action.tolist()
        else:
            values = np.asarray(action, dtype=np.float64).ravel().tolist()
        if len(values) != self._dim:
            raise ValueError(f"action must have {self._dim} components, got {len(values)}")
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
        return jerk, clipped

    def _advance_jerk(self, jerk: list[float]) -> list[tuple]:
        """The state after one step of input ``jerk``: the exact zero-order-hold update.

        The state is one tuple (x, x', ..., x^(n-1)) per coordinate; this is order 3.
        """
        h, c2, c3 = self._h, self._c2, self._c3
        return [
            (x + h * v + c2 * a + c3 * u, v + h * a + c2 * u, a + h * u)
            for (x, v, a), u in zip(self._z, jerk)
        ]

    def _advance_chain(self, jerk: list[float]) -> list[tuple]:
        """:meth:`_advance_jerk` of any order: the rows of the exact update."""
        return [
            tuple(
                sum(c * zd[j] for j, c in couplings) + zd[r] + g * u
                for r, (couplings, g) in enumerate(self._update)
            )
            for zd, u in zip(self._z, jerk)
        ]

    def _end_episode(self, info: dict[str, Any], target) -> None:
        """The episode's ``info["trajectory"]`` and ``info["metrics"]`` (lazy)."""
        self._needs_reset = True
        trajectory = point_trajectory(self._trajectory, self._h, self._order, self._trajectory_rows)
        info["trajectory"] = trajectory
        arguments = partial(
            single_episode_arguments, self.config, trajectory, target, self._summary()
        )
        info["metrics"] = point_metrics(self.config, arguments, keys=self._metric_keys)

    def _summary(self) -> tuple:
        """What the episode's metrics need besides the trajectory and target (a snapshot)."""
        return (
            self._steps,
            self._start.copy(),
            self._cost,
            self._return,
            self._clipped,
            {switch: int(steps[0]) for switch, steps in self._batch.event_steps.items()},
            self._variance,
        )

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        batch = self._batch
        uniforms, noise, kick = batch.episode_draws([self.np_random])
        batch.reset(self._index, uniforms, options, noise, kick)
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
        self._variance_weights = batch.variance_weights[0].tolist()
        self._variance_norm = float(batch.variance_norm[0])
        self._noise = None if batch.noise is None else batch.noise[0].tolist()
        self._kick_step = int(batch.kick_step[0]) if batch.kick_bounds is not None else -1
        self._kick = batch.kick[:, 0].T.tolist()  # per coordinate: derivatives 0..n-1
        self._variance = 0.0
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
