"""The benchmark report: tables (markdown, CSV, JSON) and the figures a motor-control paper shows.

Figures (PNG under ``<out>/figures/``), each with axes in units:
(a) ``seed_min_jerk.png``: position, velocity, acceleration and jerk of 10 cm in 0.5 s;
(b) ``speed_profiles_by_order.png``: minimum acceleration/jerk/snap/crackle speed profiles with
    their peak/mean ratios, and PPO's from the cost-order experiment where those policies exist;
(c) ``agents_<task>.png``: speed profiles (and paths in 2-D) of ppo, min_jerk and feedback on
    the same episode;
(d) ``responses.png``: target-jump and perturbation responses (path and speed) of each agent;
(e) ``arm_centre_out.png``: the arm's hand paths to the 8 centre-out targets per agent;
(f) ``summary.png``: jerk_ratio and endpoint_error per agent per task;
(g) ``learning_curves.png``: PPO learning curves of the shipped runs;
(h) ``learned_gains.png``: the feedback gains of the gain-actor PPO policies against the LQ
    optimum's (``AxisSharedPolicy.gain_schedule``).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.io import atomic_write, atomic_write_json, atomic_write_text

#: Columns of the markdown tables: (metric, header, scale, format).
TABLE_COLUMNS = (
    ("jerk_ratio", "jerk / J*", 1.0, "{:.3f}"),
    ("endpoint_error", "endpoint error (mm)", 1e3, "{:.3g}"),
    ("terminal_speed", "terminal speed (mm/s)", 1e3, "{:.3g}"),
    ("success", "success", 1.0, "{:.2f}"),
    ("peak_speed_ratio", "peak/mean speed", 1.0, "{:.3f}"),
    ("max_path_deviation", "path deviation (mm)", 1e3, "{:.3g}"),
    ("ldlj", "LDLJ", 1.0, "{:.2f}"),
    ("sparc", "SPARC", 1.0, "{:.3f}"),
    ("return", "return", 1.0, "{:.3f}"),
)
AGENT_ORDER = ("optimal", "informed", "feedback", "min_jerk", "ppo", "zero")
AGENT_COLOURS = {
    "optimal": "k",
    "informed": "tab:purple",
    "feedback": "tab:blue",
    "min_jerk": "tab:orange",
    "ppo": "tab:green",
    "zero": "tab:gray",
}


def _number(value: Any) -> float:
    """A float; ``None`` (JSON's null for NaN) and missing values as NaN."""
    return math.nan if value is None else float(value)


def _cell(stats: dict[str, float] | None, scale: float, fmt: str) -> str:
    if not stats or not math.isfinite(_number(stats.get("mean"))):
        return "-"
    text = fmt.format(stats["mean"] * scale)
    half = _number(stats.get("ci95"))
    if math.isfinite(half) and half > 0:
        text += " ± " + fmt.format(half * scale)
    return text


def _cost_key(summary: dict[str, Any], metric: str) -> str:
    """``jerk_ratio`` falls back to the task's own order (``snap_ratio`` ...) where needed."""
    if metric in summary or not metric.startswith("jerk_"):
        return metric
    for key in summary:
        if key.endswith("_" + metric.split("_", 1)[1]) and key.split("_")[0] in (
            "acceleration",
            "snap",
            "crackle",
            "pop",
        ):
            return key
    return metric


def summary_table(results: Sequence[dict[str, Any]]) -> list[str]:
    """One row per task, one column per agent: jerk / J*, endpoint error (mm) and success."""
    tasks = list(dict.fromkeys(r["env"] for r in results))
    present = [a for a in AGENT_ORDER if any(r["agent"] == a for r in results)]
    lines = [
        "| task | " + " | ".join(present) + " |",
        "|---" * (len(present) + 1) + "|",
    ]
    for task in tasks:
        cells = []
        for agent in present:
            match = [r for r in results if r["env"] == task and r["agent"] == agent]
            if not match:
                cells.append("")
                continue
            summary = match[0]["summary"]
            ratio = _number(summary.get(_cost_key(summary, "jerk_ratio"), {}).get("mean"))
            error = _number(summary.get("endpoint_error", {}).get("mean")) * 1e3
            success = _number(summary.get("success", {}).get("mean"))
            cells.append(f"{ratio:.3f} / {error:.2g} mm / {success:.0%}")
        lines.append(f"| {task.split('/')[-1]} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Cells: mean jerk cost / J* (the order's analogue where the task scores another")
    lines.append("derivative), mean endpoint error, success rate.")
    return lines


def write_tables(results: Sequence[dict[str, Any]], out_dir: Path) -> dict[str, Path]:
    """``benchmark.md``, ``benchmark.csv`` and ``benchmark.json`` from the job results."""
    out_dir = Path(out_dir)
    by_task: dict[str, list[dict[str, Any]]] = {}
    for result in results:
        by_task.setdefault(result["env"], []).append(result)
    lines = [
        "# minjerk-bench results",
        "",
        "Mean ± 95% interval (normal approximation) over the seeded episodes of each task; every",
        "agent of a task sees the same episodes. jerk / J* is the jerk cost over 720 A²/D⁵ of the",
        "episode's straight reach (the snap or acceleration analogue for other orders).",
        "",
    ]
    rows = []
    for task, task_results in by_task.items():
        task_results.sort(
            key=lambda r: AGENT_ORDER.index(r["agent"]) if r["agent"] in AGENT_ORDER else 99
        )
        count = len(task_results[0]["episodes"])
        lines += [f"## {task}", "", f"{count} episodes (seed {task_results[0]['seed']}).", ""]
        lines.append("| agent | " + " | ".join(h for _, h, _, _ in TABLE_COLUMNS) + " |")
        lines.append("|---" * (len(TABLE_COLUMNS) + 1) + "|")
        for result in task_results:
            summary = result["summary"]
            cells = [
                _cell(summary.get(_cost_key(summary, m)), s, f) for m, _, s, f in TABLE_COLUMNS
            ]
            lines.append(f"| {result['agent']} | " + " | ".join(cells) + " |")
            for metric, stats in summary.items():
                rows.append(
                    [
                        task,
                        result["agent"],
                        metric,
                        stats["mean"],
                        stats["ci95"],
                        stats["median"],
                        stats["n"],
                    ]
                )
        lines.append("")
    compact = summary_table(results)
    lines[6:6] = ["## Summary", "", *compact, ""]
    paths = {
        "md": atomic_write_text(out_dir / "benchmark.md", "\n".join(lines)),
        "summary": atomic_write_text(out_dir / "summary.md", "\n".join(compact) + "\n"),
    }
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["env", "agent", "metric", "mean", "ci95", "median", "n"])
    writer.writerows(rows)
    paths["csv"] = atomic_write_text(out_dir / "benchmark.csv", buffer.getvalue())
    summaries = [{k: r[k] for k in ("env", "agent", "seed", "summary")} for r in results]
    paths["json"] = atomic_write_json(out_dir / "benchmark.json", {"results": summaries})
    return paths


