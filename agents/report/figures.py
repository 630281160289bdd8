"""The figures of the benchmark report, each drawn to a PNG with axes in units.

(a) :func:`figure_seed`, (b) :func:`figure_orders`, (c) :func:`figure_agents`,
(d) :func:`figure_responses`, (e) :func:`figure_arm`, (f) :func:`figure_summary`,
(g) :func:`figure_learning_curves`, (h) :func:`figure_gains`,
(i) :func:`figure_learning_curves_all`. PNGs carry no software version
(:data:`SAVE_OPTIONS`), and a file whose bytes equal the new drawing is not written again.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.io import write_if_changed
from agents.registry import agent_colour, agent_names
from agents.report.tables import (
    LENGTH_RESOLUTION,
    _cost_key,
    _floor,
    _number,
    resolved,
    round_significant,
)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: PNG settings: 110 dpi, tight bounds, no software version in the metadata (the bytes depend
#: only on the pixels).
SAVE_OPTIONS = {"format": "png", "dpi": 110, "bbox_inches": "tight", "metadata": {"Software": None}}


def _save(fig, path: Path) -> Path:
    """Render ``fig`` as PNG and write it to ``path`` unless the file holds those bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, **SAVE_OPTIONS)
    _pyplot().close(fig)
    write_if_changed(path, buffer.getvalue())
    return path


def figure_seed(path: Path) -> Path:
    """(a) Hogan's example: the minimum-jerk reach of 10 cm in 0.5 s and its derivatives."""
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
        colour = agent_colour(agent)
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
            colour = agent_colour(agent)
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
            ax.plot(pos[:, 0], pos[:, 1], color=agent_colour(agent, "k"), lw=1)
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


#: Significant digits of the bar heights and intervals that ``summary.png`` draws.
FIGURE_DIGITS = 3


def summary_bars(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """What ``summary.png`` draws: the tasks, the agents, and per metric (``jerk_ratio``,
    ``endpoint_error``) and agent the bars ``[task index, height, half-width, below]``.

    Heights and half-widths are in the figure's units, rounded to :data:`FIGURE_DIGITS`
    significant digits; a nonzero mean below the metric's resolution is drawn at the
    resolution with ``below`` true; an exact zero is not drawn (log axes).
    """
    tasks = list(dict.fromkeys(r["env"].split("/")[-1] for r in results))
    agents_present = [a for a in agent_names() if any(r["agent"] == a for r in results)]
    bars: dict[str, dict[str, list[list[Any]]]] = {}
    for metric, scale in (("jerk_ratio", 1.0), ("endpoint_error", 1e3)):
        for agent in agents_present:
            rows = bars.setdefault(metric, {}).setdefault(agent, [])
            for j, task in enumerate(tasks):
                for r in results:
                    if r["agent"] != agent or r["env"].split("/")[-1] != task:
                        continue
                    key = _cost_key(r["summary"], metric)
                    stats = r["summary"].get(key, {})
                    mean = _number(stats.get("mean"))
                    if not math.isfinite(mean) or mean <= 0:
                        continue
                    floor = _floor(key)
                    if mean < floor:
                        rows.append([j, round_significant(floor * scale, FIGURE_DIGITS), 0.0, True])
                        continue
                    half = resolved(stats.get("ci95"), key, mean)
                    half = half if math.isfinite(half) else 0.0
                    rows.append(
                        [
                            j,
                            round_significant(mean * scale, FIGURE_DIGITS),
                            round_significant(half * scale, FIGURE_DIGITS),
                            False,
                        ]
                    )
    return {"tasks": tasks, "agents": agents_present, "bars": bars}


def figure_summary(results: Sequence[dict[str, Any]], path: Path) -> Path:
    """(f) jerk_ratio and endpoint_error (mean, 95% interval) per agent per task
    (:func:`summary_bars`); hatched bars: below the resolution, drawn at it."""
    plt = _pyplot()
    drawn = summary_bars(results)
    tasks, agents_present = drawn["tasks"], drawn["agents"]
    fig, axes = plt.subplots(2, 1, figsize=(max(8, 1.4 * len(tasks)), 8), sharex=True)
    width = 0.8 / max(1, len(agents_present))
    for i, agent in enumerate(agents_present):
        for ax, metric in ((axes[0], "jerk_ratio"), (axes[1], "endpoint_error")):
            rows = drawn["bars"][metric][agent]
            offset = (i - len(agents_present) / 2 + 0.5) * width
            for below in (False, True):
                chosen = [row for row in rows if row[3] == below]
                ax.bar(
                    [row[0] + offset for row in chosen],
                    [row[1] for row in chosen],
                    width,
                    yerr=None if below else [row[2] for row in chosen],
                    color="none" if below else agent_colour(agent),
                    edgecolor=agent_colour(agent) if below else None,
                    hatch="///" if below else None,
                    label=None if below else agent,
                )
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].set_ylabel("jerk cost / J*")
    axes[0].set_yscale("log")
    axes[0].legend(ncol=len(agents_present), fontsize=8)
    axes[1].set_ylabel("endpoint error (mm)")
    axes[1].set_yscale("log")
    axes[1].set_title(
        f"hatched: a mean below the resolution ({LENGTH_RESOLUTION[1]}), drawn at it", fontsize=8
    )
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


def figure_learning_curves_all(curves: dict[str, dict[str, Any]], path: Path) -> Path | None:
    """(i) Episode return against environment steps of every algorithm, one panel per task:
    the project's PPO (deterministic evaluations along its chain of stages), the generic
    agents (median training-episode return of their stochastic policies) and a baseline's
    mean return (``agents.report.sources.all_learning_curves``)."""
    if not curves:
        return None
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(curves), figsize=(5.4 * len(curves), 4.6), sharey=True)
    for ax, (task, item) in zip(np.atleast_1d(axes), curves.items(), strict=True):
        title = task
        if "ppo" in item:
            ppo = item["ppo"]
            ax.plot(ppo["steps"], ppo["return"], color=agent_colour("ppo"), label="ppo")
            for start in ppo["starts"]:
                ax.axvline(start, color=agent_colour("ppo"), ls=":", lw=0.8)
            title += "\nppo: " + " \u2192 ".join(ppo["stages"])
        for agent, what in (("generic_ppo", "PPO MlpPolicy"), ("sac", "SAC MlpPolicy")):
            if agent in item:
                ax.plot(
                    item[agent]["steps"],
                    item[agent]["return"],
                    color=agent_colour(agent),
                    label=f"{agent} ({what}, training episodes)",
                )
        if "baseline" in item:
            baseline = item["baseline"]
            ax.axhline(
                baseline["return"],
                color="k",
                ls="--",
                lw=0.9,
                label=f"{baseline['agent']} (mean return {baseline['return']:.3g})",
            )
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, 0.96))
    np.atleast_1d(axes)[0].set_ylabel("episode return (symlog, linear within 1e-3)")
    fig.suptitle(
        "episode return of every algorithm: ppo, deterministic evaluations along its stages "
        "(dotted: a stage warm-started from the one before);\ngeneric_ppo and sac, the median "
        "return of their training episodes (stochastic policies) per 1/64 of the run's steps",
        fontsize=10,
        y=1.05,
    )
    return _save(fig, path)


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
