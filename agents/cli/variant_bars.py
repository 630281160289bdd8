"""PPO on the variant tasks beside ``optimal``/``informed``, ``feedback`` and the floor.

    python scripts/variant_bars.py [--env ID] [--model DIR ...] [--episodes N] [--seed S]
                                   [--json FILE] [--markdown FILE]

For each task of the suite with a variant (or the one ``--env``), on episodes j = 0..N-1
seeded ``seed + j`` (by default the 100 held-out episodes of the bars, seed 1000000): the
median jerk ratio, success and median endpoint error of the PPO run folders (``--model``,
repeated for several training seeds, with one ``--env``; by default the shipped policy
``models/<task>/``), of the family's reference agent and ``feedback``, the floor, and the
bars of ``agents.training.variants.VARIANT_BARS`` (with several seeds: mean and 95% interval).
``--json`` and ``--markdown`` write the results atomically. A bad option exits with status 2
before any work.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import envs  # noqa: F401
from agents import cli as _cli
from agents.io import atomic_write_json, atomic_write_text
from agents.ppo import default_model_dir
from agents.training.variants import VARIANT_BARS, variant_comparison, variant_table
from envs.tasks import TASKS

#: The suite's tasks with a variant that has bars, in table order.
VARIANT_TASKS = tuple(
    spec.id
    for spec in TASKS
    if any((spec.family, variant) in VARIANT_BARS for variant in spec.variants)
)


def main(argv: list[str] | None = None) -> int:
    parser = _cli.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--env", choices=VARIANT_TASKS, help="one variant task (default: all)")
    parser.add_argument(
        "--model", type=Path, action="append", help="a PPO run folder (repeat for seeds)"
    )
    _cli.add_episode_options(parser)
    parser.add_argument("--json", type=Path, help="write the results as JSON to this file")
    parser.add_argument("--markdown", type=Path, help="write the table to this file")
    args = parser.parse_args(argv)
    if args.model and not args.env:
        parser.error("--model needs --env (the task its run folders were trained on)")
    for option in ("--json", "--markdown"):
        _cli.check_output_file(parser, option, getattr(args, option[2:]))
    for folder in args.model or []:
        if not folder.is_dir():
            parser.error(f"--model {folder}: no such run folder")
    results = []
    for env_id in [args.env] if args.env else VARIANT_TASKS:
        folders = args.model or [default_model_dir(env_id)]
        results.append(variant_comparison(env_id, folders, args.episodes, args.seed))
    table = variant_table(results)
    print(table)
    if args.json:
        print(f"wrote {atomic_write_json(args.json, {'results': results}).resolve()}")
    if args.markdown:
        print(f"wrote {atomic_write_text(args.markdown, table + chr(10)).resolve()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
