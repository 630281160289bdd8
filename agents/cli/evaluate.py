"""Evaluate one agent on one task's seeded episodes and write the results JSON.

    python scripts/evaluate.py --env MinJerk/PointReach2D-v0 --agent feedback --episodes 100 \
        --seed 0 --out results/feedback.json [--trajectories results/feedback.npz] [--model DIR]
    minjerk-evaluate [...]                                  (the same, installed)

Episode i is reset with seed S + i, so every agent sees the same episodes. The JSON holds
``env``, ``agent``, ``seed``, the per-episode metrics under ``episodes`` and their mean and 95%
interval under ``summary``; ``--trajectories`` writes ``t`` (E, T) and ``pos``, ``vel``,
``acc``, ``jerk``, ``target`` (E, T, dim), NaN padded. ``--gym-packages`` imports modules that
register further tasks. Unknown ids or agents, a missing model or a non-positive episode
count exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents import cli as _cli


def main(argv: list[str] | None = None) -> int:
    parser = _cli.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", required=True, help="task id, e.g. MinJerk/PointReach2D-v0")
    from agents.registry import agent_names, agent_spec

    described = "; ".join(f"{n}: {agent_spec(n).description}" for n in agent_names())
    parser.add_argument(
        "--agent",
        required=True,
        help=f"an agent that applies to --env (a wrong name lists them). {described}",
    )
    parser.add_argument(
        "--model",
        type=Path,
        help="ppo: a run folder (default: the shipped policy); generic_ppo, sac: a zoo run "
        "folder, on any task it was trained on (default: the shipped run)",
    )
    parser.add_argument("--episodes", type=_cli.positive_int, default=100, help="episodes (>= 1)")
    parser.add_argument("--seed", type=_cli.nonnegative_int, default=0, help="evaluation seed")
    parser.add_argument("--out", type=Path, required=True, help="results JSON to write")
    parser.add_argument("--trajectories", type=Path, help="trajectories .npz to write")
    parser.add_argument("--gym-packages", nargs="*", default=[], help="modules that register tasks")
    args = parser.parse_args(argv)

    import numpy as np

    import agents
    from agents.benchmark import import_packages
    from agents.evaluation import evaluate
    from agents.io import atomic_write, atomic_write_json

    try:
        added = import_packages(args.gym_packages)
    except ImportError as error:
        parser.error(f"cannot import a --gym-packages module: {error}")
    import envs

    valid_envs = sorted(set(envs.ENV_IDS) | set(added))
    _cli.check_choice(parser, "env", args.env, valid_envs)
    takes_model = [n for n in agent_names() if agent_spec(n).takes_options]
    anywhere = [n for n in agent_names() if agent_spec(n).model_anywhere]
    if args.model is not None and args.agent in anywhere:
        _cli.check_choice(parser, "agent", args.agent, agent_names())
    else:
        _cli.check_choice(parser, "agent", args.agent, agents.agents_for(args.env))
    kwargs = {}
    if args.model is not None:
        if args.agent not in takes_model:
            parser.error(f"--model applies to --agent {', '.join(takes_model)} only")
        kwargs["model"] = args.model
    _cli.check_output_file(parser, "--out", args.out)
    _cli.check_output_file(parser, "--trajectories", args.trajectories)
    try:
        agent = agents.make(args.agent, args.env, **kwargs)
    except (FileNotFoundError, ValueError) as error:
        parser.error(str(error))
    try:
        result = evaluate(agent, args.env, args.episodes, args.seed, agent_name=args.agent)
    except ValueError as error:  # a model that does not fit the task's observations
        parser.error(f"--agent {args.agent} on {args.env}: {error}")
    if args.trajectories is not None:
        if not result.trajectories:
            parser.error(f"{args.env} reports no trajectories")
        atomic_write(
            args.trajectories, lambda f: np.savez_compressed(f, **result.trajectories), mode="wb"
        )
    atomic_write_json(args.out, result.to_json())
    summary = result.summary
    keys = [k for k in ("jerk_ratio", "endpoint_error", "success", "return") if k in summary]
    print(f"{args.agent} on {args.env}, {args.episodes} episodes (seed {args.seed}):")
    for key in keys:
        print(f"  {key:<16} {summary[key]['mean']:.6g} ± {summary[key]['ci95']:.2g}")
    print(f"wrote {args.out.resolve()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
