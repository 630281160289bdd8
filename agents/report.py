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

Numbers are reported at the precision the computation supports: a statistic below its metric's
resolution (:func:`resolution`) is float noise and reads "< 10 nm" (or the metric's label) in
the tables and 0.0 in ``benchmark.csv`` and ``benchmark.json``, which round the rest to
:data:`SIGNIFICANT_DIGITS` significant digits. Figures are drawn from values rounded below
what a pixel shows, and PNGs carry no software version, so the same inputs give the same bytes.

A rerun rewrites only what changed: a file whose new content equals the old is left alone,
and ``<out>/figures/.inputs.json`` records a digest of each figure's inputs (the drawing code,
the library versions and the data or policy files it shows) and of its PNG; a figure whose
inputs and file match the record is not drawn again. The record is local state (git ignores
``results/figures/.inputs.json``): a checkout without it draws every figure once, and the
same inputs give the same bytes.
"""

from __future__ import annotations

import csv
import hashlib
import importlib.util
import io
import json
import math
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from agents.io import json_text, write_if_changed
from agents.registry import agent_colour, agent_names, is_variant, task_config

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
# ---- precision --------------------------------------------------------------------------------

#: Significant digits of the statistics in ``benchmark.csv`` and ``benchmark.json``. The PPO
#: policies compute in float32: between machines their results differ by up to about 3e-5 of
#: the value in the smallest metrics above resolution (a terminal speed of 0.24 mm/s) and by
#: about 1e-7 in the others, so a fourth digit can still differ in rare cases.
SIGNIFICANT_DIGITS = 4
#: Resolution of lengths (m): the agents observe and act in float32, whose spacing at the
#: tasks' 0.1-0.2 m is 7-15 nm; a shorter length is below what the computation resolves.
LENGTH_RESOLUTION = (1e-8, "10 nm")
#: Resolution of speeds (m/s): the float32 spacing at the tasks' speeds of about 1 m/s.
SPEED_RESOLUTION = (1e-7, "0.1 µm/s")
#: Resolution of times (s): far below a control step.
TIME_RESOLUTION = (1e-9, "1 ns")
#: Resolution of the dimensionless scores of order 1 (ratios, success, LDLJ, SPARC, return).
SCORE_RESOLUTION = (1e-6, "1e-6")
#: An interval half-width below this fraction of its mean is float noise (every episode gave
#: the same value up to round-off) and is reported as 0.
RELATIVE_RESOLUTION = 1e-6

_LENGTH_METRICS = ("amplitude", "endpoint_error", "max_path_deviation")
_SPEED_METRICS = ("terminal_speed", "peak_speed")
_TIME_METRICS = ("duration", "movement_time", "jump_time", "perturbation_time")
_SCORE_METRICS = ("success", "ldlj", "sparc", "return", "clipped_actions", "unstable")


def resolution(metric: str) -> tuple[float, str]:
    """(resolution in SI units, its label) of ``metric``: a nonzero statistic below it is noise.

    Costs (``jerk_cost`` ...) and metrics the suite does not define have none: ``(0.0, "")``.
    """
    if metric in _LENGTH_METRICS:
        return LENGTH_RESOLUTION
    if metric in _SPEED_METRICS:
        return SPEED_RESOLUTION
    if metric in _TIME_METRICS:
        return TIME_RESOLUTION
    if metric in _SCORE_METRICS or metric.endswith("_ratio"):
        return SCORE_RESOLUTION
    return (0.0, "")


def _floor(metric: str, reference: float = math.nan) -> float:
    """The value below which a statistic of ``metric`` is noise; ``reference``: its mean,
    for an interval half-width (:data:`RELATIVE_RESOLUTION` of it)."""
    floor = resolution(metric)[0]
    if math.isfinite(reference):
        floor = max(floor, RELATIVE_RESOLUTION * abs(reference))
    return floor


def round_significant(value: float, digits: int = SIGNIFICANT_DIGITS) -> float:
    """``value`` rounded to ``digits`` significant digits (NaN, infinities and 0 unchanged)."""
    if not math.isfinite(value) or value == 0:
        return value
    return float(f"{value:.{digits - 1}e}") + 0.0


def resolved(value: Any, metric: str, reference: Any = None) -> float:
    """A statistic as the computation resolves it: NaN for ``None``/NaN, 0.0 below the
    metric's resolution (or below :data:`RELATIVE_RESOLUTION` of ``reference``, the mean of an
    interval half-width), else rounded to :data:`SIGNIFICANT_DIGITS` significant digits."""
    value = _number(value)
    if not math.isfinite(value):
        return value
    if abs(value) < _floor(metric, _number(reference)):
        return 0.0
    return round_significant(value)


def resolved_summary(summary: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Each metric's ``mean``, ``ci95`` and ``median`` :func:`resolved`; ``n`` as it is."""
    out = {}
    for metric, stats in summary.items():
        mean = stats.get("mean")
        out[metric] = {
            **stats,
            "mean": resolved(mean, metric),
            "ci95": resolved(stats.get("ci95"), metric, mean),
            "median": resolved(stats.get("median"), metric),
        }
    return out


