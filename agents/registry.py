"""``agents.make(name, env)``: one entry point for every agent of the suite."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

#: Every agent name of the suite, in report order.
AGENT_NAMES = ("optimal", "informed", "feedback", "min_jerk", "ppo", "zero")


@runtime_checkable
class Agent(Protocol):
    """Anything with stable-baselines3's ``predict`` (the evaluation path needs nothing else)."""

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


def _task_config(env: Any) -> Any:
    """The published configuration of a task: from an env instance, a vector env or an id."""
    if isinstance(env, str):
        import envs  # noqa: F401  (registers the suite)

        made = gym.make(env)
        try:
            return getattr(made.unwrapped, "config", None) or _ActionSpaceOnly(made.action_space)
        finally:
            made.close()
    base = getattr(env, "unwrapped", env)
    config = getattr(base, "config", None)
    if config is None:
        space = getattr(base, "single_action_space", None) or getattr(base, "action_space", None)
        if space is None:
            raise ValueError(f"env must be a Gymnasium environment or id, got {env!r}")
        return _ActionSpaceOnly(space)
    return config


class _ActionSpaceOnly:
    """What is known of a task outside the suite's families: its action space."""

    def __init__(self, action_space: gym.spaces.Space):
        self.action_space = action_space


class ZeroActionAgent:
    """``zero`` for any Box-action task: the action that does nothing (zeros)."""

    name = "zero"

    def __init__(self, config: _ActionSpaceOnly):
        self.shape = config.action_space.shape
        self.dtype = config.action_space.dtype

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        observation = np.asarray(observation)
        batch = observation.shape[:-1] if observation.ndim > 1 else ()
        return np.zeros(batch + self.shape, dtype=self.dtype), state


def _family(config: Any) -> str:
    """``point``, ``arm`` or ``other``: which baselines know how to drive the task."""
    from envs.point_reach import PointReachConfig

    if isinstance(config, PointReachConfig):
        return "point"
    if type(config).__name__ == "ArmReachConfig":  # no import: that would load MuJoCo
        return "arm"
    return "other"


def agents_for(env: Any) -> tuple[str, ...]:
    """The agent names that apply to a task.

    ``optimal`` is defined for the point mass only, ``informed`` (its counterpart on the
    variants, ``feedback`` on the plain task) for the arm only; tasks of other families (a
    user's new environment) get ``zero`` and ``ppo``.
    """
    family = _family(_task_config(env))
    if family == "point":
        return tuple(n for n in AGENT_NAMES if n != "informed")
    if family == "arm":
        return tuple(n for n in AGENT_NAMES if n != "optimal")
    return ("ppo", "zero")


def make(name: str, env: Any, **kwargs: Any) -> Agent:
    """Build agent ``name`` for ``env`` (an instance, a vector env or an id).

    ``ppo`` takes ``model=DIR`` (a run folder; by default the task's shipped reference policy).
    Unknown names raise ``ValueError`` listing the valid ones.
    """
    config = _task_config(env)
    if name == "ppo":
        from agents.ppo import PPOAgent

        env_id = env if isinstance(env, str) else getattr(getattr(env, "spec", None), "id", None)
        return PPOAgent.load(kwargs.pop("model", None), env_id=env_id, **kwargs)
    family = _family(config)
    if family == "point":
        from agents.point_baselines import POINT_AGENTS as table
    elif family == "arm":
        from agents.arm_baselines import ARM_AGENTS as table
    else:
        table = {"zero": ZeroActionAgent}
    if name not in table:
        valid = sorted(set(table) | {"ppo"})
        raise ValueError(f"agent must be one of {valid}, got {name!r}")
    if kwargs:
        raise ValueError(f"agent {name!r} takes no options, got {sorted(kwargs)}")
    return table[name](config)