# ---- figures ---------------------------------------------------------------------------------


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    atomic_write(
        path, lambda file: fig.savefig(file, format="png", dpi=110, bbox_inches="tight"), mode="wb"
    )
    _pyplot().close(fig)
    return path


def figure_seed(path: Path) -> Path:
    """(a) The seed's figure: the minimum-jerk reach of 10 cm in 0.5 s and its derivatives."""
    from envs.analytic import min_jerk

    plt = _pyplot()
    t = np.linspace(0, 0.5, 501)
    pos, vel, acc, jerk = min_jerk(0.0, 0.10, 0.5, t)
    fig, axes = plt.subplots(4, 1, figsize=(5, 7), sharex=True)
    for ax, values, label in zip(
        axes,
        (pos * 100, vel, acc, jerk),
        ("position (cm)", "velocity (m/s)", "acceleration (m/s²)", "jerk (m/s³)"),
    ):
        ax.plot(t, values, "k")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_title("minimum-jerk reach: 10 cm in 0.5 s\nx(t) = 800 t³ − 2400 t⁴ + 1920 t⁵ (cm)")
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)


def figure_orders(
    path: Path, ppo_profiles: dict[int, tuple[np.ndarray, np.ndarray]] | None = None
) -> Path:
    """(b) Speed profiles of the minimum acceleration, jerk, snap and crackle reaches."""
    from envs.analytic import derivative_name, min_derivative, peak_to_mean_speed_ratio

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    t = np.linspace(0, 1, 401)
    for order, colour in zip((2, 3, 4, 5), ("tab:blue", "k", "tab:red", "tab:purple")):
        speed = min_derivative(order, 0.0, 1.0, 1.0, t)[1]
        ratio = peak_to_mean_speed_ratio(order)
        ax.plot(t, speed, color=colour, label=f"min {derivative_name(order)}: r = {ratio:.4g}")
    for order, (times, speed) in (ppo_profiles or {}).items():
        ratio = float(np.nanmax(speed))
        ax.plot(
            times,
            speed,
            "--",
            color="tab:green",
            alpha=0.5 + 0.1 * order,
            label=f"PPO, cost order {order}: r = {ratio:.3g}",
        )
    ax.axhline(1.75, color="tab:gray", ls=":", label="human reaching, r ≈ 1.75")
    ax.set_xlabel("time / movement duration")
    ax.set_ylabel("speed / mean speed")
    ax.set_title("why not minimum snap? peak/mean speed ratio r by cost order")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _speed(vel: np.ndarray) -> np.ndarray:
    return np.linalg.norm(vel, axis=-1)