def _unsigned_zero(text: str) -> str:
    """``-0.000`` (a tiny negative number in a fixed format) as ``0.000``."""
    try:
        zero = float(text.rstrip("%")) == 0
    except ValueError:
        return text
    return text.lstrip("-") if zero else text


def format_value(
    value: Any, metric: str, scale: float = 1.0, fmt: str = "{:.3g}", unit: str = ""
) -> str:
    """A statistic for a table: ``-`` when missing or NaN, ``< 10 nm`` (the metric's resolution)
    when nonzero and below it, else ``fmt`` of ``value * scale`` followed by `` unit``."""
    value = _number(value)
    if not math.isfinite(value):
        return "-"
    if value != 0 and abs(value) < _floor(metric):
        return f"< {resolution(metric)[1]}"
    text = _unsigned_zero(fmt.format(value * scale))
    return f"{text} {unit}" if unit else text


#: The tables' note on the resolutions.
PRECISION_NOTE = (
    f"Below the resolution of the float computation a value reads < {LENGTH_RESOLUTION[1]} "
    f"(lengths), < {SPEED_RESOLUTION[1]}",
    f"(speeds) or < {SCORE_RESOLUTION[1]} (scores); an interval below "
    f"{RELATIVE_RESOLUTION:.0e} of its mean is left out.".replace("e-0", "e-"),
)


def _number(value: Any) -> float:
    """A float; ``None`` (JSON's null for NaN) and missing values as NaN."""
    return math.nan if value is None else float(value)


def _cell(stats: dict[str, float] | None, metric: str, scale: float, fmt: str) -> str:
    if not stats or not math.isfinite(_number(stats.get("mean"))):
        return "-"
    text = format_value(stats["mean"], metric, scale, fmt)
    half = _number(stats.get("ci95"))
    if math.isfinite(half) and half > 0 and half >= _floor(metric, _number(stats["mean"])):
        text += " ± " + format_value(half, metric, scale, fmt)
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
    present = [a for a in agent_names() if any(r["agent"] == a for r in results)]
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
            key = _cost_key(summary, "jerk_ratio")
            ratio = format_value(summary.get(key, {}).get("mean"), key, fmt="{:.3f}")
            error = format_value(
                summary.get("endpoint_error", {}).get("mean"), "endpoint_error", 1e3, "{:.2g}", "mm"
            )
            success = format_value(summary.get("success", {}).get("mean"), "success", fmt="{:.0%}")
            cells.append(f"{ratio} / {error} / {success}")
        lines.append(f"| {task.split('/')[-1]} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Cells: mean jerk cost / J* (the order's analogue where the task scores another")
    lines.append("derivative), mean endpoint error, success rate.")
    lines.extend(PRECISION_NOTE)
    return lines


