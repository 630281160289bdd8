"""Event features of the point-mass variants, derived from past observations and actions only.

The observation of a point-mass task is Markov on the plain reach, but not on its variants:
whether the target has already jumped, or where in a force pulse the mass is, cannot be read
off the current state error. The optimum of those tasks remembers (``agents.point_baselines``'s
``optimal``): before a jump it hedges towards where the target is expected to be, and once a
push shows it knows the rest of the pulse. :class:`PointEventMemory` keeps that memory for a
policy. It sees what an agent sees, the observations and its own actions, plus the task's
published statistics (the jump window, the pulse's shape and window); never the env's state.

Each step it predicts the next observed error from the last one and the command applied
(the chain of integrators is exact, so the prediction misses only by float32 rounding, about
1e-6), and reads an event from the departure of the observation from that prediction:

- a target jump moves the position error alone (within the jump window);
- a push's first step moves every derivative; the size of that first step and the pulse's
  published shape give the pulse's jerk at each coming step.

The features, appended to the observation by :class:`EventFeatures`, per task:

============  ============================  ==============================================
feature       shape                         value
============  ============================  ==============================================
``hedge``     one value per axis            the reach's unit direction at the start (start
                                            to target), until the jump is seen; then 0
``push``      one value per axis            the push's jerk at the coming step, in units of
                                            the optimal rest-to-rest reach's peak jerk
                                            (60 A/D^3; -1 / ``action_scale`` times it, in
                                            actions, cancels it); 0 outside a pulse
``jumped``    one value                     1 once the jump is seen, else 0
============  ============================  ==============================================

Layout of the augmented observation: the env's error blocks (derivative k of every axis in
block k), then one block of ``dim`` values per per-axis feature (``hedge``, then ``push``),
then the global features (``jumped``), then the env's time to go and control step, so that a
policy reading "blocks, then the clock" (``agents.policies.AxisSharedPolicy`` with
``memory_powers`` and ``memory_globals``) finds everything where it expects it.

Importing this module imports neither torch nor MuJoCo.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs.analytic import chain_integrator
from envs.point_config import PointReachConfig, decode_observation, peak_normalised_input

__all__ = ["EventFeatures", "PointEventMemory", "event_layout", "event_window", "reach_direction"]

#: Departure (units of A and D) of the observed error from the predicted one that marks an
#: event: float32 rounding is about 1e-6; a jump by an angle a moves the position error by
#: 2 sin(a/2) and a push moves every derivative by far more.
DEPARTURE_TOLERANCE = 1e-4


def reach_direction(position_error: np.ndarray) -> np.ndarray:
    """Unit vectors (B, dim) from the start to the target, from first position errors (B, dim)
    (start - target); 0 where the error is 0."""
    position_error = np.asarray(position_error, dtype=np.float64)
    distance = np.linalg.norm(position_error, axis=-1, keepdims=True)
    safe = np.where(distance > 0, distance, 1.0)
    return np.where(distance > 0, -position_error / safe, 0.0)


def event_layout(config: Any) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(per-axis features, global features) a task's memory adds, in observation order (a
    point-mass or arm configuration: its ``target_jump`` and ``perturbation``).

    ValueError for a task without a target jump or a push: its observation is Markov.
    """
    blocks, globals_ = [], []
    if config.target_jump:
        blocks.append("hedge")
        globals_.append("jumped")
    if config.perturbation:
        blocks.append("push")
    if not blocks:
        raise ValueError(
            "event features need a task with a target jump or a push (target_jump or "
            "perturbation); the plain reach's observation is already Markov"
        )
    return tuple(blocks), tuple(globals_)


def event_window(window, steps, earliest: int, delay: int):
    """(first, last) step at which an event drawn in ``window`` (fractions of D) can first be
    seen, for movements of ``steps`` control steps (an int or (B,)): the env draws its step as
    max(earliest, round(f N)); it shows ``delay`` steps later (a jump at once, a push after its
    first step)."""
    lo = np.maximum(earliest, np.round(window[0] * steps)) + delay
    return lo, np.round(window[1] * steps) + delay