def figure_agents(
    task: str, trajectories: dict[str, dict[str, np.ndarray]], path: Path, episode: int = 0
) -> Path | None:
    """(c) Speed profiles and (2-D) paths of ppo, min_jerk and feedback on one episode."""
    shown = {a: tr for a, tr in trajectories.items() if a in ("ppo", "min_jerk", "feedback") and tr}
    if not shown:
        return None
    plt = _pyplot()
    dim = next(iter(shown.values()))["pos"].shape[-1]
    fig, axes = plt.subplots(
        1, 2 if dim >= 2 else 1, figsize=(10 if dim >= 2 else 5, 4), squeeze=False
    )
    for agent, tr in shown.items():
        colour = AGENT_COLOURS.get(agent)
        axes[0, 0].plot(tr["t"][episode], _speed(tr["vel"][episode]), color=colour, label=agent)
        if dim >= 2:
            axes[0, 1].plot(
                tr["pos"][episode, :, 0] * 100,
                tr["pos"][episode, :, 1] * 100,
                color=colour,
                label=agent,
            )
    axes[0, 0].set_xlabel("time (s)")
    axes[0, 0].set_ylabel("speed (m/s)")
    axes[0, 0].legend()
    axes[0, 0].set_title(f"{task}: speed, episode {episode}")
    if dim >= 2:
        tr = next(iter(shown.values()))
        target = tr["target"][episode]
        finite = target[np.isfinite(target[:, 0])]
        axes[0, 1].plot(finite[-1, 0] * 100, finite[-1, 1] * 100, "r*", ms=12, label="target")
        axes[0, 1].set_xlabel("x (cm)")
        axes[0, 1].set_ylabel("y (cm)")
        axes[0, 1].set_aspect("equal", adjustable="datalim")
        axes[0, 1].set_title("path")
        axes[0, 1].legend()
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    return _save(fig, path)


def figure_responses(
    tasks: dict[str, dict[str, dict[str, np.ndarray]]], path: Path, episode: int = 0
) -> Path | None:
    """(d) Target-jump and perturbation responses: path and speed of each agent."""
    tasks = {t: a for t, a in tasks.items() if a}
    if not tasks:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(2, len(tasks), figsize=(5 * len(tasks), 8), squeeze=False)
    for column, (task, by_agent) in enumerate(tasks.items()):
        for agent, tr in by_agent.items():
            colour = AGENT_COLOURS.get(agent)
            pos = tr["pos"][episode]
            axes[0, column].plot(pos[:, 0] * 100, pos[:, 1] * 100, color=colour, label=agent)
            axes[1, column].plot(
                tr["t"][episode], _speed(tr["vel"][episode]), color=colour, label=agent
            )
        target = next(iter(by_agent.values()))["target"][episode]
        finite = target[np.isfinite(target[:, 0])]
        axes[0, column].plot(
            finite[0, 0] * 100,
            finite[0, 1] * 100,
            "o",
            color="tab:red",
            mfc="none",
            label="first target",
        )
        axes[0, column].plot(
            finite[-1, 0] * 100, finite[-1, 1] * 100, "r*", ms=12, label="final target"
        )
        axes[0, column].set_title(task)
        axes[0, column].set_xlabel("x (cm)")
        axes[0, column].set_ylabel("y (cm)")
        axes[0, column].set_aspect("equal", adjustable="datalim")
        axes[0, column].legend(fontsize=8)
        axes[1, column].set_xlabel("time (s)")
        axes[1, column].set_ylabel("speed (m/s)")
        for ax in axes[:, column]:
            ax.grid(alpha=0.3)
    return _save(fig, path)


