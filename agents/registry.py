"""``agents.make(name, env)``: one entry point for every agent of the suite.

The registry is the one list of the agents: each :class:`AgentSpec` names an agent, the tasks
it applies to (task families, or a predicate of the task's :class:`envs.tasks.TaskSpec` and
configuration), how it is built, its colour in the report's figures and a short description.
Its order is the report's order. :func:`register` adds an agent and :func:`unregister` removes
it. A task's family is its spec's (:func:`task_of`), never read off an id or a class name.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

from envs.tasks import TaskSpec, registered_spec, spec_from_config, task_spec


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


def task_config(env: Any, **kwargs: Any) -> Any:
    """The published configuration of a task: from an env instance, a vector env or an id
    (``gym.make(env, **kwargs)``); for a task outside the suite's families, its action space."""
    if isinstance(env, str):
        import envs  # noqa: F401  (registers the suite)

        made = gym.make(env, **kwargs)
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


def task_of(env: Any, **kwargs: Any) -> TaskSpec:
    """The :class:`envs.tasks.TaskSpec` of a task: from an id (``gym.make(env, **kwargs)``,
    :func:`envs.tasks.task_spec`), or from an env instance or vector env (the spec of its id
    where that is a task of the table or of ``register_task``; else derived from its
    configuration)."""
    if isinstance(env, str):
        return task_spec(env, **kwargs)
    base = getattr(env, "unwrapped", env)
    env_id = getattr(getattr(env, "spec", None) or getattr(base, "spec", None), "id", None)
    known = registered_spec(env_id)
    if known is not None:
        return known
    entry = getattr(getattr(base, "spec", None), "entry_point", None)
    return spec_from_config(env_id, getattr(base, "config", None), entry)


def _has_box_actions(task: TaskSpec, config: Any) -> bool:
    """Whether the task is of a suite family or acts in a Gymnasium ``Box``."""
    box = isinstance(getattr(config, "action_space", None), gym.spaces.Box)
    return task.family is not None or box


def _load(target: str) -> Any:
    """``"module:attribute"`` -> the attribute (the module imported on first use)."""
    module, _, attribute = target.partition(":")
    return getattr(importlib.import_module(module), attribute)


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


@dataclass(frozen=True)
class ByFamily:
    """Builds an agent from its class for the task's family (``"module:Class"``, given the
    task's configuration); ``other`` is the class for tasks outside the families."""

    classes: Mapping[str, str]
    other: str | None = None

    def __call__(self, config: Any, env: Any, **options: Any) -> Agent:
        target = self.classes.get(task_of(env).family or "", self.other)
        if target is None:
            raise ValueError(f"no class for the task family of {config!r}")
        return _load(target)(config, **options)


@dataclass(frozen=True)
class AgentSpec:
    """One agent of the suite.

    ``applies_to`` is a set of task families (``point``, ``arm``: the ``family`` of the task's
    spec, :func:`task_of`) or a predicate ``(task, config) -> bool`` of the task's spec and
    configuration (:func:`task_config`); ``build(config, env, **options)`` returns the agent
    (``options`` only where ``takes_options``); ``colour`` is its Matplotlib colour in the
    report; ``description`` is one short phrase. With ``model_anywhere`` the agent applies to
    every task when ``model=DIR`` names its run (whose records say which task it is for).
    """

    name: str
    applies_to: frozenset[str] | Callable[[TaskSpec, Any], bool]
    build: Callable[..., Agent]
    colour: str
    description: str
    takes_options: bool = False
    model_anywhere: bool = False

    def applies(self, task: TaskSpec, config: Any) -> bool:
        """Whether the agent applies to the task of spec ``task`` and configuration ``config``."""
        if callable(self.applies_to):
            return bool(self.applies_to(task, config))
        return task.family in self.applies_to


def family_agent(name: str, colour: str, description: str, **classes: str) -> AgentSpec:
    """An agent with one class per family (``point="module:Class"``): it applies to those."""
    return AgentSpec(name, frozenset(classes), ByFamily(classes), colour, description)


def cost_agent(name: str, family: str, cost: str, target: str, colour: str, description: str):
    """An agent of one family that applies to its tasks scoring ``cost`` (``envs.costs``)."""
    return AgentSpec(
        name,
        lambda task, config: task.family == family and config.cost == cost,
        ByFamily({family: target}),
        colour,
        description,
    )


def _build_ppo(config: Any, env: Any, **options: Any) -> Agent:
    from agents.ppo import PPOAgent

    env_id = env if isinstance(env, str) else getattr(getattr(env, "spec", None), "id", None)
    return PPOAgent.load(options.pop("model", None), env_id=env_id, **options)


def generic_agent(name: str, colour: str, description: str) -> AgentSpec:
    """A generic algorithm (``agents.generic``): it applies to the tasks with a shipped run
    (``models/<name>/<task>/``) and, given ``model=DIR`` (a zoo run), to that run's task."""
    from agents.generic import build_generic, shipped_folder

    return AgentSpec(
        name,
        lambda task, config: shipped_folder(name, task.id) is not None,
        build_generic(name),
        colour,
        description,
        takes_options=True,
        model_anywhere=True,
    )


