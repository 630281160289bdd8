"""The scored cost of a task: minimum jerk or one of its competing hypotheses.

A task's ``cost`` parameter names what its cost term scores (docs/hypotheses.md):

- ``"jerk"`` (every family; the default): the integrated squared n-th derivative of the
  position (``cost_order``; 3: jerk), over J_n, the optimum of the straight rest-to-rest reach
  (``envs.reaching.cost_normaliser``);
- ``"torque_change"`` (the arm): the integrated squared rate of change of the joint torques
  (Uno, Kawato & Suzuki 1989), over the minimum torque-change cost of the episode's reach on
  the arm (``envs.hypotheses.arm_torque_change_optimum``). On a point mass the force is mass x
  acceleration, so torque change is mass^2 x jerk: the point mass's jerk tasks score it;
- ``"variance"`` (the point mass): the endpoint variance that signal-dependent noise on the
  command would cause (Harris & Wolpert 1998), k^2 sum_j w_j |u_j|^2 over the end and a
  post-movement hold of ``variance_hold`` s, over its minimum for the episode's reach
  (``envs.hypotheses.min_variance_optimum``). The arm's dynamics are nonlinear, so its
  variance has no closed-form optimum to normalise by, and the arm does not offer it.

Each is normalised by its own optimum, so an optimal episode scores about 1 whatever the
reach; every episode's ``info["metrics"]`` holds the ratio of every cost its family defines
(``jerk_ratio`` beside ``torque_change_ratio`` on the arm, beside ``variance_ratio`` on the
point mass), so any movement is scored under each hypothesis.

scipy (the arm's torque-change optimum) is imported when an optimum is first needed.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from envs import checks

__all__ = [
    "COSTS",
    "NOISE_CLIP",
    "VARIANCE_HOLD",
    "arm_torque_change_norm",
    "arm_torque_change_plan",
    "check_cost",
    "unit_min_variance",
    "filter_torque_change_factor",
    "variance_step_weights",
]

#: The costs a family's tasks may score, the default first.
COSTS = {"point": ("jerk", "variance"), "arm": ("jerk", "torque_change")}
#: Default post-movement hold (s) over which the endpoint variance is summed.
VARIANCE_HOLD = 0.5
#: The command noise's standard normal draws are clipped to +-NOISE_CLIP (a change of the
#: noise's variance below 1e-12), which keeps the observation within its finite bounds.
NOISE_CLIP = 8.0


def check_cost(cost: str, family: str) -> str:
    """``cost`` if the family offers it, else ValueError naming the allowed values."""
    allowed = COSTS[family]
    if cost not in allowed:
        raise ValueError(f"cost must be one of {list(allowed)} for this task, got {cost!r}")
    return cost


@lru_cache(maxsize=64)
def variance_step_weights(order: int, steps: int, hold_steps: int) -> np.ndarray:
    """q_j = w_j / V_1 (j = 0..N-1), in units of the reach: A = 1, D = 1.

    w_j (``envs.hypotheses.variance_weights`` with step 1/N) is the position variance summed
    over knots N..N+H that a unit variance of the command held over step j adds; V_1 the
    least such sum over the commands that land at rest on a unit reach
    (``envs.hypotheses.min_variance_optimum`` with k = 1). With the command u_j in units of
    A / D^n, sum_j q_j u_j^2 is the episode's variance over its optimum: 1 for the
    minimum-variance reach, whatever the noise's coefficient k (it cancels).
    """
    from envs.hypotheses import variance_weights

    weights = variance_weights(order, 1.0 / steps, steps, hold_steps)
    out = weights / unit_min_variance(order, steps, hold_steps)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=64)
def unit_min_variance(order: int, steps: int, hold_steps: int) -> float:
    """V_1: the least endpoint variance of a unit reach in unit time at k = 1 (A = D = 1);
    a reach of A m has k^2 A^2 V_1 (m^2) whatever its duration."""
    from envs.hypotheses import min_variance_optimum

    return min_variance_optimum(0.0, 1.0, 1.0, steps, hold_steps, 1.0, order).variance


def filter_torque_change_factor(time_constant: float, step: float) -> float:
    """c with integral over a step of (d act/dt)^2 = c (ctrl - act_0)^2 for the first-order
    filter tau d(act)/dt = ctrl - act, ctrl held: c = (1 - exp(-2 h / tau)) / (2 tau)."""
    tau = checks.positive("time_constant", time_constant)
    h = checks.positive("step", step)
    return -math.expm1(-2.0 * h / tau) / (2.0 * tau)


def _key(values) -> tuple[float, ...]:
    return tuple(round(float(v), 12) for v in np.ravel(values))


def arm_torque_change_norm(start_angles, target, duration: float, steps: int, damping: float):
    """The minimum torque-change cost (N^2 m^2/s) of the arm's reach from rest at
    ``start_angles`` to rest on ``target`` in ``duration`` s over ``steps`` control steps."""
    return arm_torque_change_plan(start_angles, target, duration, steps, damping).cost


def arm_torque_change_plan(start_angles, target, duration: float, steps: int, damping: float):
    """``envs.hypotheses.arm_torque_change_optimum`` of the reach (about 0.3 s), kept per
    reach (the arguments rounded to 12 digits)."""
    return _arm_plan(_key(start_angles), _key(target), float(duration), int(steps), float(damping))


@lru_cache(maxsize=256)
def _arm_plan(start_angles, target, duration, steps, damping):
    from envs.hypotheses import arm_torque_change_optimum

    return arm_torque_change_optimum(
        np.array(start_angles), np.array(target), duration, steps, damping
    )
