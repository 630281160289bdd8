"""Lower bounds on the jerk of the variants' episodes that no agent without foresight can beat.

A target jump or a push that an agent cannot see coming costs jerk whatever the agent does.
Both bounds below treat the hand as a point mass whose jerk the agent sets (the arm's hand,
through its activation filter, is close to one: ``min_jerk`` reaches the arm's targets at
1.000 J*), and a reach that ends at rest on the target (zero velocity and acceleration, the
minimum-jerk boundary conditions that the tasks' terminal term asks for). ``jerk_ratio`` is
the episode's jerk cost over J* = 720 A^2 / D^5 of its straight reach.

- :func:`jump_floor`: the expected jerk of the exact optimum over agents that know the jump's
  statistics but not the jump (:func:`agents.point_baselines.jump_lq_solution`, played by the
  point-mass ``optimal`` agent with a terminal weight that makes landing at rest a constraint),
  on a point-mass task with the jump statistics and duration of ``env_id``.
- :func:`push_onset_floor`: a push starts at a control step no agent can foresee, in a
  direction of either sign. Over that first step the agent's jerk j_a was chosen without it,
  and the push adds j_p, so E |j_a +- j_p|^2 = |j_a|^2 + |j_p|^2: averaged over the push's
  sign, an episode costs at least J* plus the push's own jerk over that step (the rest of the
  movement, a reach from the state the push left, costs at least its push-free part; the
  cross terms vanish in the average). The push's jerk is measured on the still arm at rest,
  at the start and at points along the straight path (the least is kept: the hand's
  effective mass changes with the posture).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from agents.rollouts import baseline_records
from envs import checks
from envs.point_reach import PointReachConfig
from envs.tasks import TASKS
from envs.variants import variant_parameters

#: Terminal weight that makes the point-mass optimum land at rest (error about 1e-6 of A).
HARD_TERMINAL_WEIGHT = 1e6
#: Action scale of the point mass of :func:`jump_floor`: large enough that the optimum's
#: input is never clipped (``jerk_ratio`` does not depend on it).
UNBOUNDED_ACTION_SCALE = 1e4
#: Length (m) of the probe reach of :func:`push_onset_floor` at the postures along the path.
PROBE_REACH = 0.02


def _still_episode(env, seed: int, options: dict | None = None):
    """Run the zero command; return (per-step jerk costs, final info)."""
    env.reset(seed=seed, options=options)
    costs = []
    while True:
        _, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape))
        costs.append(float(info["jerk_cost"]))
        if terminated or truncated:
            return np.array(costs), info


def push_onset_floor(
    env_id: str, episodes: int, seed: int, postures: int = 5, **env_kwargs: Any
) -> np.ndarray:
    """Per episode, 1 + (the push's jerk cost over its first control step) / J*.

    ``env_id`` is a task with pushes (``perturbation``); episode j uses seed ``seed + j``. The
    push's first step is measured on the still hand at ``postures`` points from the start to
    the target (fractions 0..1, at rest there; the least is kept; a point mass has no
    posture, and the start alone is used). A bound on the expected
    ``jerk_ratio`` of every agent over the push's two signs, episode by episode.
    """
    count = checks.integer("episodes", episodes, 1)
    seed = checks.integer("seed", seed, 0)
    points = checks.integer("postures", postures, 1, 100)
    env = gym.make(env_id, **env_kwargs)
    try:
        config = env.unwrapped.config
        if not getattr(config, "perturbation", False):
            raise ValueError(f"env_id must be a task with pushes (perturbation), got {env_id!r}")
        if isinstance(config, PointReachConfig):
            points = 1
        step = config.control_step
        floors = np.zeros(count)
        for j in range(count):
            costs, info = _still_episode(env, seed + j)
            metrics, trajectory = info["metrics"], info["trajectory"]
            amplitude, duration = metrics["amplitude"], metrics["duration"]
            start, target = trajectory["pos"][0], trajectory["target"][0]
            onset = round(metrics["perturbation_time"] / step)
            least = costs[onset]
            unit = (target - start) / np.linalg.norm(target - start)
            for fraction in np.linspace(0.0, 1.0, points)[1:]:
                # At rest part of the way along, with a short probe reach on the same line (the
                # push is perpendicular to it); a posture the arm cannot take is skipped.
                here = start + fraction * (target - start)
                options = {"start": here, "target": here + PROBE_REACH * unit}
                try:
                    moved, moved_info = _still_episode(env, seed + j, options)
                except ValueError:
                    continue
                at = round(moved_info["metrics"]["perturbation_time"] / step)
                least = min(least, moved[at])
            floors[j] = 1.0 + least / (720.0 * amplitude**2 / duration**5)
        return floors
    finally:
        env.close()


def _point_jump_task() -> str:
    """The suite's 2-D point-mass task with target jumps: the model of :func:`jump_floor`."""
    return next(
        spec.id
        for spec in TASKS
        if spec.family == "point" and spec.variants == ("target_jump",) and spec.kwargs["dim"] == 2
    )


def jump_floor(env_id: str, episodes: int, seed: int, **env_kwargs: Any) -> np.ndarray:
    """Per episode, the ``jerk_ratio`` of the causal optimum that lands at rest.

    The point-mass task ``MinJerk/PointReach2D-TargetJump-v0`` with ``env_id``'s duration,
    control step, jump window, angles and probability (``env_kwargs`` go to ``env_id``),
    driven by ``optimal`` at terminal weight ``HARD_TERMINAL_WEIGHT``; episode j uses seed
    ``seed + j``, with an action scale that never clips. ``jerk_ratio`` does not depend on
    the amplitude, so the point mass's own amplitudes do not matter; the floor is of jerk
    (cost order 3, two dimensions) whatever else ``env_id`` sets. Its mean over episodes
    estimates the least expected ``jerk_ratio`` of any agent that does not foresee the jump
    (exact in the limit of many episodes); its median is that optimum's median, not a bound
    on every agent's median.
    """
    count = checks.integer("episodes", episodes, 1)
    seed = checks.integer("seed", seed, 0)
    source = gym.make(env_id, **env_kwargs)
    config = source.unwrapped.config
    source.close()
    if not getattr(config, "target_jump", False):
        raise ValueError(f"env_id must be a task with target jumps (target_jump), got {env_id!r}")
    kwargs = {
        "duration_range": tuple(config.duration_range),
        "control_step": config.control_step,
        **variant_parameters(config.target_jump),
        "terminal_weight": HARD_TERMINAL_WEIGHT,
        "action_scale": UNBOUNDED_ACTION_SCALE,
    }
    records = baseline_records("optimal", _point_jump_task(), count, seed, kwargs)
    return np.array([r["jerk_ratio"] for r in records])


#: variant -> (the floor's name, the function that computes it per episode).
FLOORS = {
    "target_jump": ("causal optimum, lands at rest", jump_floor),
    "perturbation": ("push onset bound", push_onset_floor),
}