def figure_arm(by_agent: dict[str, dict[str, np.ndarray]], path: Path) -> Path | None:
    """(e) The arm's hand paths to the centre-out targets, per agent, arm drawn at start."""
    by_agent = {a: tr for a, tr in by_agent.items() if tr}
    if not by_agent:
        return None
    from envs import arm_model

    plt = _pyplot()
    q = np.deg2rad(np.array(arm_model.START_ANGLES_DEG, dtype=float))
    elbow = arm_model.UPPER_ARM_LENGTH * np.array([np.cos(q[0]), np.sin(q[0])])
    hand = arm_model.forward_kinematics(q)
    fig, axes = plt.subplots(1, len(by_agent), figsize=(4 * len(by_agent), 4.5), squeeze=False)
    for ax, (agent, tr) in zip(axes[0], by_agent.items()):
        ax.plot([0, elbow[0], hand[0]], [0, elbow[1], hand[1]], "-o", color="0.6", lw=4, ms=5)
        for e in range(tr["pos"].shape[0]):
            pos = tr["pos"][e]
            ax.plot(pos[:, 0], pos[:, 1], color=AGENT_COLOURS.get(agent, "k"), lw=1)
            target = tr["target"][e]
            finite = target[np.isfinite(target[:, 0])]
            ax.plot(finite[-1, 0], finite[-1, 1], "r+", ms=8)
        ax.set_title(agent)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    fig.suptitle("arm: hand paths to the centre-out targets (arm at start)")
    return _save(fig, path)


def figure_summary(results: Sequence[dict[str, Any]], path: Path) -> Path:
    """(f) jerk_ratio and endpoint_error (mean, 95% interval) per agent per task."""
    plt = _pyplot()
    tasks = list(dict.fromkeys(r["env"].split("/")[-1] for r in results))
    agents_present = [a for a in AGENT_ORDER if any(r["agent"] == a for r in results)]
    fig, axes = plt.subplots(2, 1, figsize=(max(8, 1.4 * len(tasks)), 8), sharex=True)
    width = 0.8 / max(1, len(agents_present))
    for i, agent in enumerate(agents_present):
        for ax, metric, scale in ((axes[0], "jerk_ratio", 1.0), (axes[1], "endpoint_error", 1e3)):
            xs, ys, es = [], [], []
            for j, task in enumerate(tasks):
                for r in results:
                    if r["agent"] == agent and r["env"].split("/")[-1] == task:
                        stats = r["summary"].get(_cost_key(r["summary"], metric), {})
                        mean = _number(stats.get("mean"))
                        if math.isfinite(mean) and mean > 0:
                            xs.append(j + (i - len(agents_present) / 2 + 0.5) * width)
                            ys.append(mean * scale)
                            half = _number(stats.get("ci95"))
                            es.append(half * scale if math.isfinite(half) else 0.0)
            ax.bar(xs, ys, width, yerr=es, color=AGENT_COLOURS.get(agent), label=agent)
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].set_ylabel("jerk cost / J*")
    axes[0].set_yscale("log")
    axes[0].legend(ncol=len(agents_present), fontsize=8)
    axes[1].set_ylabel("endpoint error (mm)")
    axes[1].set_yscale("log")
    axes[1].set_xticks(range(len(tasks)))
    axes[1].set_xticklabels(tasks, rotation=30, ha="right")
    for ax in axes:
        ax.grid(alpha=0.3, axis="y")
    return _save(fig, path)


def figure_learning_curves(model_root: Path, path: Path) -> Path | None:
    """(g) PPO learning curves (jerk_ratio and endpoint error against steps) of shipped runs."""
    curves = {}
    for folder in sorted(Path(model_root).glob("*")):
        csv_path = next(
            (folder / n for n in ("curve.csv", "training_curve.csv") if (folder / n).exists()), None
        )
        if csv_path is not None:
            with csv_path.open() as file:
                rows = list(csv.DictReader(file))
            if rows:
                curves[folder.name] = rows
    if not curves:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for name, rows in curves.items():
        steps = np.array([float(r["steps"]) for r in rows])
        for ax, key, scale in ((axes[0], "jerk_ratio", 1.0), (axes[1], "endpoint_error", 1e3)):
            column = next(
                (k for k in rows[0] if k.endswith(key.split("_", 1)[1]) and key.split("_")[0] in k),
                key,
            )
            if column in rows[0]:
                values = np.array(
                    [float(r[column]) if r[column] not in ("", "nan") else math.nan for r in rows]
                )
                ax.plot(steps, values * scale, label=name)
    axes[0].set_ylabel("jerk cost / J*")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("endpoint error (mm)")
    axes[1].set_yscale("log")
    for ax in axes:
        ax.set_xlabel("training steps")
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    fig.suptitle("PPO learning curves (periodic deterministic evaluation)")
    return _save(fig, path)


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