def _table_texts(results: Sequence[dict[str, Any]]) -> dict[str, str]:
    """The contents of ``benchmark.md``, ``summary.md``, ``benchmark.csv`` and
    ``benchmark.json`` (keys ``md``, ``summary``, ``csv``, ``json``)."""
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
        order = agent_names()
        task_results.sort(key=lambda r: order.index(r["agent"]) if r["agent"] in order else 99)
        count = len(task_results[0]["episodes"])
        lines += [f"## {task}", "", f"{count} episodes (seed {task_results[0]['seed']}).", ""]
        lines.append("| agent | " + " | ".join(h for _, h, _, _ in TABLE_COLUMNS) + " |")
        lines.append("|---" * (len(TABLE_COLUMNS) + 1) + "|")
        for result in task_results:
            summary = result["summary"]
            cells = []
            for metric, _, scale, fmt in TABLE_COLUMNS:
                key = _cost_key(summary, metric)
                cells.append(_cell(summary.get(key), key, scale, fmt))
            lines.append(f"| {result['agent']} | " + " | ".join(cells) + " |")
            for metric, stats in resolved_summary(summary).items():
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
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["env", "agent", "metric", "mean", "ci95", "median", "n"])
    writer.writerows(rows)
    metrics = sorted({m for r in results for m in r["summary"]})
    precision = {
        "significant_digits": SIGNIFICANT_DIGITS,
        "relative_resolution": RELATIVE_RESOLUTION,
        "resolution": {m: resolution(m)[0] for m in metrics if resolution(m)[0] > 0},
    }
    summaries = [
        {
            **{k: r[k] for k in ("env", "agent", "seed")},
            "summary": resolved_summary(r["summary"]),
        }
        for r in results
    ]
    return {
        "md": "\n".join(lines),
        "summary": "\n".join(compact) + "\n",
        "csv": buffer.getvalue(),
        "json": json_text({"precision": precision, "results": summaries}),
    }


TABLE_FILES = {
    "md": "benchmark.md",
    "summary": "summary.md",
    "csv": "benchmark.csv",
    "json": "benchmark.json",
}


def write_tables(results: Sequence[dict[str, Any]], out_dir: Path) -> dict[str, Path]:
    """``benchmark.md``, ``summary.md``, ``benchmark.csv`` and ``benchmark.json`` from the job
    results; each is written only where its content changed. Returns the paths, by key."""
    out_dir = Path(out_dir)
    paths = {}
    for key, text in _table_texts(results).items():
        paths[key] = out_dir / TABLE_FILES[key]
        write_if_changed(paths[key], text)
    return paths


#: The markers of the README's results block.
README_MARKERS = ("<!-- results:start -->", "<!-- results:end -->")


def update_readme(readme: Path, lines: Sequence[str]) -> bool:
    """Put ``lines`` between the results markers of ``readme``; whether the file changed.

    A file that is missing or lacks either marker is left alone.
    """
    try:
        text = Path(readme).read_text(encoding="utf-8")
    except OSError:
        return False
    start, end = README_MARKERS
    head, found, rest = text.partition(start + "\n")
    _, found_end, tail = rest.partition(end)
    if not found or not found_end:
        return False
    new = head + start + "\n" + "\n".join(lines) + "\n" + end + tail
    return write_if_changed(readme, new)


# ---- figures ---------------------------------------------------------------------------------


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


#: Decimals (SI units) of the trajectory values the figures draw: 10 µm and 10 µm/s, far below
#: a pixel (about 0.5 mm of a path, 3 mm/s of a speed profile) and far above float noise.
TRAJECTORY_DECIMALS = {"t": 9, "pos": 5, "vel": 5, "target": 5}
#: The figure record in ``<out>/figures/``.
MANIFEST_NAME = ".inputs.json"


def drawn_trajectories(tr: dict[str, np.ndarray], episodes: slice) -> dict[str, np.ndarray]:
    """The arrays of ``tr`` that the figures draw, for ``episodes``, rounded to
    :data:`TRAJECTORY_DECIMALS` (NaN kept, no negative zeros)."""
    return {
        key: np.round(np.asarray(tr[key][episodes], dtype=float), decimals) + 0.0
        for key, decimals in TRAJECTORY_DECIMALS.items()
        if key in tr
    }