class PointEventMemory:
    """The event memory of ``rows`` episodes run side by side (rows of a batch).

    :meth:`observe` takes each row's observation (B, obs) and returns its features (B, F);
    :meth:`act` records the actions the rows were given (clipped to the action box as the env
    clips them). A row starts afresh at an observation with time to go 1 (an episode's first);
    met mid-episode without the previous step (a gap), it assumes the event has passed.
    """

    def __init__(self, config: PointReachConfig, rows: int):
        if int(rows) < 1:
            raise ValueError(f"rows must be >= 1, got {rows!r}")
        self.config = config
        self.rows = int(rows)
        self.order, self.dim = config.cost_order, config.dim
        self.blocks, self.globals = event_layout(config)
        #: The unit of the push feature (A/D^n): the optimal reach's peak input, so that the
        #: features do not depend on the action scale, as the state error does not.
        self.push_unit = peak_normalised_input(self.order)
        self.input_per_action = config.action_scale * self.push_unit
        if config.perturbation:
            profile = np.asarray(config.pulse_profile, dtype=np.float64)
            self.pulse_shape = profile / profile[0]
        rows, n, dim = self.rows, self.order, self.dim
        self.valid = np.zeros(rows, dtype=bool)
        self.k = np.zeros(rows, dtype=np.int64)
        self.error = np.zeros((rows, n, dim))
        self.input = np.zeros((rows, dim))
        self.push = np.zeros((rows, dim))
        self.reach = np.zeros((rows, dim))
        self.jumped = np.zeros(rows, dtype=bool)
        self.seen = np.zeros(rows, dtype=bool)
        self.push_start = np.zeros(rows, dtype=np.int64)
        self.first_push = np.zeros((rows, dim))
        self._chains: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    @property
    def size(self) -> int:
        """The number of features a row gets."""
        return len(self.blocks) * self.dim + len(self.globals)

    def bounds(self) -> np.ndarray:
        """Finite bounds (F,) on |feature|: 1 for the hedge and the flag; the push the largest
        pulse jerk (the longest, shortest movement) over its unit, with a margin."""
        out = []
        for name in self.blocks:
            if name == "hedge":
                out += [1.0] * self.dim
            else:
                worst = self.config.pulse_input_bound() / self.push_unit
                out += [worst * 1.5 + 1.0] * self.dim
        out += [1.0] * len(self.globals)
        return np.asarray(out, dtype=np.float64)

    def _decode(self, observation: np.ndarray):
        error, steps_left, steps = decode_observation(observation, self.order, self.dim)
        return error, steps - steps_left, steps, steps_left == steps

    def _chain(self, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Phi (B, n, n) and Gamma (B, n) of one step of 1/steps per row
        (``envs.analytic.chain_integrator``, kept per episode length)."""
        for count in np.unique(steps):
            if count not in self._chains:
                self._chains[count] = chain_integrator(self.order, 1.0 / count)
        phi = np.stack([self._chains[count][0] for count in steps])
        gamma = np.stack([self._chains[count][1] for count in steps])
        return phi, gamma

    def observe(self, observation: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The features (B, F) of the rows' observations (B, obs), after updating their memory.

        ``rows`` (B,) indexes the rows observed (default: all, in order)."""
        rows = np.arange(self.rows) if rows is None else np.asarray(rows, dtype=np.int64)
        error, k, steps, first = self._decode(observation)
        if len(rows) != len(error):
            raise ValueError(f"{len(error)} observations for {len(rows)} rows")
        cfg = self.config
        follows = self.valid[rows] & (self.k[rows] == k - 1) & ~first
        departure = np.zeros_like(error)
        phi, gamma = self._chain(steps)
        if follows.any():
            total = self.input[rows] + self.push[rows]
            predicted = np.einsum("bij,bjd->bid", phi, self.error[rows])
            predicted += gamma[:, :, None] * total[:, None, :]
            departure = error - predicted
        gap = ~follows & ~first
        # a row that starts: the reach's direction, nothing seen yet
        start = rows[first]
        self.reach[start] = reach_direction(error[first, 0])
        self.jumped[start] = self.seen[start] = False
        self.first_push[start] = 0.0
        # a gap: the event is taken as past (the nominal law from here)
        self.reach[rows[gap]] = 0.0
        self.jumped[rows[gap]] = self.seen[rows[gap]] = True
        self.first_push[rows[gap]] = 0.0
        if cfg.perturbation:
            lo, hi = event_window(cfg.perturbation.window, steps, 0, 1)
            moved = np.abs(departure[:, -1]).max(axis=1) > DEPARTURE_TOLERANCE
            new = follows & ~self.seen[rows] & (lo <= k) & (k <= hi) & moved
            if new.any():
                first_step = np.einsum("bi,bid->bd", gamma[new], departure[new])
                first_step /= np.einsum("bi,bi->b", gamma[new], gamma[new])[:, None]
                self.first_push[rows[new]] = first_step
                self.push_start[rows[new]] = k[new]
                self.seen[rows[new]] = True
                departure[new] -= gamma[new][:, :, None] * first_step[:, None, :]
        if cfg.target_jump:
            lo, hi = event_window(cfg.target_jump.window, steps, 1, 0)
            moved = np.abs(departure[:, 0]).max(axis=1) > DEPARTURE_TOLERANCE
            self.jumped[rows[follows & ~self.jumped[rows] & (lo <= k) & (k <= hi) & moved]] = True
        push = np.zeros((len(rows), self.dim))
        if cfg.perturbation:
            index = k - self.push_start[rows] + 1
            pulsing = self.seen[rows] & ~gap & (index >= 1) & (index < len(self.pulse_shape))
            shape = self.pulse_shape[np.clip(index, 0, len(self.pulse_shape) - 1)]
            push = np.where(pulsing[:, None], self.first_push[rows] * shape[:, None], 0.0)
        self.valid[rows] = True
        self.k[rows], self.error[rows], self.push[rows] = k, error, push
        self.input[rows] = 0.0  # until :meth:`act` records the command
        features = []
        for name in self.blocks:
            if name == "hedge":
                features.append(np.where(self.jumped[rows, None], 0.0, self.reach[rows]))
            else:
                features.append(push / self.push_unit)
        if self.globals:
            features.append(self.jumped[rows, None].astype(np.float64))
        return np.concatenate(features, axis=1)

    def act(self, action: np.ndarray, rows: np.ndarray | None = None) -> None:
        """Record the actions (B, dim) given to the rows at the step last observed."""
        rows = np.arange(self.rows) if rows is None else np.asarray(rows, dtype=np.int64)
        action = np.asarray(action, dtype=np.float64)
        if action.size != len(rows) * self.dim:
            raise ValueError(
                f"action must hold {self.dim} values for each of {len(rows)} rows, got shape "
                f"{action.shape}"
            )
        action = action.reshape(len(rows), self.dim)
        self.input[rows] = np.clip(action, -1.0, 1.0) * self.input_per_action

    def augment(self, observation: np.ndarray, features: np.ndarray) -> np.ndarray:
        """The observation (B, obs) with the features inserted before the clock (float32)."""
        observation = np.asarray(observation)
        split = self.order * self.dim
        return np.concatenate(
            [observation[:, :split], features, observation[:, split:]], axis=1
        ).astype(np.float32)

    def observation_space(self, space: spaces.Box) -> spaces.Box:
        """The augmented observation's space, from the env's."""
        split = self.order * self.dim
        bounds = self.bounds()
        low = np.concatenate([space.low[:split], -bounds, space.low[split:]])
        high = np.concatenate([space.high[:split], bounds, space.high[split:]])
        return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)


