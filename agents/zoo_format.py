"""The values of an rl-baselines3-zoo hyperparameter block as the zoo writes them.

``normalize`` (a bool or a dict), schedules (``lin_<value>``), ``policy_kwargs`` (a dict or a
``dict(...)`` string) and ``policy`` (an SB3 name or a dotted path). Training builds PPO from
them (``agents.training``) and the policy loader reads ``normalize`` from a run's config
(``agents.ppo``); this module imports nothing of the project.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any


def parse_schedule(value: Any) -> float | Callable[[float], float]:
    """``"lin_3e-4"`` -> a linear schedule 3e-4 * progress_remaining (zoo); numbers as is."""
    if isinstance(value, str):
        if value.startswith("lin_"):
            initial = float(value[4:])

            def schedule(progress_remaining: float) -> float:
                return progress_remaining * initial

            schedule.__qualname__ = f"linear_schedule({initial})"
            return schedule
        return float(value)
    return value


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """Zoo's ``policy_kwargs``: a dict, or a ``"dict(...)"`` string evaluated with ``nn``.

    The string comes from the project's own YAML file (trusted), as in rl-baselines3-zoo.
    """
    if value is None:
        return {}
    if isinstance(value, str):
        import torch as th
        from torch import nn

        value = eval(value, {"__builtins__": {}}, {"dict": dict, "nn": nn, "th": th})
    if not isinstance(value, Mapping):
        raise ValueError(f"policy_kwargs must be a dict or a 'dict(...)' string, got {value!r}")
    value = dict(value)
    activation = value.get("activation_fn")
    if isinstance(activation, str):
        from torch import nn

        value["activation_fn"] = getattr(nn, activation.split(".")[-1])
    return value


def _import_class(key: str, path: str) -> Any:
    """The object a dotted ``path`` names (``module.Class``); ValueError naming ``key``."""
    import importlib

    module_name, _, class_name = path.rpartition(".")
    try:
        return getattr(importlib.import_module(module_name), class_name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"{key} {path!r} is not an importable class: {error}") from None


def resolve_policy(value: Any) -> Any:
    """Zoo's ``policy``: an SB3 name (``MlpPolicy``) or a dotted path to a policy class
    (``agents.policies.AxisSharedPolicy``), imported here."""
    if not isinstance(value, str) or "." not in value:
        return value
    return _import_class("policy", value)


def parse_normalize(value: Any) -> dict[str, Any] | None:
    """Zoo's ``normalize``: False/None (off), True (obs and reward) or a dict / dict string."""
    if value in (None, False):
        return None
    if value is True:
        return {}
    if isinstance(value, str):
        value = eval(value, {"__builtins__": {}}, {"dict": dict})
    if not isinstance(value, Mapping):
        raise ValueError(f"normalize must be a bool or a dict, got {value!r}")
    return dict(value)


def resolve_wrapper(env_wrapper: Any) -> type | None:
    """The Gymnasium wrapper class of a block's ``env_wrapper`` (rl-baselines3-zoo's key: a
    dotted path to the class, or a list of one); None for none. ValueError names the key."""
    import gymnasium as gym

    if env_wrapper is None:
        return None
    if isinstance(env_wrapper, list) and len(env_wrapper) == 1:
        env_wrapper = env_wrapper[0]
    if not isinstance(env_wrapper, str) or "." not in env_wrapper:
        raise ValueError(
            f"env_wrapper must be the dotted path of a gymnasium.Wrapper class (e.g. "
            f"envs.memory.EventFeatures), got {env_wrapper!r}"
        )
    cls = _import_class("env_wrapper", env_wrapper)
    if not (isinstance(cls, type) and issubclass(cls, gym.Wrapper)):
        raise ValueError(f"env_wrapper {env_wrapper!r} is not a gymnasium.Wrapper class")
    return cls
