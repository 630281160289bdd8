"""``agents.make(name, env)``: one entry point for every agent of the suite."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

#: Every agent name of the suite, in report order.
AGENT_NAMES = ("optimal", "feedback", "min_jerk", "ppo", "zero")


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
            return made.unwrapped.config
        finally:
            made.close()
    base = getattr(env, "unwrapped", env)
    config = getattr(base, "config", None)
    if config is None:
        raise ValueError(f"env must be a minjerk-bench environment or id, got {env!r}")
    return config


def _is_point(config: Any) -> bool:
    from envs.point_reach import PointReachConfig

    return isinstance(config, PointReachConfig)


def agents_for(env: Any) -> tuple[str, ...]:
    """The agent names that apply to a task (``optimal`` is defined for the point mass only)."""
    config = _task_config(env)
    names = AGENT_NAMES if _is_point(config) else tuple(n for n in AGENT_NAMES if n != "optimal")
    return names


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
    if _is_point(config):
        from agents.point_baselines import POINT_AGENTS as table
    else:
        from agents.arm_baselines import ARM_AGENTS as table
    if name not in table:
        valid = sorted(set(table) | {"ppo"})
        raise ValueError(f"agent must be one of {valid}, got {name!r}")
    if kwargs:
        raise ValueError(f"agent {name!r} takes no options, got {sorted(kwargs)}")
    return table[name](config)
