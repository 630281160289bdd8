"""The benchmark's tables (``benchmark.md``, ``summary.md``, ``benchmark.csv``,
``benchmark.json``) at the precision the computation supports.

A statistic below its metric's resolution (:func:`resolution`) is float noise and reads
"< 10 nm" (or the metric's label) in the tables and 0.0 in ``benchmark.csv`` and
``benchmark.json``, which round the rest to :data:`SIGNIFICANT_DIGITS` significant digits.
A table whose new content equals the file's is not written again.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.io import json_text, write_if_changed
from agents.registry import agent_names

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
