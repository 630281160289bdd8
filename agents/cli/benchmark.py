"""The main job: every agent on every task, the results tables and the figures.

    python scripts/benchmark.py [--quick] [--episodes N] [--launcher local|submitit] [--out DIR]
    minjerk-benchmark [...]                                 (the same, installed)

Runs each registered task with each agent that applies (``optimal`` for the point mass,
``feedback``, ``min_jerk``, ``ppo`` where a reference policy is shipped under models/, and
``zero``) on the same seeded episodes, and writes ``<out>/benchmark.md`` (a table per task:
mean and 95% interval of each metric), ``benchmark.csv``, ``benchmark.json`` and the figures
under ``<out>/figures/``. Each job's result is kept under ``<out>/jobs/``; a rerun skips jobs
whose result exists (``--force`` redoes them). ``--launcher submitit`` sends the same jobs to
Slurm (``--slurm KEY=VALUE`` passes executor parameters, e.g. ``slurm_partition=cpu``;
``--slurm cluster=local`` runs them with submitit's local executor).

``--gym-packages my_tasks`` imports modules that register more tasks (found in the current
folder too); then the tasks they add are benchmarked (not the suite, unless ``--envs`` names
suite tasks), into ``./results_user`` unless ``--out`` says otherwise. The paths printed at
the end are absolute.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from agents import cli as _cli
from agents.training import OUTPUT_ROOT

QUICK_EPISODES = 8
DEFAULT_EPISODES = 100


def _slurm_option(text: str) -> tuple[str, object]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    key, value = text.split("=", 1)
    for cast in (int, float):
        try:
            return key, cast(value)
        except ValueError:
            pass
    return key, value


def _parser() -> argparse.ArgumentParser:
    """The command line's options."""
    parser = _cli.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_EPISODES} episodes per job")
    parser.add_argument(
        "--episodes", type=_cli.positive_int, help=f"episodes per job (default {DEFAULT_EPISODES})"
    )
    parser.add_argument("--seed", type=_cli.nonnegative_int, default=0, help="evaluation seed")
    parser.add_argument("--launcher", default="local", help="local (worker processes) or submitit")
    parser.add_argument(
        "--workers", type=_cli.positive_int, default=2, help="local worker processes"
    )
    parser.add_argument(
        "--out",
        type=Path,
        help="output folder (default: the suite's results/; ./results_user for tasks of "
        "--gym-packages)",
    )
    parser.add_argument("--force", action="store_true", help="redo jobs whose result exists")
    parser.add_argument("--envs", nargs="*", help="only these task ids (default: all)")
    parser.add_argument("--agents", nargs="*", help="only these agents (default: all that apply)")
    parser.add_argument(
        "--gym-packages", nargs="*", default=[], help="modules that register more tasks"
    )
    parser.add_argument(
        "--slurm", nargs="*", type=_slurm_option, default=[], help="submitit parameters KEY=VALUE"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _checked_tasks(parser: argparse.ArgumentParser, args: argparse.Namespace) -> list[str]:
    """The task ids to benchmark, with ``args.out`` defaulted; every option checked (the
    ``--gym-packages`` modules are imported)."""
    from agents.benchmark import LAUNCHERS, import_packages
    from agents.registry import agent_names

    _cli.check_choice(parser, "launcher", args.launcher, LAUNCHERS)
    try:
        added = import_packages(args.gym_packages)
    except ImportError as error:
        parser.error(f"cannot import a --gym-packages module: {error}")
    import envs

    extra = [i for i in added if i not in envs.ENV_IDS]
    valid_envs = list(envs.ENV_IDS) + extra
    env_ids = args.envs if args.envs else (extra or valid_envs)
    if args.out is None:
        outside = [i for i in env_ids if i not in envs.ENV_IDS]
        args.out = Path.cwd() / "results_user" if outside else OUTPUT_ROOT / "results"
    for env_id in env_ids:
        _cli.check_choice(parser, "env", env_id, valid_envs)
    for name in args.agents or ():
        _cli.check_choice(parser, "agent", name, agent_names())
    return env_ids


def _run(args: argparse.Namespace, jobs: list, started: float) -> int:
    """Run the jobs into ``args.out`` under its lock and build the report; the exit status.
    ``started``: the ``perf_counter`` time the planning began (the time printed is since)."""
    from agents.benchmark import OutputBusy, load_results, output_lock, run_jobs

    try:
        with output_lock(args.out):
            ran, skipped = run_jobs(
                jobs,
                args.out,
                args.launcher,
                args.force,
                args.workers,
                dict(args.slurm),
                not args.no_progress,
            )
            results = load_results(jobs, args.out)
            from agents.report import build_report

            paths = build_report(results, jobs, args.out)
    except OutputBusy as error:
        print(f"benchmark: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(
            f"\nbenchmark: interrupted; the finished jobs' results are kept under "
            f"{Path(args.out).resolve() / 'jobs'} and a rerun continues from them",
            file=sys.stderr,
        )
        return 130
    elapsed = time.perf_counter() - started
    print(f"{len(ran)} jobs run, {len(skipped)} skipped (results exist), {elapsed:.1f} s")
    for path in paths:
        print(f"wrote {Path(path).resolve()}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    env_ids = _checked_tasks(parser, args)
    episodes = args.episodes or (QUICK_EPISODES if args.quick else DEFAULT_EPISODES)

    from agents.benchmark import plan_jobs
    from agents.io import check_writable

    started = time.perf_counter()
    jobs = plan_jobs(env_ids, episodes, args.seed, args.agents, args.gym_packages)
    if not jobs:
        parser.error(
            f"no agent of --agents {' '.join(args.agents or ())} applies to the tasks "
            f"{', '.join(env_ids)} (agents_for lists which agents apply to a task)"
        )
    try:
        check_writable(args.out)
    except OSError as error:
        parser.error(f"--out: {error}")
    return _run(args, jobs, started)


if __name__ == "__main__":
    sys.exit(main())