_POINT = "agents.point_baselines:"
_ARM = "agents.arm_baselines:"

#: The suite's agents, in report order.
_BUILTIN = (
    family_agent(
        "optimal", "k", "point mass: the exact optimum of the reward", point=_POINT + "OptimalAgent"
    ),
    family_agent(
        "informed",
        "tab:purple",
        "arm: feedback that knows the task's jump and push statistics",
        arm=_ARM + "InformedAgent",
    ),
    family_agent(
        "feedback",
        "tab:blue",
        "minimum-jerk plan re-made from every observation",
        point=_POINT + "FeedbackAgent",
        arm=_ARM + "FeedbackAgent",
    ),
    family_agent(
        "min_jerk",
        "tab:orange",
        "open-loop minimum-jerk plan from the first observation",
        point=_POINT + "MinJerkAgent",
        arm=_ARM + "MinJerkAgent",
    ),
    cost_agent(
        "min_variance",
        "point",
        "variance",
        _POINT + "MinVarianceAgent",
        "tab:brown",
        "point mass: open-loop least endpoint variance (Harris & Wolpert), variance tasks",
    ),
    cost_agent(
        "min_torque_change",
        "arm",
        "torque_change",
        _ARM + "MinTorqueChangeAgent",
        "tab:pink",
        "arm: least torque change (Uno et al.), tracked, torque-change tasks",
    ),
    AgentSpec(
        "ppo",
        lambda task, config: True,
        _build_ppo,
        "tab:green",
        "a PPO policy (--model DIR; default: the task's reference policy)",
        takes_options=True,
    ),
    generic_agent(
        "generic_ppo",
        "tab:olive",
        "SB3's PPO MlpPolicy trained by rl-zoo3 (hyperparams/generic_ppo.yml), where shipped",
    ),
    generic_agent(
        "sac",
        "tab:cyan",
        "SB3's SAC MlpPolicy trained by rl-zoo3 (hyperparams/sac.yml), where shipped",
    ),
    AgentSpec(
        "zero",
        _has_box_actions,
        ByFamily(
            {"point": _POINT + "ZeroAgent", "arm": _ARM + "ZeroAgent"},
            other="agents.registry:ZeroActionAgent",
        ),
        "tab:gray",
        "the action that does nothing (any Box-action task)",
    ),
)

_AGENTS: dict[str, AgentSpec] = {spec.name: spec for spec in _BUILTIN}

#: The suite's own agent names, in report order (:func:`agent_names` adds registered ones).
AGENT_NAMES = tuple(_AGENTS)


def register(spec: AgentSpec) -> None:
    """Add ``spec`` after the registered agents; ValueError if its name is taken."""
    if spec.name in _AGENTS:
        raise ValueError(f"agent {spec.name!r} is already registered")
    _AGENTS[spec.name] = spec


def unregister(name: str) -> None:
    """Remove agent ``name`` (KeyError if none); the suite's own agents stay."""
    if name in AGENT_NAMES:
        raise ValueError(f"agent {name!r} is one of the suite's own agents")
    del _AGENTS[name]


def agent_names() -> tuple[str, ...]:
    """Every registered agent name, in report order."""
    return tuple(_AGENTS)


def agent_spec(name: str) -> AgentSpec:
    """The registry's entry of agent ``name`` (KeyError if none)."""
    return _AGENTS[name]


def agent_colour(name: str, default: str | None = None) -> str | None:
    """The report's colour of agent ``name``; ``default`` for a name not registered."""
    spec = _AGENTS.get(name)
    return spec.colour if spec is not None else default


def agents_for(env: Any) -> tuple[str, ...]:
    """The agent names that apply to a task (an instance, a vector env or an id), in report
    order: each agent declares where it applies (:attr:`AgentSpec.applies_to`), which is
    read against the task's spec (:func:`task_of`)."""
    task, config = task_of(env), task_config(env)
    return tuple(name for name, spec in _AGENTS.items() if spec.applies(task, config))


def make(name: str, env: Any, **kwargs: Any) -> Agent:
    """Build agent ``name`` for ``env`` (an instance, a vector env or an id).

    ``ppo`` takes ``model=DIR`` (a run folder; by default the task's shipped reference policy);
    ``generic_ppo`` and ``sac`` take ``model=DIR`` (a zoo run folder; by default the task's
    shipped run, ``agents.generic``), and with it apply to any task the run was trained on.
    A name that is unknown or does not apply to the task raises ``ValueError`` listing the
    valid ones; options an agent does not take raise ``ValueError``.
    """
    task, config = task_of(env), task_config(env)
    spec = _AGENTS.get(name)
    own_run = spec is not None and spec.model_anywhere and kwargs.get("model") is not None
    if spec is None or not (own_run or spec.applies(task, config)):
        valid = sorted(n for n, s in _AGENTS.items() if s.applies(task, config))
        raise ValueError(f"agent must be one of {valid}, got {name!r}")
    if kwargs and not spec.takes_options:
        raise ValueError(f"agent {name!r} takes no options, got {sorted(kwargs)}")
    return spec.build(config, env, **kwargs)
