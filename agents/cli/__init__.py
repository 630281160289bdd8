"""The command lines: each module has ``main(argv=None) -> int``, installed as a console script.

    minjerk-evaluate      agents.cli.evaluate       one agent on one task's seeded episodes
    minjerk-benchmark     agents.cli.benchmark      every agent on every task, tables, figures
    minjerk-train         agents.cli.train          PPO training from hyperparams/ppo.yml
    minjerk-floors        agents.cli.floors         the variants' jerk floors
    minjerk-bench-envs    agents.cli.bench_envs     steps per second beside Reacher-v5
    minjerk-seed-example  agents.cli.seed_example   the seed text's minimum-jerk example

In a checkout ``python scripts/<name>.py`` runs the same ``main``. Outputs with a default
place (the benchmark's ``results/``, training's ``runs/``) go under
``agents.training.OUTPUT_ROOT``: the repository root in a checkout, the current folder in an
installed copy. Bad arguments exit with status 2. Importing this package sets ``MUJOCO_GL``
to ``egl`` unless it is set.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from error
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}") from error
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return value


def check_choice(parser: argparse.ArgumentParser, name: str, value: str, valid) -> None:
    """Exit with status 2 and the list of valid choices if ``value`` is not one of them."""
    if value not in valid:
        parser.error(f"unknown {name} {value!r}; valid choices: {', '.join(valid)}")
