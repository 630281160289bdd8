"""The jerk floors of the target-jump and push variants (``agents.floors``), as a table.

    python scripts/floors.py [--episodes N] [--seed S] [--json FILE]
    minjerk-floors [...]                                    (the same, installed)

For each task of the suite with a variant (its spec's ``variants``), on episodes j = 0..N-1
seeded ``seed + j`` (by default the 100 held-out episodes of the bars, seed 1000000): target
jumps, the ``jerk_ratio`` of the exact causal optimum that lands at rest (the point-mass
``optimal`` under the task's jump statistics); pushes, 1 + the push's own jerk over its first
control step / J*, a bound on every agent's expected ``jerk_ratio`` over the push's two
signs. Median, mean and the share of episodes above 1.5 (the arm's jerk bar). ``--json``
writes ``{"rows": [...]}`` atomically and prints its absolute path. A bad option
(``--episodes 0``, a negative ``--seed``, a ``--json`` that is a folder or cannot be written)
exits with status 2 before any work.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import envs  # noqa: F401
from agents import cli as _cli
from agents.floors import FLOORS
from agents.io import atomic_write_json
from envs.tasks import TASKS as SUITE

#: (env id, floor, function): each task of the suite with a variant that has a floor, by
#: variant (in :data:`FLOORS` order), then in table order.
TASKS = tuple(
    (spec.id, kind, floor)
    for variant, (kind, floor) in FLOORS.items()
    for spec in SUITE
    if variant in spec.variants
)
BAR = 1.5


def main(argv: list[str] | None = None) -> int:
    parser = _cli.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    _cli.add_episode_options(parser)
    parser.add_argument("--json", type=Path, help="write the table as JSON to this file")
    args = parser.parse_args(argv)
    _cli.check_output_file(parser, "--json", args.json)
    rows = []
    print(f"{'task':38s} {'floor':31s} {'median':>7s} {'mean':>7s} {'> 1.5':>6s}")
    for env_id, kind, floor in TASKS:
        values = floor(env_id, args.episodes, args.seed)
        row = {
            "env": env_id,
            "floor": kind,
            "episodes": args.episodes,
            "seed": args.seed,
            "median": float(np.median(values)),
            "mean": float(values.mean()),
            "above_bar": float(np.mean(values > BAR)),
        }
        rows.append(row)
        print(
            f"{env_id:38s} {kind:31s} {row['median']:7.3f} {row['mean']:7.3f}"
            f" {100 * row['above_bar']:5.0f}%"
        )
    if args.json:
        print(f"wrote {atomic_write_json(args.json, {'rows': rows}).resolve()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
