"""Registration of the suite under the ``MinJerk`` namespace (string entry points: lazy).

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

import inspect
from typing import Any

import gymnasium as gym

NAMESPACE = "MinJerk"
_POINT = "envs.point_reach:PointReachEnv"
_POINT_VECTOR = "envs.point_reach_vector:PointReachVectorEnv"
_ARM = "envs.arm_reach:ArmReachEnv"

#: id -> kwargs of the point-mass tasks. The variants need a wider action range: the feedback
#: correction after a jump or a push is several times the nominal peak jerk.
POINT_TASKS: dict[str, dict] = {
    "PointReach1D-v0": {"dim": 1},
    "PointReach2D-v0": {"dim": 2},
    "PointReach3D-v0": {"dim": 3},
    "PointReach2D-TargetJump-v0": {"dim": 2, "target_jump": True, "action_scale": 8.0},
    "PointReach2D-Perturbed-v0": {"dim": 2, "perturbation": True, "action_scale": 4.0},
}

#: id -> kwargs of the arm tasks (MuJoCo is imported only when one is made).
ARM_TASKS: dict[str, dict] = {
    "ArmReach-v0": {},
    "ArmReach-TargetJump-v0": {"target_jump": True},
    "ArmReach-Perturbed-v0": {"perturbation": True},
}

POINT_ENV_IDS = tuple(f"{NAMESPACE}/{name}" for name in POINT_TASKS)
ARM_ENV_IDS = tuple(f"{NAMESPACE}/{name}" for name in ARM_TASKS)
ENV_IDS = POINT_ENV_IDS + ARM_ENV_IDS


def register_suite() -> None:
    """Register every id once; a second call (or a second import) changes nothing."""
    families = (
        (POINT_TASKS, {"entry_point": _POINT, "vector_entry_point": _POINT_VECTOR}),
        (ARM_TASKS, {"entry_point": _ARM}),
    )
    for tasks, entry in families:
        for name, kwargs in tasks.items():
            env_id = f"{NAMESPACE}/{name}"
            if env_id not in gym.registry:
                gym.register(id=env_id, kwargs=dict(kwargs), max_episode_steps=None, **entry)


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
    the task's configuration class, without making the env: an unknown argument is a
    ``TypeError`` and a bad duration, control step or hold a ``ValueError``, as the env
    would raise. Only the suite's ids (``ENV_IDS``) are known.
    """
    if env_id not in ENV_IDS:
        raise ValueError(f"env_id must be one of {ENV_IDS}, got {env_id!r}")
    merged = {**gym.spec(env_id).kwargs, **kwargs}
    if env_id in POINT_ENV_IDS:
        from envs.point_reach import PointReachConfig, PointReachEnv

        config_class, env_class = PointReachConfig, PointReachEnv
    else:
        from envs.arm_reach import ArmReachConfig, ArmReachEnv

        config_class, env_class = ArmReachConfig, ArmReachEnv
    arguments = inspect.signature(env_class).bind(**merged)
    arguments.apply_defaults()
    fields = {
        name: tuple(value) if name.endswith("_range") else value
        for name, value in arguments.arguments.items()
        if name in _HORIZON_ARGUMENTS and name in config_class.__dataclass_fields__
    }
    return config_class(**fields).max_steps
