"""Train a PPO policy on a minjerk-bench task (hyperparameters from hyperparams/ppo.yml).

    python scripts/train.py --env MinJerk/PointReach1D-v0              # the shipped recipe
    python scripts/train.py --env MinJerk/PointReach1D-v0 --seed 1 --out runs/p1d_s1
    python scripts/train.py --resume runs/p1d_s1                      # continue a stopped run
    python scripts/train.py --env MinJerk/PointReach1D-v0 --preset PointReach1D-v0-order4
    python scripts/train.py --gym-packages my_tasks --env MinJerk/SlowReach-v0 \
        --hyperparams my_ppo.yml                                        # a task of your own
    minjerk-train [...]                                               # the same, installed

The run folder gets the model, its VecNormalize statistics, config.yml, the command line,
the git revision, checkpoints, TensorBoard logs (``tensorboard --logdir DIR/tb``), the
evaluation curve (curve.csv) and the benchmark bars (evaluation.json). Ctrl-C saves a
checkpoint that ``--resume`` continues and ``agents.make("ppo", env, model=DIR)`` loads.
command.txt records ``python scripts/train.py ...`` in a checkout and ``python -m
agents.cli.train ...`` in an installed copy.
"""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    from agents import training

    ids = training.env_ids()
    parser = argparse.ArgumentParser(
        description="Train PPO on a minjerk-bench task.",
        epilog="env ids: " + ", ".join(ids),
    )
    parser.add_argument("--env", help="environment id, e.g. MinJerk/PointReach1D-v0")
    parser.add_argument(
        "--timesteps", type=float, default=None, help="total environment steps (default: YAML)"
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--out", default=None, help="run folder (default runs/<preset>__seed<S>)")
    parser.add_argument("--resume", default=None, help="continue the run in this folder")
    parser.add_argument(
        "--preset",
        default=None,
        help="hyperparameter block of hyperparams/ppo.yml (default: the env id); e.g. "
        "PointReach1D-v0-order2 for the cost-order experiment",
    )
    parser.add_argument(
        "--hyperparams", default=str(training.HYPERPARAMS_PATH), help="the YAML file"
    )
    parser.add_argument("--eval-freq", type=int, default=None, help="steps between evaluations")
    parser.add_argument(
        "--eval-episodes", type=int, default=None, help="episodes per periodic evaluation"
    )
    parser.add_argument(
        "--checkpoint-freq", type=int, default=None, help="steps between checkpoints"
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
    args = parser.parse_args(argv)
    from agents.benchmark import import_packages

    try:
        ids = sorted(set(ids) | set(import_packages(args.gym_packages)))
    except ImportError as error:
        parser.error(f"cannot import a --gym-packages module: {error}")
    if args.resume is None:
        if args.env is None:
            parser.error("--env is required (or --resume DIR); valid ids: " + ", ".join(ids))
        if args.env not in ids:
            parser.error(f"unknown env id {args.env!r}; valid ids: " + ", ".join(ids))
        preset = args.preset or args.env
        valid = training.presets(args.hyperparams)
        if preset not in valid:
            parser.error(f"no preset {preset!r} in {args.hyperparams}; presets: {valid}")
    command = ["-m", "agents.cli.train"] if training.INSTALLED else ["scripts/train.py"]
    try:
        training.train(
            env_id=args.env,
            timesteps=None if args.timesteps is None else int(args.timesteps),
            seed=args.seed,
            out=args.out,
            resume=args.resume,
            preset=args.preset,
            hyperparams_path=args.hyperparams,
            eval_freq=args.eval_freq,
            eval_episodes=args.eval_episodes,
            checkpoint_freq=args.checkpoint_freq,
            progress_bar=not args.no_progress,
            evaluate=not args.no_evaluate,
            argv=[*command, *argv],
            gym_packages=args.gym_packages,
        )
    except KeyboardInterrupt:
        return 130
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