def comparable_schedules(schedules: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The schedules that share the first one's optimum (same order and weights): one figure."""
    if not schedules:
        return {}
    reference = next(iter(schedules.values()))["optimal"]
    return {
        name: item
        for name, item in schedules.items()
        if np.shape(item["optimal"]) == np.shape(reference)
        and np.array_equal(item["optimal"], reference)
    }


def figure_gains(schedules: dict[str, dict[str, Any]], path: Path) -> Path | None:
    """(h) The learned feedback gains of the gain-actor PPO policies against the LQ optimum."""
    if not schedules:
        return None
    from envs.analytic import DERIVATIVE_NAMES

    plt = _pyplot()
    # one LQ curve per panel: only the policies whose optimum it is (same order, same weights)
    same = comparable_schedules(schedules)
    reference = next(iter(same.values()))
    order = reference["optimal"].shape[1]
    fig, axes = plt.subplots(1, order, figsize=(4.4 * order, 3.8), sharex=True)
    for j, ax in enumerate(np.atleast_1d(axes)):
        ax.plot(reference["t"], reference["optimal"][:, j], "k", lw=2, label="LQ optimum")
        for name, item in same.items():
            ax.plot(item["t"], item["learned"][:, j], label=f"PPO {name}")
        ax.set_title(f"{DERIVATIVE_NAMES[j]} gain K_{j} (units of A and D)")
        ax.set_xlabel("t / D")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.suptitle(
        "feedback gains of the gain-actor PPO policies (u = -K e per axis) against the optimum"
    )
    return _save(fig, path)


# ---- the whole report -------------------------------------------------------------------------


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


def cost_order_profiles(model_root: Path) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Normalised speed profiles of the cost-order PPO policies on the seed's 1-D reach."""
    import agents
    from agents.evaluation import evaluate

    folders = {3: model_root / "PointReach1D-v0"}
    for order in (2, 4):
        folders[order] = model_root / f"PointReach1D-v0-order{order}"
    profiles = {}
    for order, folder in sorted(folders.items()):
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


def build_report(results: Sequence[dict[str, Any]], jobs, out_dir: Path) -> list[Path]:
    """Tables and figures (a)-(g) of the benchmark from its job results."""
    out_dir = Path(out_dir)
    figures = out_dir / "figures"
    from agents.training import MODELS_DIR

    model_root = MODELS_DIR
    paths = list(write_tables(results, out_dir).values())
    paths.append(figure_seed(figures / "seed_min_jerk.png"))
    try:
        profiles = cost_order_profiles(model_root)
    except (FileNotFoundError, ValueError):  # a model that does not load is reported elsewhere
        profiles = {}
    paths.append(figure_orders(figures / "speed_profiles_by_order.png", profiles))
    trajectories = _load_trajectories(jobs, out_dir)
    for task, by_agent in trajectories.items():
        name = task.split("/")[-1]
        made = figure_agents(name, by_agent, figures / f"agents_{name}.png")
        if made:
            paths.append(made)
    variants = {
        t.split("/")[-1]: a for t, a in trajectories.items() if "Jump" in t or "Perturbed" in t
    }
    made = figure_responses(variants, figures / "responses.png")
    if made:
        paths.append(made)
    arm = trajectories.get("MinJerk/ArmReach-v0", {})
    made = figure_arm(
        {a: {k: v[:8] for k, v in tr.items()} for a, tr in arm.items()},
        figures / "arm_centre_out.png",
    )
    if made:
        paths.append(made)
    paths.append(figure_summary(results, figures / "summary.png"))
    made = figure_learning_curves(model_root, figures / "learning_curves.png")
    if made:
        paths.append(made)
    try:
        schedules = gain_schedules(model_root)
    except (FileNotFoundError, ValueError):  # a model that does not load is reported elsewhere
        schedules = {}
    made = figure_gains(schedules, figures / "learned_gains.png")
    if made:
        paths.append(made)
    return paths