def _round_relative(values: Any, digits: int) -> np.ndarray:
    """``values`` rounded to ``digits`` decimals of their largest magnitude (the policies'
    figures: float32 noise of the evaluation stays below the rounding)."""
    values = np.asarray(values, dtype=float)
    finite = np.abs(values[np.isfinite(values)])
    if not finite.size or finite.max() == 0:
        return values + 0.0
    scale = 10.0 ** math.floor(math.log10(finite.max()))
    return np.round(values / scale, digits) * scale + 0.0


def _digest(*parts: Any) -> str:
    """A digest of ``parts``: bytes, text, numpy arrays, ``Path`` (the file's bytes, or its
    absence) and JSON-like nests of them."""
    digest = hashlib.sha256()

    def add(part: Any) -> None:
        if isinstance(part, bytes):
            digest.update(b"b%d:" % len(part) + part)
        elif isinstance(part, np.ndarray):
            digest.update(f"a{part.dtype.str}{part.shape}:".encode())
            digest.update(np.ascontiguousarray(part).tobytes())
        elif isinstance(part, Path):
            add(part.read_bytes() if part.is_file() else "missing file")
        elif isinstance(part, dict):
            digest.update(b"d%d:" % len(part))
            for key in sorted(part, key=str):
                add(str(key))
                add(part[key])
        elif isinstance(part, list | tuple):
            digest.update(b"l%d:" % len(part))
            for item in part:
                add(item)
        else:
            add(json.dumps(part).encode())

    for part in parts:
        add(part)
    return digest.hexdigest()[:16]


def _source_files(*packages: str) -> dict[str, Path]:
    """The ``.py`` files of ``packages``, by path relative to their package's parent."""
    files = {}
    for name in packages:
        spec = importlib.util.find_spec(name)
        for folder in spec.submodule_search_locations or () if spec else ():
            root = Path(folder)
            for path in sorted(root.rglob("*.py")):
                files[str(path.relative_to(root.parent))] = path
    return files


def _folder_files(folder: Path) -> dict[str, Path]:
    """The files under ``folder`` by relative path (empty when it does not exist)."""
    folder = Path(folder)
    if not folder.is_dir():
        return {}
    return {str(p.relative_to(folder)): p for p in sorted(folder.rglob("*")) if p.is_file()}


