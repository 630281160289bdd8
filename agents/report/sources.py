"""What the figures draw beyond the tables: the jobs' trajectories and evaluations of the
shipped PPO policies (the cost-order speed profiles and the gain-actor feedback gains)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.report.figures import _speed


def gain_schedules(model_root: Path) -> dict[str, dict[str, Any]]:
    """Feedback gains of the shipped gain-actor PPO policies beside the LQ optimum's.

    name -> {"env", "t" (t/D of each step), "learned", "optimal"}: (steps, order) arrays of
    K in ``u = -K e`` (units of A and D, the layout of ``agents.point_baselines.lq_solution``).
    """
    import gymnasium as gym

    import envs  # noqa: F401  (registers the tasks)
    from agents.point_baselines import lq_solution
    from agents.policies import AxisSharedPolicy
    from agents.ppo import PPOAgent
    from envs.point_reach import peak_normalised_input

    out: dict[str, dict[str, Any]] = {}
    for folder in sorted(Path(model_root).glob("PointReach*")):
        if folder.name.endswith("-stage1") or not (folder / "model.zip").exists():
            continue  # stage-1 policies are a step of a recipe, not a reference policy
        agent = PPOAgent.load(folder)
        policy = agent.model.policy
        if not isinstance(policy, AxisSharedPolicy) or policy.mlp_extractor.actor_kind != "gain":
            continue
        env = gym.make(agent.env_id, **agent.env_kwargs)
        try:
            config = env.unwrapped.config
        finally:
            env.close()
        steps = config.steps_for(config.duration_range[0])
        weights = config.weights
        optimal, _ = lq_solution(
            config.cost_order, steps, weights.cost_weight, weights.terminal_weight
        )
        unit = config.action_scale * peak_normalised_input(config.cost_order)  # input of action 1
        out[folder.name] = {
            "env": agent.env_id,
            "t": np.arange(steps) / steps,
            "learned": -unit * policy.gain_schedule(steps),
            "optimal": np.asarray(optimal),
        }
    return out


def _load_trajectories(jobs, out_dir: Path) -> dict[str, dict[str, dict[str, np.ndarray]]]:
    """task -> agent -> trajectories (from the jobs' .npz files)."""
    out: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    for job in jobs:
        path = job.trajectories_path(out_dir)
        if path.exists():
            with np.load(path) as data:
                out.setdefault(job.env_id, {})[job.agent] = {k: data[k] for k in data.files}
    return out


def _one_episode_per_target(tr: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The first episode that reaches for each distinct target (the centre-out figure)."""
    if not tr:
        return tr
    targets = np.round(tr["target"][:, 0], 4)  # the first target of each episode (mm)
    _, first = np.unique(targets, axis=0, return_index=True)
    keep = np.sort(first)
    return {k: v[keep] for k, v in tr.items()}


def _order_folders(model_root: Path) -> dict[int, Path]:
    """cost order -> the folder of the cost-order experiment's PPO policy on the 1-D reach."""
    folders = {3: Path(model_root) / "PointReach1D-v0"}
    for order in (2, 4):
        folders[order] = Path(model_root) / f"PointReach1D-v0-order{order}"
    return folders


def cost_order_profiles(model_root: Path) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Normalised speed profiles of the cost-order PPO policies on one 1-D episode (seed 0)."""
    import agents
    from agents.evaluation import evaluate

    profiles = {}
    for order, folder in sorted(_order_folders(model_root).items()):
        if not (folder / "model.zip").exists():
            continue
        kwargs = {"cost_order": order} if order != 3 else {}
        agent = agents.make("ppo", "MinJerk/PointReach1D-v0", model=folder)
        result = evaluate(
            agent, "MinJerk/PointReach1D-v0", 1, 0, env_kwargs=kwargs, agent_name="ppo"
        )
        tr = result.trajectories
        duration = result.episodes[0]["duration"]
        amplitude = result.episodes[0]["amplitude"]
        profiles[order] = (tr["t"][0] / duration, _speed(tr["vel"][0]) / (amplitude / duration))
    return profiles
