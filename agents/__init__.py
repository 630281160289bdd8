"""minjerk-bench controllers: analytic baselines, PPO and the evaluation path.

``agents.make(name, env)`` builds any agent of the suite; every agent has stable-baselines3's
``predict(observation, state=None, episode_start=None, deterministic=True)``. Importing it
imports ``envs``, whose install check refuses a copy that shares its folders with another
distribution.
"""

import envs  # noqa: F401  (registers the suite and checks the install)
from agents.controllers import (
    discrete_min_derivative_plan,
    discrete_min_jerk_plan,
    hoff_arbib_jerk,
    hoff_arbib_system,
    replanning_control,
    replanning_gains,
    replanning_jerk,
)
from agents.registry import (
    AGENT_NAMES,
    Agent,
    AgentSpec,
    agent_names,
    agents_for,
    make,
    register,
    unregister,
)

__all__ = [
    "AGENT_NAMES",
    "Agent",
    "AgentSpec",
    "agent_names",
    "agents_for",
    "discrete_min_derivative_plan",
    "discrete_min_jerk_plan",
    "hoff_arbib_jerk",
    "hoff_arbib_system",
    "make",
    "register",
    "replanning_control",
    "replanning_gains",
    "replanning_jerk",
    "unregister",
]
