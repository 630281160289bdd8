"""The benchmark's bars: a run's held-out evaluation (``evaluation.json``) and its tables.

The bars themselves (metric, limit, direction) are those of the task specs of
``envs.tasks.TASKS`` and of their presets; :func:`preset_bars` finds them by name.

:func:`summarise` gives the medians (and means) that the bars and ``curve.csv`` use: medians
of per-episode values, the relative ones (endpoint error / amplitude, terminal speed / peak
speed) taken per episode. It is not :func:`agents.evaluation.summarise` (means and 95%
intervals of each raw metric, non-finite values left out), so the two are kept apart.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.paths import CONFIG_FILE, EVALUATION_FILE, TRAINING_FILE, env_name
from agents.ppo import PPOAgent
from agents.rollouts import baseline_records, run_episodes
from agents.training.files import write_json
from envs.tasks import Bar, known_tasks, task_spec

#: Seed of the periodic evaluation during training (its episodes are fixed across evaluations).
TRAINING_EVAL_SEED = 10_000
#: Seed of the held-out benchmark episodes of :func:`evaluate_bars` (never seen in training,
#: whose copies draw from seeds ``seed .. seed + n_envs - 1`` and their successors).
BENCHMARK_SEED = 1_000_000

#: Peak/mean speed ratio of the rest-to-rest optimum of order n and the human value
#: (Flash & Hogan 1985), docs/science.md#the-order-n-family.
ANALYTIC_PEAK_SPEED_RATIO = {2: 1.5, 3: 1.875, 4: 2.1875}
HUMAN_PEAK_SPEED_RATIO = 1.75


#: The ratios of the competing costs (``envs.costs``) that ``info["metrics"]`` holds.
HYPOTHESIS_RATIOS = ("torque_change_ratio", "variance_ratio")


def cost_ratio_name(records: Sequence[Mapping[str, float]]) -> str:
    """The episode's cost ratio metric: ``jerk_ratio`` (order 3), ``snap_ratio``, ..."""
    for name in ("jerk_ratio", "acceleration_ratio", "snap_ratio", "crackle_ratio", "pop_ratio"):
        if name in records[0]:
            return name
    raise KeyError(f"no *_ratio cost metric in {sorted(records[0])}")