def _versions(*distributions: str) -> dict[str, str]:
    out = {}
    for name in distributions:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def _file_digest(path: Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return None


class FigureRecord:
    """The figures of one output folder and the record of their inputs (``.inputs.json``).

    :meth:`make` draws a figure only when the digest of its inputs or the digest of its file
    differs from the record; :attr:`drawn` lists the figures drawn, :attr:`written` the files
    whose bytes changed.
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.path = self.folder / MANIFEST_NAME
        try:
            self.entries: dict[str, dict[str, Any]] = json.loads(self.path.read_text())
        except (OSError, ValueError):
            self.entries = {}
        if not isinstance(self.entries, dict):
            self.entries = {}
        self.drawn: list[str] = []
        self.written: list[Path] = []
        self._common = [Path(__file__), _versions("matplotlib", "numpy")]

    def make(self, name: str, inputs: Sequence[Any], draw: Callable[[Path], Path | None]) -> None:
        """Draw ``name`` with ``draw(path)`` unless its inputs and file match the record.

        ``inputs``: everything the figure shows beyond this module's code (see :func:`_digest`);
        ``draw`` may return None (nothing to draw), which is recorded too.
        """
        path = self.folder / name
        digest = _digest(*self._common, *inputs)
        before = _file_digest(path)
        entry = self.entries.get(name) or {}
        if "png" in entry and entry.get("inputs") == digest and entry["png"] in (None, before):
            return  # drawn from these inputs (or nothing to draw), and the file is that drawing
        self.drawn.append(name)
        made = draw(path)
        after = _file_digest(path) if made is not None else None
        if made is not None and after != before:
            self.written.append(path)
        self.entries[name] = {"inputs": digest, "png": after}

    def save(self) -> bool:
        """Write the record where it changed; whether it did."""
        return write_if_changed(self.path, json_text(self.entries))


def build_report(
    results: Sequence[dict[str, Any]],
    jobs,
    out_dir: Path,
    readme: Path | None = None,
    model_root: Path | None = None,
) -> list[Path]:
    """Tables and figures (a)-(h) of the benchmark from its job results; returns the files
    whose content changed (the rest are left alone, their modification times included).

    ``readme``: the file whose results block (between :data:`README_MARKERS`) receives the
    summary table; by default ``README.md`` in the folder above ``out_dir``. A file without
    the markers is left alone. ``model_root``: the folder of the shipped PPO policies
    (default ``agents.paths.MODELS_DIR``).
    """
    out_dir = Path(out_dir)
    figures = out_dir / "figures"
    if model_root is None:
        from agents.paths import MODELS_DIR

        model_root = MODELS_DIR
    model_root = Path(model_root)
    written = []
    for key, text in _table_texts(results).items():
        if write_if_changed(out_dir / TABLE_FILES[key], text):
            written.append(out_dir / TABLE_FILES[key])
    readme = out_dir.parent / "README.md" if readme is None else Path(readme)
    if update_readme(readme, summary_table(results)):
        written.append(readme)

    record = FigureRecord(figures)
    analytic = _source_files("envs")["envs/analytic.py"]
    record.make("seed_min_jerk.png", [analytic], figure_seed)
    # the policies' figures evaluate them: their inputs are the policy files and the code
    policy_code = [_source_files("envs", "agents"), _versions("torch", "stable-baselines3")]

    def orders(path: Path) -> Path:
        try:
            profiles = cost_order_profiles(model_root)
        except (FileNotFoundError, ValueError):  # a model that does not load is reported elsewhere
            profiles = {}
        drawn = {
            order: (_round_relative(times, 6), _round_relative(speed, 4))
            for order, (times, speed) in profiles.items()
        }
        return figure_orders(path, drawn)

    order_files = {o: _folder_files(f) for o, f in _order_folders(model_root).items()}
    record.make("speed_profiles_by_order.png", [analytic, order_files, *policy_code], orders)

    trajectories = _load_trajectories(jobs, out_dir)
    for task, by_agent in trajectories.items():
        name = task.split("/")[-1]
        shown = {
            a: drawn_trajectories(tr, slice(0, 1))
            for a, tr in by_agent.items()
            if a in ("ppo", "min_jerk", "feedback") and tr
        }
        record.make(
            f"agents_{name}.png",
            [name, shown],
            lambda path, name=name, shown=shown: figure_agents(name, shown, path),
        )
    variants = {
        t.split("/")[-1]: {a: drawn_trajectories(tr, slice(0, 1)) for a, tr in by.items() if tr}
        for t, by in trajectories.items()
        if is_variant(task_config(t))
    }
    record.make("responses.png", [variants], lambda path: figure_responses(variants, path))
    arm = {
        a: drawn_trajectories(tr, slice(0, 8))
        for a, tr in trajectories.get("MinJerk/ArmReach-v0", {}).items()
        if tr
    }
    arm_model = _source_files("envs")["envs/arm_model.py"]
    record.make("arm_centre_out.png", [arm, arm_model], lambda path: figure_arm(arm, path))
    record.make("summary.png", [summary_bars(results)], lambda path: figure_summary(results, path))
    curves = {
        folder.name: [folder / n for n in ("curve.csv", "training_curve.csv")]
        for folder in sorted(model_root.glob("*"))
    }
    record.make(
        "learning_curves.png", [curves], lambda path: figure_learning_curves(model_root, path)
    )

    def gains(path: Path) -> Path | None:
        try:
            schedules = gain_schedules(model_root)
        except (FileNotFoundError, ValueError):  # a model that does not load is reported elsewhere
            schedules = {}
        drawn = {
            name: {**item, **{k: _round_relative(item[k], 4) for k in ("t", "learned", "optimal")}}
            for name, item in schedules.items()
        }
        return figure_gains(drawn, path)

    gain_files = {f.name: _folder_files(f) for f in sorted(model_root.glob("PointReach*"))}
    record.make("learned_gains.png", [gain_files, *policy_code], gains)
    if record.save():
        written.append(record.path)
    return written + record.written
