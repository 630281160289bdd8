"""Registration of the suite's tasks (``envs.tasks.TASKS``) under the ``MinJerk`` namespace.

Entry points are strings, so an environment's module (MuJoCo for the arm) is imported only
when one is made. ``POINT_TASKS``, ``ARM_TASKS`` and the id tuples are read off the table.

The ids register no ``max_episode_steps``: every episode ends by itself (``terminated``) at
its horizon, the longest episode that its ``duration_range`` (and the arm's
``hold_duration``) allows, and ``gym.make`` stacks a ``TimeLimit`` of a registered
``max_episode_steps`` above the env whatever kwargs it is given, so a registered limit would
cut the episodes of a longer ``duration_range`` chosen in ``gym.make(id, duration_range=...)``.
Instead each env's ``spec`` (what ``gym.make(id).spec``, its wrappers and the vector
environments report) carries ``max_episode_steps`` = the horizon of the configuration it was
made with, and :func:`max_episode_steps` computes it without making the env (and without
importing MuJoCo). ``gym.make(id, max_episode_steps=k)`` still adds Gymnasium's
``TimeLimit`` of k steps.
"""

from __future__ import annotations

import importlib
import inspect
from typing import Any

import gymnasium as gym

from envs.tasks import FAMILY_CONFIGS, NAMESPACE, TASKS, register_spec, task_spec


def _names(family: str) -> dict[str, dict]:
    return {spec.name: dict(spec.kwargs) for spec in TASKS if spec.family == family}


#: name (the id without its namespace) -> kwargs of the point-mass tasks of ``envs.tasks.TASKS``.
POINT_TASKS: dict[str, dict] = _names("point")
#: name -> kwargs of the arm tasks of ``envs.tasks.TASKS``.
ARM_TASKS: dict[str, dict] = _names("arm")

POINT_ENV_IDS = tuple(f"{NAMESPACE}/{name}" for name in POINT_TASKS)
ARM_ENV_IDS = tuple(f"{NAMESPACE}/{name}" for name in ARM_TASKS)
#: Every id of the suite, in the order of ``envs.tasks.TASKS``.
ENV_IDS = tuple(spec.id for spec in TASKS)


def register_suite() -> None:
    """Register every id of ``envs.tasks.TASKS`` once; a second call (or a second import)
    changes nothing."""
    for spec in TASKS:
        register_spec(spec)


#: The constructor arguments that a task's horizon depends on (each configuration has some).
_HORIZON_ARGUMENTS = (
    "control_step",
    "physics_step",
    "duration_range",
    "hold_duration",
    "cost_order",
)


def max_episode_steps(env_id: str, **kwargs: Any) -> int:
    """Control steps of the longest episode of ``gym.make(env_id, **kwargs)``: its horizon.

    Computed from the constructor's defaults, the id's registered kwargs and ``kwargs`` by
    the configuration class of the task's family, without making the env: an unknown argument is a
    ``TypeError`` and a bad duration, control step or hold a ``ValueError``, as the env
    would raise. Only the suite's ids (``ENV_IDS``) are known.
    """
    if env_id not in ENV_IDS:
        raise ValueError(f"env_id must be one of {ENV_IDS}, got {env_id!r}")
    spec = task_spec(env_id)
    merged = {**gym.spec(env_id).kwargs, **kwargs}
    env_class, config_class = _load(spec.entry_point), _load(FAMILY_CONFIGS[spec.family])
    arguments = inspect.signature(env_class).bind(**merged)
    arguments.apply_defaults()
    fields = {
        name: tuple(value) if name.endswith("_range") else value
        for name, value in arguments.arguments.items()
        if name in _HORIZON_ARGUMENTS and name in config_class.__dataclass_fields__
    }
    return config_class(**fields).max_steps


def _load(target: str) -> Any:
    """``"module:attribute"`` -> the attribute (the module imported on first use)."""
    module, _, attribute = target.partition(":")
    return getattr(importlib.import_module(module), attribute)