def summarise(records: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Medians (and means) of the metrics the bars and curves use."""
    ratio = cost_ratio_name(records)
    column = lambda key: np.array([r[key] for r in records], dtype=np.float64)  # noqa: E731
    amplitude = column("amplitude")
    error = column("endpoint_error")
    terminal = column("terminal_speed")
    peak = column("peak_speed")
    out = {
        "episodes": len(records),
        "cost_ratio_name": ratio,
        ratio: float(np.median(column(ratio))),
        f"{ratio}_mean": float(np.mean(column(ratio))),
        "endpoint_error": float(np.median(error)),
        "endpoint_error_mean": float(np.mean(error)),
        "endpoint_error_rel": float(np.median(error / amplitude)),
        "terminal_speed": float(np.median(terminal)),
        "terminal_speed_rel": float(np.median(terminal / np.maximum(peak, 1e-12))),
        "success": float(np.mean(column("success"))),
        "return": float(np.mean(column("return"))),
        "peak_speed_ratio": float(np.median(column("peak_speed_ratio"))),
        "peak_speed_ratio_mean": float(np.mean(column("peak_speed_ratio"))),
    }
    for name in HYPOTHESIS_RATIOS:  # the competing costs' ratios, where the family has them
        if name in records[0]:
            out[name] = float(np.median(column(name)))
    if ratio != "jerk_ratio":
        out["jerk_ratio"] = out[ratio]  # the curve's generic cost column
    return out


def _bar(value: float, limit: float, above: bool = False) -> dict[str, Any]:
    ok = value >= limit if above else value <= limit
    return {
        "value": value,
        "limit": limit,
        "pass": bool(ok),
        "at_least" if above else "at_most": limit,
    }


def preset_bars(name: str) -> tuple[Bar, ...]:
    """The bars of a task or preset by its name (a ``models/`` folder name): those of the
    task spec (``envs.tasks.TaskSpec.bars``) or of the spec's preset of that name
    (:class:`envs.tasks.Preset`); none for any other name (a preset not listed, a user's
    task without bars)."""
    for spec in known_tasks():
        bars = spec.bars_by_name().get(name)
        if bars is not None:
            return bars
    return ()


def bars_for(name: str, summary: Mapping[str, float]) -> dict[str, dict[str, Any]]:
    """Each bar of task or preset ``name`` (:func:`preset_bars`) with its value in ``summary``
    (:func:`summarise`), its limit and ``pass``; ``{}`` for a name without bars."""
    return {
        bar.name: _bar(summary[bar.metric], bar.limit, above=bar.at_least)
        for bar in preset_bars(name)
    }


def evaluate_bars(
    model_dir: str | os.PathLike,
    episodes: int = 100,
    seed: int = BENCHMARK_SEED,
    write: bool = True,
    compare_feedback: bool | None = None,
) -> dict[str, Any]:
    """The benchmark numbers of a run folder on ``episodes`` held-out seeded episodes.

    Deterministic policy; episodes j = 0..episodes-1 use seed ``seed + j``. For the variants
    (a task whose spec, with the run's env kwargs, has variants) the ``feedback`` agent
    runs on the same episodes and the jerk cost is reported as the median per-episode ratio
    PPO / feedback. ``bars`` holds the bars of the run's task (:func:`bars_for`: the preset's
    name, else the env id), each with its value, limit and ``pass``; ``all_bars_pass`` is
    whether every one passes, and null when the task has no bar (``bars`` is then ``{}``:
    nothing was tested). Writes ``evaluation.json`` in ``model_dir`` when ``write``.
    """
    model_dir = Path(model_dir)
    agent = PPOAgent.load(model_dir)
    env_id, env_kwargs = agent.env_id, agent.env_kwargs
    records = run_episodes(agent, env_id, episodes, seed, env_kwargs)
    summary = summarise(records)
    config_path = model_dir / CONFIG_FILE
    preset = yaml.safe_load(config_path.read_text()).get("preset") if config_path.exists() else None
    result: dict[str, Any] = {
        "env": env_id,
        "env_kwargs": dict(env_kwargs),
        "agent": "ppo",
        "model": str(model_dir),
        "seed": seed,
        "episodes_count": episodes,
        "summary": summary,
    }
    if compare_feedback is None:
        compare_feedback = bool(task_spec(env_id, **env_kwargs).variants)
    if compare_feedback:
        reference = baseline_records("feedback", env_id, episodes, seed, env_kwargs)
        result["feedback"] = _feedback_comparison(records, reference)
    result["bars"] = bars_for(env_name(preset or env_id), summary)
    # no bar, no verdict: a task without bars (a stage, a user's task) claims no pass
    bars = result["bars"].values()
    result["all_bars_pass"] = all(b["pass"] for b in bars) if result["bars"] else None
    training = model_dir / TRAINING_FILE
    if training.exists():
        result["training"] = json.loads(training.read_text())
    if write:
        write_json(model_dir / EVALUATION_FILE, result)
    return result


def _feedback_comparison(
    records: Sequence[Mapping[str, float]], reference: Sequence[Mapping[str, float]]
) -> dict[str, Any]:
    """The ``feedback`` agent's summary on the same episodes and the cost ratios to it."""
    cost = cost_ratio_name(records).replace("_ratio", "_cost")
    per_episode = np.array([r[cost] / f[cost] for r, f in zip(records, reference)])
    return {
        "summary": summarise(reference),
        "jerk_cost_ratio_to_feedback_median": float(np.median(per_episode)),
        "jerk_cost_ratio_to_feedback_of_means": float(
            np.mean([r[cost] for r in records]) / np.mean([f[cost] for f in reference])
        ),
    }


#: Two-sided 97.5% quantiles of Student's t by degrees of freedom (1.96 beyond).
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571}


