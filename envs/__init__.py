"""minjerk-bench tasks: reaching environments scored by jerk, and their mathematics.

``import envs`` registers the suite under the ``MinJerk`` namespace; nothing else happens at
import (no torch, no MuJoCo until an arm environment is made) but a check of an installed
copy: it raises ImportError when another distribution shares its ``envs/`` or ``agents/``
folder (``envs._install``).
"""

from envs._install import check_install as _check_install
from envs.analytic import (
    QuinticPlan,
    cost_constant,
    discrete_min_derivative_cost,
    discrete_min_jerk_cost,
    min_derivative,
    min_derivative_cost,
    min_jerk,
    min_jerk_cost,
    peak_to_mean_speed_ratio,
    quintic_to_rest,
)
from envs.arm_memory import ArmEventFeatures as ArmEventFeatures
from envs.memory import EventFeatures as EventFeatures
from envs.registration import ARM_ENV_IDS, ENV_IDS, POINT_ENV_IDS, register_suite
from envs.tasks import TASKS, TaskSpec, register_task, task_spec
from envs.wrappers import GenericLearnerWrapper as GenericLearnerWrapper

_check_install()
register_suite()

__all__ = [
    "ARM_ENV_IDS",
    "ArmEventFeatures",
    "ENV_IDS",
    "EventFeatures",
    "POINT_ENV_IDS",
    "TASKS",
    "QuinticPlan",
    "TaskSpec",
    "cost_constant",
    "discrete_min_derivative_cost",
    "discrete_min_jerk_cost",
    "min_derivative",
    "min_derivative_cost",
    "min_jerk",
    "min_jerk_cost",
    "peak_to_mean_speed_ratio",
    "quintic_to_rest",
    "register_task",
    "task_spec",
]
