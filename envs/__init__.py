"""minjerk-bench tasks: reaching environments scored by jerk, and their mathematics.

``import envs`` registers the suite under the ``MinJerk`` namespace; nothing else happens at
import (no torch, no MuJoCo until an arm environment is made).
"""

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
from envs.registration import ENV_IDS, POINT_ENV_IDS, register_suite

register_suite()

__all__ = [
    "ENV_IDS",
    "POINT_ENV_IDS",
    "QuinticPlan",
    "cost_constant",
    "discrete_min_derivative_cost",
    "discrete_min_jerk_cost",
    "min_derivative",
    "min_derivative_cost",
    "min_jerk",
    "min_jerk_cost",
    "peak_to_mean_speed_ratio",
    "quintic_to_rest",
]
