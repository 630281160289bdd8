"""The benchmark report: tables (markdown, CSV, JSON) and the figures a motor-control paper shows.

Figures (PNG under ``<out>/figures/``), each with axes in units:
(a) ``seed_min_jerk.png``: position, velocity, acceleration and jerk of 10 cm in 0.5 s;
(b) ``speed_profiles_by_order.png``: minimum acceleration/jerk/snap/crackle speed profiles with
    their peak/mean ratios, and PPO's from the cost-order experiment where those policies exist
    (the policies of the task whose spec names the figure);
(c) ``agents_<task>.png``: speed profiles (and paths in 2-D) of ppo, min_jerk and feedback on
    the same episode;
(d) ``responses.png``: target-jump and perturbation responses (path and speed) of each agent,
    one column per task whose spec has variants;
(e) ``arm_centre_out.png``: the arm's hand paths to the 8 centre-out targets per agent, on the
    task whose spec names the figure (``envs.tasks.TaskSpec.figures``);
(f) ``summary.png``: jerk_ratio and endpoint_error per agent per task;
(g) ``learning_curves.png``: PPO learning curves of the shipped runs;
(h) ``learned_gains.png``: the feedback gains of the gain-actor PPO policies of the point-mass
    tasks against the LQ optimum's (``AxisSharedPolicy.gain_schedule``);
(i) ``learning_curves_all.png``: episode return against environment steps of every algorithm
    on the nominal tasks: PPO's deterministic evaluations along its stages, the generic
    agents' training episodes (their ``curve.csv``) and a baseline's mean return.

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

The modules, one job each::

    tables     precision (resolutions, significant digits) and the four table files
    readme     the README's results block
    figures    the figure functions (a)-(i) and the PNG settings
    sources    the trajectories and policy evaluations the figures draw
    manifest   the figure record: input digests, drawing only where they changed

This package holds :func:`build_report` and re-exports the names its users import from it;
:func:`build_report` looks the figure functions and ``_source_files`` up here, so a test can
replace them on this package.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.io import write_if_changed
from agents.report.figures import (
    FIGURE_DIGITS,
    SAVE_OPTIONS,
    _pyplot,
    _save,
    _speed,
    comparable_schedules,
    figure_agents,
    figure_arm,
    figure_gains,
    figure_learning_curves,
    figure_learning_curves_all,
    figure_orders,
    figure_responses,
    figure_seed,
    figure_summary,
    summary_bars,
)
from agents.report.manifest import (
    MANIFEST_NAME,
    TRAJECTORY_DECIMALS,
    FigureRecord,
    _digest,
    _file_digest,
    _folder_files,
    _round_relative,
    _source_files,
    _versions,
    drawn_trajectories,
)
from agents.report.readme import README_MARKERS, update_readme
from agents.report.sources import (
    CENTRE_OUT_FIGURE,
    ORDERS_FIGURE,
    _load_trajectories,
    _one_episode_per_target,
    _order_folders,
    all_learning_curves,
    cost_order_profiles,
    gain_folders,
    gain_schedules,
    shown_policies,
)
from agents.report.tables import (
    _LENGTH_METRICS,
    _SCORE_METRICS,
    _SPEED_METRICS,
    _TIME_METRICS,
    LENGTH_RESOLUTION,
    PRECISION_NOTE,
    RELATIVE_RESOLUTION,
    SCORE_RESOLUTION,
    SIGNIFICANT_DIGITS,
    SPEED_RESOLUTION,
    TABLE_COLUMNS,
    TABLE_FILES,
    TIME_RESOLUTION,
    _cell,
    _cost_key,
    _floor,
    _number,
    _table_texts,
    _unsigned_zero,
    format_value,
    resolution,
    resolved,
    resolved_summary,
    round_significant,
    summary_table,
    write_tables,
)
from envs.tasks import task_spec

__all__ = [
    "build_report",
    "CENTRE_OUT_FIGURE",
    "FIGURE_DIGITS",
    "FigureRecord",
    "LENGTH_RESOLUTION",
    "MANIFEST_NAME",
    "ORDERS_FIGURE",
    "PRECISION_NOTE",
    "README_MARKERS",
    "RELATIVE_RESOLUTION",
    "SAVE_OPTIONS",
    "SCORE_RESOLUTION",
    "SIGNIFICANT_DIGITS",
    "SPEED_RESOLUTION",
    "TABLE_COLUMNS",
    "TABLE_FILES",
    "TIME_RESOLUTION",
    "TRAJECTORY_DECIMALS",
    "all_learning_curves",
    "comparable_schedules",
    "cost_order_profiles",
    "drawn_trajectories",
    "figure_agents",
    "figure_arm",
    "figure_gains",
    "figure_learning_curves",
    "figure_learning_curves_all",
    "figure_orders",
    "figure_responses",
    "figure_seed",
    "figure_summary",
    "format_value",
    "gain_folders",
    "gain_schedules",
    "resolution",
    "resolved",
    "resolved_summary",
    "round_significant",
    "shown_policies",
    "summary_bars",
    "summary_table",
    "update_readme",
    "write_tables",
    "_LENGTH_METRICS",
    "_SCORE_METRICS",
    "_SPEED_METRICS",
    "_TIME_METRICS",
    "_cell",
    "_cost_key",
    "_digest",
    "_file_digest",
    "_floor",
    "_folder_files",
    "_load_trajectories",
    "_number",
    "_one_episode_per_target",
    "_order_folders",
    "_pyplot",
    "_round_relative",
    "_save",
    "_source_files",
    "_speed",
    "_table_texts",
    "_unsigned_zero",
    "_versions",
]


def build_report(
    results: Sequence[dict[str, Any]],
    jobs,
    out_dir: Path,
    readme: Path | None = None,
    model_root: Path | None = None,
) -> list[Path]:
    """Tables and figures (a)-(i) of the benchmark from its job results; returns the files
    whose content changed (the rest are left alone, their modification times included).

    ``readme``: the file whose results block (between :data:`README_MARKERS`) receives the
    summary table; by default ``README.md`` in the folder above ``out_dir``. A file without
    the markers is left alone. ``model_root``: the folder of the shipped PPO policies
    (default ``agents.paths.MODELS_DIR``).
    """
    out_dir = Path(out_dir)
    if model_root is None:
        from agents.paths import MODELS_DIR

        model_root = MODELS_DIR
    model_root = Path(model_root)
    readme = out_dir.parent / "README.md" if readme is None else Path(readme)
    written = _write_texts(results, out_dir, readme)

    record = FigureRecord(out_dir / "figures")
    analytic = _source_files("envs")["envs/analytic.py"]
    record.make("seed_min_jerk.png", [analytic], figure_seed)
    # the policies' figures evaluate them: their inputs are the policy files and the code
    policy_code = [_source_files("envs", "agents"), _versions("torch", "stable-baselines3")]
    _make_orders_figure(record, model_root, analytic, policy_code)
    _make_trajectory_figures(record, _load_trajectories(jobs, out_dir))
    record.make("summary.png", [summary_bars(results)], lambda path: figure_summary(results, path))
    _make_policy_figures(record, model_root, policy_code)
    curves = all_learning_curves(model_root, results)
    record.make(
        "learning_curves_all.png", [curves], lambda path: figure_learning_curves_all(curves, path)
    )
    if record.save():
        written.append(record.path)
    return written + record.written


def _write_texts(results: Sequence[dict[str, Any]], out_dir: Path, readme: Path) -> list[Path]:
    """The tables in ``out_dir`` and the README's results block, each written where its
    content changed; the files written."""
    written = []
    for key, text in _table_texts(results).items():
        if write_if_changed(out_dir / TABLE_FILES[key], text):
            written.append(out_dir / TABLE_FILES[key])
    if update_readme(readme, summary_table(results)):
        written.append(readme)
    return written


def _make_orders_figure(
    record: FigureRecord, model_root: Path, analytic: Path, policy_code: list[Any]
) -> None:
    """(b): the analytic speed profiles and those of the cost-order PPO policies."""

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

    order_files = {f.name: _folder_files(f) for _, f in _order_folders(model_root)}
    record.make("speed_profiles_by_order.png", [analytic, order_files, *policy_code], orders)


def _make_trajectory_figures(
    record: FigureRecord, trajectories: dict[str, dict[str, dict[str, Any]]]
) -> None:
    """(c), (d) and (e): the figures drawn from the jobs' trajectories."""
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
    specs = {task: task_spec(task) for task in trajectories}
    variants = {
        specs[t].name: {a: drawn_trajectories(tr, slice(0, 1)) for a, tr in by.items() if tr}
        for t, by in trajectories.items()
        if specs[t].variants
    }
    record.make("responses.png", [variants], lambda path: figure_responses(variants, path))
    centre_out = next((t for t in trajectories if CENTRE_OUT_FIGURE in specs[t].figures), None)
    arm = {
        a: drawn_trajectories(tr, slice(0, 8))
        for a, tr in trajectories.get(centre_out, {}).items()
        if tr
    }
    arm_model = _source_files("envs")["envs/arm_model.py"]
    record.make("arm_centre_out.png", [arm, arm_model], lambda path: figure_arm(arm, path))


def _make_policy_figures(record: FigureRecord, model_root: Path, policy_code: list[Any]) -> None:
    """(g) and (h): the learning curves and the learned gains of the shipped policies."""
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

    gain_files = {f.name: _folder_files(f) for f in gain_folders(model_root)}
    record.make("learned_gains.png", [gain_files, *policy_code], gains)