def interval95(values: Sequence[float]) -> tuple[float, float]:
    """Mean and half-width of the 95% interval over seeds (Student's t, n - 1 degrees of
    freedom; nan for one value)."""
    from statistics import mean, stdev

    m = mean(values)
    if len(values) < 2:
        return m, float("nan")
    return m, T975.get(len(values) - 1, 1.96) * stdev(values) / math.sqrt(len(values))


def summarise_seeds(model_dirs: Sequence[str | os.PathLike], episodes: int = 100) -> dict:
    """Mean and 95% interval (t, n-1 dof) of the bar metrics over several training seeds."""
    rows = [_seed_row(model_dir, episodes) for model_dir in model_dirs]
    out: dict[str, Any] = {"runs": [str(d) for d in model_dirs], "metrics": {}}
    for key, value in rows[0].items():
        if not isinstance(value, (int, float)) or value is None:
            continue
        values = [float(r[key]) for r in rows if isinstance(r.get(key), (int, float))]
        m, half = interval95(values)
        out["metrics"][key] = {"mean": m, "ci95": half, "values": values}
    return out


def _seed_row(model_dir: str | os.PathLike, episodes: int) -> dict[str, Any]:
    """One run's bar metrics, steps and wall time (its evaluation.json, else evaluated now)."""
    path = Path(model_dir) / EVALUATION_FILE
    result = json.loads(path.read_text()) if path.exists() else evaluate_bars(model_dir, episodes)
    row = dict(result["summary"])
    if "feedback" in result:
        row["jerk_cost_ratio_to_feedback_median"] = result["feedback"][
            "jerk_cost_ratio_to_feedback_median"
        ]
    row["steps"] = result.get("training", {}).get("steps")
    row["wall_time_s"] = result.get("training", {}).get("wall_time_s")
    return row


def bars_table(model_dirs: Sequence[str | os.PathLike]) -> str:
    """A markdown table of every bar of each folder's ``evaluation.json`` (value, pass)."""
    lines = [
        "| task | bar | value | limit | pass | steps | wall (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for model_dir in model_dirs:
        result = json.loads((Path(model_dir) / EVALUATION_FILE).read_text())
        training_info = result.get("training", {})
        for key, bar in result["bars"].items():
            lines.append(
                f"| {Path(model_dir).name} | {key} | {bar['value']:.4g} | {bar['limit']} | "
                f"{'yes' if bar['pass'] else 'NO'} | {training_info.get('steps', '')} | "
                f"{training_info.get('wall_time_s', '')} |"
            )
        if "feedback" in result:
            ratio = result["feedback"]["jerk_cost_ratio_to_feedback_median"]
            lines.append(
                f"| {Path(model_dir).name} | jerk cost / feedback (median) | {ratio:.4g} "
                "| - | - | | |"
            )
    return "\n".join(lines)


def cost_order_table(model_dirs: Mapping[int, str | os.PathLike]) -> str:
    """Peak/mean speed ratio of PPO per cost order beside the analytic optimum and humans."""
    lines = [
        "| cost order n | PPO peak/mean speed (median) | analytic optimum | "
        "human (Flash & Hogan 1985) | "
        "cost ratio to optimum (median) | endpoint error / A (median) |",
        "|---|---|---|---|---|---|",
    ]
    for order, model_dir in sorted(model_dirs.items()):
        summary = json.loads((Path(model_dir) / EVALUATION_FILE).read_text())["summary"]
        ratio = summary["cost_ratio_name"]
        lines.append(
            f"| {order} | {summary['peak_speed_ratio']:.4f} | {ANALYTIC_PEAK_SPEED_RATIO[order]} | "
            f"{HUMAN_PEAK_SPEED_RATIO} | {summary[ratio]:.3f} ({ratio}) | "
            f"{summary['endpoint_error_rel']:.4f} |"
        )
    return "\n".join(lines)
