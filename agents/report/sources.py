"""What the figures draw beyond the tables: the jobs' trajectories and evaluations of the
shipped PPO policies (the cost-order speed profiles and the gain-actor feedback gains), and the
learning curves of every algorithm (``curve.csv`` of the PPO runs and of the generic runs).

Which policies a figure evaluates is read off the task specs (``envs.tasks``): the policies of
a task are its own folder under ``models/`` and those of its presets that are not stages
(``TaskSpec.policy_names``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.report.figures import _speed
from envs.tasks import TaskSpec, known_tasks


def shown_policies(model_root: Path, chosen) -> list[tuple[TaskSpec, Path]]:
    """(spec, folder) of the policies of the tasks for which ``chosen(spec)`` holds, in task
    order and, within a task, its own policy first."""
    return [
        (spec, Path(model_root) / name)
        for spec in known_tasks()
        if chosen(spec)
        for name in spec.policy_names()
    ]


def gain_folders(model_root: Path) -> list[Path]:
    """The policy folders of the point-mass tasks (family ``point``), sorted by name: those
    that hold a gain actor have feedback gains to show."""
    return sorted(folder for _, folder in shown_policies(model_root, _is_point))


def _is_point(spec: TaskSpec) -> bool:
    return spec.family == "point"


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
    for folder in gain_folders(model_root):
        if not (folder / "model.zip").exists():
            continue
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


#: The figures that a task's spec may name (``TaskSpec.figures``): its policies of other cost
#: orders, and the hand paths of its first episodes to the centre-out targets.
ORDERS_FIGURE = "speed_profiles_by_order"
CENTRE_OUT_FIGURE = "arm_centre_out"


def _order_folders(model_root: Path) -> list[tuple[TaskSpec, Path]]:
    """(spec, folder) of the policies that the cost-order figure evaluates: those of the tasks
    whose spec names the figure."""
    return shown_policies(model_root, lambda spec: ORDERS_FIGURE in spec.figures)


def cost_order_profiles(model_root: Path) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Normalised speed profiles of the cost-order PPO policies on one episode (seed 0) of
    their task with their own env kwargs, by cost order (the first policy of an order)."""
    import agents
    from agents.evaluation import evaluate
    from agents.registry import task_config

    profiles = {}
    for spec, folder in _order_folders(model_root):
        if not (folder / "model.zip").exists():
            continue
        agent = agents.make("ppo", spec.id, model=folder)
        order = task_config(spec.id, **agent.env_kwargs).cost_order
        if order in profiles:
            continue
        result = evaluate(agent, spec.id, 1, 0, env_kwargs=agent.env_kwargs, agent_name="ppo")
        tr = result.trajectories
        duration = result.episodes[0]["duration"]
        amplitude = result.episodes[0]["amplitude"]
        profiles[order] = (tr["t"][0] / duration, _speed(tr["vel"][0]) / (amplitude / duration))
    return dict(sorted(profiles.items()))


#: The tasks of ``learning_curves_all.png``, one panel each, and the algorithms it draws.
ALL_CURVES_TASKS = ("MinJerk/PointReach1D-v0", "MinJerk/PointReach2D-v0", "MinJerk/ArmReach-v0")
ALL_CURVES_GENERIC = ("generic_ppo", "sac")
#: The baseline drawn as a horizontal line: the first of these with a result on the task.
ALL_CURVES_BASELINES = ("optimal", "min_jerk")


def _curve_columns(path: Path, columns: tuple[str, ...]) -> dict[str, np.ndarray] | None:
    """The named columns of a curve CSV as float arrays (missing cells as NaN); None without
    the file, a row or one of the columns."""
    import csv

    if not path.is_file():
        return None
    with path.open() as file:
        rows = list(csv.DictReader(file))
    if not rows or any(c not in rows[0] for c in columns):
        return None
    return {
        c: np.array([float(r[c]) if r[c] not in ("", "nan") else np.nan for r in rows])
        for c in columns
    }


def ppo_chain(model_root: Path, name: str) -> list[Path]:
    """The shipped PPO run ``name`` and the runs it was warm-started from (its ``config.yml``'s
    ``init_from``, followed back), first stage first; those without a folder are left out."""
    import yaml

    chain: list[Path] = []
    folder = Path(model_root) / name
    while folder.is_dir() and folder not in chain:
        chain.insert(0, folder)
        config = folder / "config.yml"
        record = yaml.safe_load(config.read_text()) if config.is_file() else None
        start = ((record or {}).get("hyperparams") or {}).get("init_from")
        if not start:
            break
        folder = Path(model_root) / Path(start).name
    return chain


def all_learning_curves(model_root: Path, results) -> dict[str, dict[str, Any]]:
    """What ``learning_curves_all.png`` draws, per task of :data:`ALL_CURVES_TASKS` with a
    curve: ``ppo`` (the deterministic evaluations of its chain of stages, each stage's steps
    after the previous stage's last, and the steps where each later stage starts), the generic
    agents' training curves (median training-episode return), and ``baseline`` (the agent of
    :data:`ALL_CURVES_BASELINES` with a result on the task and its mean return)."""
    from agents.report.manifest import _round_relative

    drawn: dict[str, dict[str, Any]] = {}
    for task in ALL_CURVES_TASKS:
        name = task.split("/")[-1]
        item: dict[str, Any] = {}
        stages, names, offset, starts = [], [], 0.0, []
        for folder in ppo_chain(model_root, name):
            curve = _curve_columns(folder / "curve.csv", ("steps", "return"))
            if curve is None:
                continue
            if stages:
                starts.append(offset)
            stages.append((curve["steps"] + offset, curve["return"]))
            names.append(folder.name)
            offset += curve["steps"][-1]
        if stages:
            item["ppo"] = {
                "steps": np.concatenate([s for s, _ in stages]),
                "return": _round_relative(np.concatenate([r for _, r in stages]), 4),
                "stages": names,
                "starts": np.array(starts),
            }
        for agent in ALL_CURVES_GENERIC:
            curve = _curve_columns(
                Path(model_root) / agent / name / "curve.csv", ("steps", "return_median")
            )
            if curve is not None:
                item[agent] = {
                    "steps": curve["steps"],
                    "return": _round_relative(curve["return_median"], 4),
                }
        if not item:
            continue
        means = {r["agent"]: r["summary"]["return"]["mean"] for r in results if r["env"] == task}
        baseline = next((a for a in ALL_CURVES_BASELINES if means.get(a) is not None), None)
        if baseline is not None:
            item["baseline"] = {"agent": baseline, "return": float(means[baseline])}
        drawn[name] = item
    return drawn
