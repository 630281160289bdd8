"""Train a PPO policy on a minjerk-bench task (hyperparameters from hyperparams/ppo.yml).

    python scripts/train.py --env MinJerk/PointReach1D-v0              # the shipped recipe
    python scripts/train.py --env MinJerk/PointReach1D-v0 --seed 1 --out runs/p1d_s1
    python scripts/train.py --resume runs/p1d_s1                      # continue a stopped run
    python scripts/train.py --resume runs/p1d_s1 --timesteps 2e7      # extend a finished one
    python scripts/train.py --env MinJerk/PointReach1D-v0 --force     # replace runs/<preset>..
    python scripts/train.py --env MinJerk/PointReach1D-v0 --preset PointReach1D-v0-order4
    python scripts/train.py --gym-packages my_tasks --env MinJerk/SlowReach-v0 \
        --hyperparams my_ppo.yml                                        # a task of your own
    minjerk-train [...]                                               # the same, installed

The run folder (default ``runs/<preset>__seed<S>``) gets the model, its VecNormalize
statistics, config.yml, the command line, the git revision, checkpoints, TensorBoard logs
(``tensorboard --logdir DIR/tb``), the evaluation curve (curve.csv) and the benchmark bars
(evaluation.json). Ctrl-C saves a checkpoint that ``--resume`` continues and
``agents.make("ppo", env, model=DIR)`` loads. command.txt records ``python scripts/train.py
...`` in a checkout and ``python -m agents.cli.train ...`` in an installed copy.

The whole command line, the hyperparameter block and the run folder are checked before
anything is written: a bad value exits with status 2 and one line naming the option. A folder
that is not empty is refused: ``--resume DIR`` continues its run (with the run's own
config.yml; ``--timesteps`` sets a new total; a run that has its steps prints that it is
finished and exits 0, writing nothing), ``--force`` replaces a run folder with a new run (the
old one is deleted once the new one saves its first checkpoint, and kept if it stops before).
A new run that fails or is stopped before its first checkpoint leaves no folder. The folder's
absolute path is printed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents import cli as _cli


def _parser(training) -> argparse.ArgumentParser:
    """The command line's options (``training``: the ``agents.training`` package)."""
    parser = _cli.ArgumentParser(
        description="Train PPO on a minjerk-bench task.",
        epilog="env ids: " + ", ".join(training.env_ids()),
    )
    parser.add_argument("--env", help="environment id, e.g. MinJerk/PointReach1D-v0")
    parser.add_argument(
        "--timesteps",
        type=_cli.steps,
        default=None,
        help="total environment steps, in [1, 1e12] (default: the block's n_timesteps)",
    )
    parser.add_argument(
        "--seed",
        type=_cli.seed,
        default=None,
        help=f"training seed of a new run, in [0, {_cli.MAX_SEED}] (default 0)",
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="run folder (default runs/<preset>__seed<S>)"
    )
    parser.add_argument("--resume", type=Path, default=None, help="continue the run in this folder")
    parser.add_argument(
        "--force",
        action="store_true",
        help="replace the run in an existing run folder with the new run (the old run is "
        "deleted once the new one saves its first checkpoint, kept if it stops before)",
    )
    parser.add_argument(
        "--preset",
        default=None,
        help="a block of hyperparams/ppo.yml or a preset of hyperparams/recipes.yml (default: "
        "the env id); e.g. PointReach1D-v0-order2 for the cost-order experiment",
    )
    parser.add_argument(
        "--hyperparams",
        type=_cli.existing_file,
        default=None,
        help=f"the YAML file (default {training.HYPERPARAMS_PATH})",
    )
    parser.add_argument(
        "--eval-freq", type=_cli.steps, default=None, help="steps between evaluations (>= 1)"
    )
    parser.add_argument(
        "--eval-episodes",
        type=_cli.int_range(1, training.MAX_EVAL_EPISODES),
        default=None,
        help=f"episodes per periodic evaluation, in [1, {training.MAX_EVAL_EPISODES}]",
    )
    parser.add_argument(
        "--checkpoint-freq", type=_cli.steps, default=None, help="steps between checkpoints (>= 1)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--no-evaluate", action="store_true", help="skip the final benchmark evaluation"
    )
    parser.add_argument(
        "--gym-packages",
        nargs="*",
        default=[],
        help="modules that register more tasks (recorded in config.yml for --resume)",
    )
    return parser


def _plan(parser: argparse.ArgumentParser, args: argparse.Namespace, training):
    """The checked plan of the run (``training.prepare_run``); a refusal exits with status 2."""
    try:
        return training.prepare_run(
            env_id=args.env,
            timesteps=args.timesteps,
            seed=args.seed,
            out=args.out,
            resume=args.resume,
            preset=args.preset,
            hyperparams_path=args.hyperparams,
            eval_freq=args.eval_freq,
            eval_episodes=args.eval_episodes,
            checkpoint_freq=args.checkpoint_freq,
            gym_packages=args.gym_packages,
            force=args.force,
        )
    except (FileNotFoundError, ValueError) as error:
        parser.error(str(error))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    from agents import training

    parser = _parser(training)
    args = parser.parse_args(argv)
    plan = _plan(parser, args, training)
    command = ["-m", "agents.cli.train"] if training.INSTALLED else ["scripts/train.py"]
    try:
        training.execute(
            plan,
            progress_bar=not args.no_progress,
            evaluate=not args.no_evaluate,
            argv=[*command, *argv],
        )
    except KeyboardInterrupt:
        return 130
    except (FileNotFoundError, ValueError) as error:
        print(f"{parser.prog}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
