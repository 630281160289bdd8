"""Registration of the suite under the ``MinJerk`` namespace (string entry points: lazy)."""

from __future__ import annotations

import gymnasium as gym

from envs.arm_reach import MAX_STEPS as ARM_MAX_STEPS
from envs.point_reach import MAX_STEPS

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
        (
            POINT_TASKS,
            {
                "entry_point": _POINT,
                "vector_entry_point": _POINT_VECTOR,
                "max_episode_steps": MAX_STEPS,
            },
        ),
        (ARM_TASKS, {"entry_point": _ARM, "max_episode_steps": ARM_MAX_STEPS}),
    )
    for tasks, entry in families:
        for name, kwargs in tasks.items():
            env_id = f"{NAMESPACE}/{name}"
            if env_id not in gym.registry:
                gym.register(id=env_id, kwargs=dict(kwargs), **entry)
