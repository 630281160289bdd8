"""Wrappers that give generic RL learners a reward and action scale they can use.

The suite's reward (``reward_<cost> + reward_terminal + reward_progress``, docs/tasks.md) puts
nearly all of an episode's return in one number paid at the last step: the terminal term is
-terminal_weight (1000 on the point mass, 100 on the arm) for an episode that does not move,
where the jerk term of an optimal reach is about -1; random actions score -1e5 and more. The
wrappers here change what a learner sees and never what the benchmark scores: the wrapped env
steps the same env with the same commands (``action_fraction`` aside, which only rescales
them), and ``info`` still holds the env's own reward terms and, at the episode's end, its
``info["metrics"]`` and ``info["trajectory"]``, untouched (``metrics["return"]`` stays the
env's return).

- :class:`TerminalPotential`: the terminal term paid as a potential difference along the
  episode (Ng, Harada & Russell 1999). Phi(s) = -terminal_weight * |e(s)|^2, e the scaled
  state error that the terminal term scores at the end (position, velocity, acceleration in
  units of A and D), and the reward becomes
  ``reward - reward_terminal + gamma * Phi(s') - Phi(s)`` with Phi at the scoring step equal to
  ``reward_terminal / gamma``. At ``gamma = 1`` every return changes by the constant
  -Phi(s_0) = terminal_weight, the start being at rest one amplitude from the target; below 1
  the discounted return changes by a constant too (see the class).
- :class:`ScaleReward`: a constant factor on the reward.
- :class:`ActionFraction`: the policy's action box [-1, 1] maps to a fraction of the env's.
- :class:`ClipObservation`: observations clipped to [-bound, bound] (and the space with them).
- :class:`ReachFrame`: the point mass seen and commanded in the frame of its reach, so that
  every reach starts on the same side of its target.
- :class:`GenericLearnerWrapper`: the four in one; its defaults are what
  docs/generic_learners.md measured to help (the reward divided by the terminal weight).

Importing this module imports neither torch nor MuJoCo.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from envs import checks
from envs.tasks import family_of

__all__ = [
    "ActionFraction",
    "ClipObservation",
    "GenericLearnerWrapper",
    "ReachFrame",
    "ScaleReward",
    "TerminalPotential",
]


def _fraction(name: str, value) -> float:
    """A finite real in (0, 1]."""
    value = checks.positive(name, value)
    if value > 1.0:
        raise ValueError(f"{name} must be in (0, 1], got {value!r}")
    return value


@dataclass(frozen=True)
class _Layout:
    """What the potentials read of a suite environment."""

    #: The scaled position error's length: the first entries of the errors (``dim``, arm 2).
    dim: int
    #: The observation's index of the time to go (fraction of D; the control step 1/N follows).
    time_to_go: int
    #: The scaled state errors, float64: ``reader(env.unwrapped, reset_info)``.
    reader: Any


def _layout(env: gym.Env) -> _Layout:
    """The layout of a suite environment (point mass or arm); ValueError for any other."""
    base = env.unwrapped
    config = getattr(base, "config", None)
    family = family_of(config)
    if family == "point":
        return _Layout(config.dim, config.cost_order * config.dim, _terminal_errors)
    if family == "arm":
        from envs.arm_reach import OBS_TIME_TO_GO  # the env exists: MuJoCo is loaded already

        return _Layout(2, OBS_TIME_TO_GO, _terminal_errors)
    raise ValueError(
        "env must be a point-mass or arm environment of the suite (its unwrapped env's config "
        f"a PointReachConfig or ArmReachConfig), got {base!r}"
    )


def _terminal_errors(base: Any, info: dict[str, Any]) -> np.ndarray:
    """The env's scaled state errors in float64 (``terminal_errors()`` of both families)."""
    return base.terminal_errors()


