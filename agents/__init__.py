"""minjerk-bench controllers: analytic baselines, PPO and the evaluation path."""

from agents.controllers import (
    discrete_min_derivative_plan,
    discrete_min_jerk_plan,
    hoff_arbib_jerk,
    hoff_arbib_system,
    replanning_control,
    replanning_gains,
    replanning_jerk,
)

__all__ = [
    "discrete_min_derivative_plan",
    "discrete_min_jerk_plan",
    "hoff_arbib_jerk",
    "hoff_arbib_system",
    "replanning_control",
    "replanning_gains",
    "replanning_jerk",
]