class MemoryFeatures(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """An env's observation with the event features of an event memory (``memory_class``, one
    row) added, fed by the actions the env is given. Rewards, ``info`` and the env's dynamics
    are untouched: ``info["metrics"]`` scores the same movement. A subclass names its memory,
    the configuration class its env must have and the family's name (for the error)."""

    memory_class: type
    config_class: type
    family: str

    def __init__(self, env: gym.Env):
        super().__init__(env)
        gym.utils.RecordConstructorArgs.__init__(self)
        config = getattr(getattr(env, "unwrapped", env), "config", None)
        if not isinstance(config, self.config_class):
            raise ValueError(
                f"{type(self).__name__} wraps {self.family} (an env with a "
                f"{self.config_class.__name__} `config`), got {env!r}"
            )
        self.memory = self.memory_class(config, 1)
        self.observation_space = self.memory.observation_space(env.observation_space)

    def step(self, action):
        self.memory.act(np.asarray(action)[None])
        return super().step(action)

    def observation(self, observation):
        batch = np.asarray(observation)[None]
        return self.memory.augment(batch, self.memory.observe(batch))[0]


class EventFeatures(MemoryFeatures):
    """The point-mass observation with the event features of :class:`PointEventMemory` inserted
    before the clock (see the module docstring). Rewards, ``info`` and the env's dynamics are
    untouched: ``info["metrics"]`` scores the same movement.

    ``rl_zoo3`` applies it from a hyperparameter block: ``env_wrapper: envs.memory.EventFeatures``.
    """

    memory_class = PointEventMemory
    config_class = PointReachConfig
    family = "a point-mass task"