class TerminalPotential(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The terminal term paid as a potential difference along the episode.

    With Phi(s) = -terminal_weight * |e(s)|^2, e the scaled state error the terminal term
    scores (``sum_k |x^(k) - target^(k)|^2 (D^k/A)^2``: the point mass's first ``n * dim``
    observation entries, the arm's ``obs[6:12]``), each step's reward becomes

        reward - reward_terminal + gamma * Phi(s') - Phi(s)
               + (gamma - 1) * progress_weight * Phi_progress(s')

    where Phi(s') at the step that pays the terminal term is ``reward_terminal / gamma`` and
    grows by 1/gamma a step after it (so an arm's hold adds nothing), and Phi_progress is the
    env's own progress potential, -|x - target| / A, 0 from the scoring step on. The last term
    is 0 at ``gamma = 1``; below 1 it turns the env's progress term into the same discounted
    potential difference, gamma * Phi_progress(s') - Phi_progress(s). So the return discounted
    by ``gamma`` is that of ``reward_<cost> + reward_terminal`` plus the constant
    -Phi(s_0) - progress_weight * Phi_progress(s_0) = terminal_weight + progress_weight (the
    start is at rest one amplitude from the target), and at ``gamma = 1`` every return is the
    env's plus terminal_weight. The optimal policy of the discounted return is that of the
    env's reward without the shaping (Ng, Harada & Russell 1999): pass the learner's discount
    as ``gamma``.

    It leaves the expected cost of exploration noise as it is (every return moves by the same
    constant), and it is a poor guess of the value: Phi falls to about -35 terminal weights
    where a good reach is fastest, so its steps' rewards swing by thousands along a good reach
    (per-step standard deviation 2900 for the ``optimal`` agent on the point mass, against
    0.03 without it), which slowed PPO in every setting docs/generic_learners.md measured.

    The scoring step is the one whose time to go falls below half a control step (the
    episode's end on the point mass, t = D on the arm) or an arm's unstable step. A
    ``TimeLimit`` that cuts an episode before it pays no terminal term, and the shaped return
    then ends at Phi of the last state. The errors are the env's ``terminal_errors()``, float64
    (the point mass's exact state; the arm's hand sensors and current target). The shaping
    of the step is in ``info["reward_potential"]``; every other ``info`` entry is the env's.
    """

    def __init__(self, env: gym.Env, gamma: float = 1.0):
        gym.utils.RecordConstructorArgs.__init__(self, gamma=gamma)
        gym.Wrapper.__init__(self, env)
        self.gamma = _fraction("gamma", gamma)
        self._layout = _layout(env)
        weights = env.unwrapped.config.weights
        self._terminal_weight = weights.terminal_weight
        self._progress_weight = weights.progress_weight
        self._base = env.unwrapped
        self._episode: dict[str, Any] = {}
        self._phi = 0.0
        self._paid = False

    def _errors(self) -> np.ndarray:
        return self._layout.reader(self._base, self._episode)

    def _potential(self, errors: np.ndarray) -> float:
        return -self._terminal_weight * float(errors @ errors)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        observation, info = self.env.reset(seed=seed, options=options)
        self._episode = {key: info[key] for key in ("amplitude", "duration")}
        self._phi = self._potential(self._errors())
        self._paid = False
        return observation, info

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        gamma = self.gamma
        terminal = float(info["reward_terminal"])
        progress_next = 0.0
        if self._paid:
            phi_next = self._phi / gamma
        elif self._scores(observation, info):
            phi_next = terminal / gamma
            self._paid = True
        else:
            errors = self._errors()
            phi_next = self._potential(errors)
            position = errors[: self._layout.dim]
            progress_next = -math.sqrt(float(position @ position))
        shaping = gamma * phi_next - self._phi
        if gamma != 1.0:
            shaping += (gamma - 1.0) * self._progress_weight * progress_next
        self._phi = phi_next
        info["reward_potential"] = shaping
        return observation, float(reward) - terminal + shaping, terminated, truncated, info

    def _scores(self, observation: np.ndarray, info: dict[str, Any]) -> bool:
        """Whether this step pays the terminal term (time to go below half a step, or unstable)."""
        left = float(observation[self._layout.time_to_go])
        step = float(observation[self._layout.time_to_go + 1])
        return left < 0.5 * step or bool(info.get("unstable", False))


class ScaleReward(gym.RewardWrapper, gym.utils.RecordConstructorArgs):
    """The reward times a constant ``scale`` (> 0): returns scale with it, nothing else."""

    def __init__(self, env: gym.Env, scale: float):
        gym.utils.RecordConstructorArgs.__init__(self, scale=scale)
        gym.RewardWrapper.__init__(self, env)
        self.scale = checks.positive("reward_scale", scale)

    def reward(self, reward):
        return float(reward) * self.scale


class ActionFraction(gym.ActionWrapper, gym.utils.RecordConstructorArgs):
    """The policy's action box [-1, 1] mapped onto ``fraction`` (0, 1] of the env's box.

    The action is clipped to [-1, 1] and multiplied by ``fraction``: the env receives commands
    in [-fraction, fraction], so commands beyond that are out of reach (the feasible set
    shrinks; docs/generic_learners.md gives the peak of the optimal command of each task) and
    the env never clips (``info["clipped_actions"]`` and the metric of that name count the
    env's clipping, now none). Exploration noise of a given size in the policy's units is a
    ``fraction`` times smaller command. A NaN or infinite action still raises the env's
    ``ValueError``.
    """

    def __init__(self, env: gym.Env, fraction: float):
        gym.utils.RecordConstructorArgs.__init__(self, fraction=fraction)
        gym.ActionWrapper.__init__(self, env)
        space = env.action_space
        unit = isinstance(space, spaces.Box) and np.all(space.low == -1) and np.all(space.high == 1)
        if not unit:
            raise ValueError(f"env's action space must be Box(-1, 1), got {space!r}")
        self.fraction = _fraction("action_fraction", fraction)

    def action(self, action):
        action = np.asarray(action, dtype=np.float64)
        finite = np.isfinite(action)
        # Non-finite entries pass unclipped so that the env raises on them.
        return np.where(finite, np.clip(action, -1.0, 1.0) * self.fraction, action)


class ClipObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Observations clipped to [-bound, bound]; the observation space is clipped with them."""

    def __init__(self, env: gym.Env, bound: float):
        gym.utils.RecordConstructorArgs.__init__(self, bound=bound)
        gym.ObservationWrapper.__init__(self, env)
        self.bound = checks.positive("clip_obs", bound)
        space = env.observation_space
        if not isinstance(space, spaces.Box):
            raise ValueError(f"env's observation space must be a Box, got {space!r}")
        low = np.clip(space.low, -self.bound, self.bound).astype(space.dtype)
        high = np.clip(space.high, -self.bound, self.bound).astype(space.dtype)
        self.observation_space = spaces.Box(low, high, dtype=space.dtype)

    def observation(self, observation):
        space = self.observation_space
        return np.clip(observation, space.low, space.high).astype(space.dtype)


def reach_frame(start) -> np.ndarray:
    """The Householder reflection H (symmetric, its own inverse) that maps the first axis onto
    the direction of ``start`` (a position error, shape (dim,)); the identity for a zero one."""
    start = np.asarray(start, dtype=np.float64)
    frame = np.eye(len(start))
    norm = float(np.linalg.norm(start))
    if norm > 0.0:
        v = frame[0] - start / norm
        vv = float(v @ v)
        if vv > 1e-24:
            frame = frame - 2.0 * np.outer(v, v) / vv
    return frame


def reflect_errors(observations, frames, dim: int, blocks: int) -> np.ndarray:
    """Point-mass observations (B, blocks * dim + 2) with each block of ``dim`` errors
    reflected by its row's frame (B, dim, dim), float64; the clock entries as they are."""
    seen = np.array(observations, dtype=np.float64)
    errors = seen[:, : blocks * dim].reshape(len(seen), blocks, dim)
    seen[:, : blocks * dim] = (errors @ frames).reshape(len(seen), -1)  # H symmetric: H e
    return seen


class ReachFrame(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """A point-mass task in the frame of its reach: every reach starts on the same side.

    At reset the wrapper takes the Householder reflection H (H = H^T = H^-1) that maps the first
    axis onto the direction of the start's position error; each block of ``dim`` error entries
    of the observation (position, velocity, ... errors) is seen as H e, and the policy's
    action a is sent to the env as H a. In 1-D, H is the sign of the start's error: a reach
    to the left is seen and commanded as one to the right. The point mass's dynamics, its
    cost and its terminal term are unchanged under any reflection, so the env runs the same
    episode, scores it the same way and ``info`` is the env's; only which coordinates the
    learner sees changes. Where H rotates a command out of the env's box (``dim`` > 1 and a
    command beyond 1 / sqrt(dim) of it) the env clips it, as it clips any command; the
    observation space's bounds are widened to cover every reflection.

    A generic learner need not then learn the two directions of a 1-D reach (or each
    direction of a 2-D one) as separate problems. For the point mass's plain reaches and
    their variants; the arm is not symmetric under reflections and is refused (ValueError).
    """

    def __init__(self, env: gym.Env):
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        config = getattr(env.unwrapped, "config", None)
        if family_of(config) != "point":
            raise ValueError(
                f"env must be a point-mass environment of the suite, got {env.unwrapped!r}"
            )
        dim, blocks = config.dim, config.cost_order
        space = env.observation_space
        if not isinstance(space, spaces.Box) or space.shape != (blocks * dim + 2,):
            raise ValueError(
                f"env's observation must be the point mass's ({blocks} * {dim} + 2 entries), "
                f"got {space!r}"
            )
        self._dim, self._blocks = dim, blocks
        low, high = space.low.astype(np.float64), space.high.astype(np.float64)
        for k in range(blocks):
            rows = slice(k * dim, (k + 1) * dim)
            bound = float(np.linalg.norm(np.maximum(np.abs(low[rows]), np.abs(high[rows]))))
            low[rows], high[rows] = -bound, bound
        self.observation_space = spaces.Box(
            low.astype(space.dtype), high.astype(space.dtype), dtype=space.dtype
        )
        self._frame = np.eye(dim)

    def _see(self, observation: np.ndarray) -> np.ndarray:
        seen = reflect_errors(observation[None], self._frame[None], self._dim, self._blocks)[0]
        return seen.astype(self.observation_space.dtype)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        observation, info = self.env.reset(seed=seed, options=options)
        self._frame = reach_frame(observation[: self._dim])
        return self._see(observation), info

    def step(self, action):
        action = np.asarray(action, dtype=np.float64)
        finite = np.all(np.isfinite(action))
        # A non-finite action passes as it is so that the env raises on it.
        command = self._frame @ action if finite and action.shape == (self._dim,) else action
        observation, reward, terminated, truncated, info = self.env.step(command)
        return self._see(observation), reward, terminated, truncated, info


class GenericLearnerWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """A suite task as generic RL learners can use it, its benchmark scores unchanged.

    Composes, innermost first: :class:`TerminalPotential` (``terminal_as_potential``, with
    ``gamma``), :class:`ScaleReward` (``reward_scale``), :class:`ActionFraction`
    (``action_fraction``) and :class:`ClipObservation` (``clip_obs``); each is left out at its
    neutral value (False, 1, 1, None). ``info["metrics"]`` and ``info["trajectory"]`` are the
    env's, as is every reward term in ``info``. The defaults are what docs/generic_learners.md
    measured to help or not to hurt: the reward divided by the terminal weight, nothing else;
    ``action_fraction=0.5`` helps PPO with SB3's defaults on the point mass.

    Args:
        env: a point-mass or arm environment of the suite (``gym.make("MinJerk/...")``).
        terminal_as_potential: pay the terminal term as a potential difference along the
            episode; every return changes by the constant terminal_weight (at ``gamma = 1``).
            Off by default: it slowed PPO down in every setting measured.
        gamma: the learner's discount, in (0, 1]: the potentials' discount, so that the
            discounted return changes by a constant too (used with ``terminal_as_potential``).
        reward_scale: a constant factor (> 0) on the reward, after the shaping; None (the
            default): 1 / terminal_weight (1 if the weight is 0), which puts the return of an
            episode that does not move at about -1 and of an optimal one at about -1e-6.
        action_fraction: in (0, 1]: the policy's [-1, 1] maps onto this fraction of the env's
            action box. It shrinks the feasible set: keep it above the peak of the optimal
            command (0.47 on the point mass's nominal tasks, 0.62 under pushes, 0.094 on the
            arm; docs/generic_learners.md).
        clip_obs: None, or a bound (> 0) to which observations are clipped.

    Wrap an env in it directly, through ``gym.make_vec(..., wrappers=[...])`` or SB3's
    ``make_vec_env(..., wrapper_class=GenericLearnerWrapper, wrapper_kwargs={...})``; it
    pickles with the env, and ``gym.make(env.spec)`` makes it again.
    """

    def __init__(
        self,
        env: gym.Env,
        terminal_as_potential: bool = False,
        gamma: float = 1.0,
        reward_scale: float | None = None,
        action_fraction: float = 1.0,
        clip_obs: float | None = None,
    ):
        gym.utils.RecordConstructorArgs.__init__(
            self,
            terminal_as_potential=terminal_as_potential,
            gamma=gamma,
            reward_scale=reward_scale,
            action_fraction=action_fraction,
            clip_obs=clip_obs,
        )
        if not isinstance(terminal_as_potential, bool):
            raise ValueError(
                f"terminal_as_potential must be True or False, got {terminal_as_potential!r}"
            )
        gamma = _fraction("gamma", gamma)
        if reward_scale is None:
            _layout(env)  # a suite env, whose weights are known
            weight = env.unwrapped.config.weights.terminal_weight
            reward_scale = 1.0 / weight if weight > 0 else 1.0
        reward_scale = checks.positive("reward_scale", reward_scale)
        action_fraction = _fraction("action_fraction", action_fraction)
        if clip_obs is not None:
            clip_obs = checks.positive("clip_obs", clip_obs)
        inner = env
        if terminal_as_potential:
            inner = TerminalPotential(inner, gamma=gamma)
        if reward_scale != 1.0:
            inner = ScaleReward(inner, reward_scale)
        if action_fraction != 1.0:
            inner = ActionFraction(inner, action_fraction)
        if clip_obs is not None:
            inner = ClipObservation(inner, clip_obs)
        gym.Wrapper.__init__(self, inner)
        self._given = env
        self.terminal_as_potential = terminal_as_potential
        self.gamma = gamma
        self.reward_scale = reward_scale
        self.action_fraction = action_fraction
        self.clip_obs = clip_obs

    @property
    def spec(self):
        """The given env's spec with this wrapper added (not the parts it is made of), so that
        ``gym.make(env.spec)`` makes it again."""
        if self._cached_spec is None and self._given.spec is not None:
            spec = copy.deepcopy(self._given.spec)
            spec.additional_wrappers += (self.wrapper_spec(**self._saved_kwargs),)
            self._cached_spec = spec
        return self._cached_spec
