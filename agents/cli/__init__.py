"""The command lines: each module has ``main(argv=None) -> int``, installed as a console script.

    minjerk-evaluate      agents.cli.evaluate       one agent on one task's seeded episodes
    minjerk-benchmark     agents.cli.benchmark      every agent on every task, tables, figures
    minjerk-train         agents.cli.train          PPO training from hyperparams/ppo.yml
    minjerk-floors        agents.cli.floors         the variants' jerk floors
    minjerk-bench-envs    agents.cli.bench_envs     steps per second beside Reacher-v5
    minjerk-seed-example  agents.cli.seed_example   Hogan's minimum-jerk example (the source text)

In a checkout ``python scripts/<name>.py`` runs the same ``main``. The benchmark's default
``results/`` is under ``agents.training.OUTPUT_ROOT`` (the repository root in a checkout, the
current folder in an installed copy); training's default ``runs/`` is in the current folder.
Importing this package sets ``MUJOCO_GL`` to ``egl`` unless it is set.

A command checks its whole command line before it writes a file or starts work. A bad value
exits with status 2 and one line on stderr that names the option and what it accepts, e.g.
``train.py: error: argument --timesteps: must be a whole number of steps in [1, 1e12] (such
as 200000 or 2e5), got 'inf'``: :class:`ArgumentParser` prints argparse's errors on one line,
and the types below (``type=`` of ``add_argument``) and the ``check_*`` functions say what an
option accepts.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from agents.training import (  # noqa: E402
    BENCHMARK_SEED,
    MAX_SEED,
    MAX_STEPS,
    STEPS_TEXT,
    creatable_problem,
)


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser with errors on one line of stderr (``prog: error: ...``), status 2.

    The usage is left to ``--help``, so the line that names the bad option is the whole
    message.
    """

    def error(self, message: str):
        message = " ".join(str(message).split())
        self.exit(2, f"{self.prog}: error: {message} (--help lists the options)\n")


def _int_at_least(text: str, low: int, requirement: str) -> int:
    """``int(text)`` if it is at least ``low``; otherwise an error saying ``requirement``."""
    try:
        value = int(text)
    except ValueError:
        value = low - 1
    if value < low:
        raise argparse.ArgumentTypeError(f"must be {requirement}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1 (an episode count, a number of workers)."""
    return _int_at_least(text, 1, "a positive integer")


def nonnegative_int(text: str) -> int:
    """An integer >= 0."""
    return _int_at_least(text, 0, "an integer >= 0")


def int_range(low: int, high: int):
    """A type for ``add_argument``: an integer in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be an integer in [{low}, {high}], got {text!r}")
        return value

    parse.__name__ = f"integer in [{low}, {high}]"
    return parse


def seed(text: str) -> int:
    """A seed: an integer in [0, MAX_SEED]."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {MAX_SEED}], got {text!r}")
    return value


def steps(text: str) -> int:
    """A whole number of environment steps in [1, MAX_STEPS], written ``200000`` or ``2e5``."""
    message = (
        f"must be a whole number of steps in [1, {STEPS_TEXT}] (such as 200000 or 2e5), "
        f"got {text!r}"
    )
    try:
        value = int(text)
    except ValueError:
        try:
            number = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(message) from None
        if not (math.isfinite(number) and number.is_integer()):
            raise argparse.ArgumentTypeError(message) from None
        value = int(number)
    if not 1 <= value <= MAX_STEPS:
        raise argparse.ArgumentTypeError(message)
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (a duration in seconds)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def existing_file(text: str) -> Path:
    """The path of a file that exists (an input such as ``--hyperparams``)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder; give a file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text}")
    return path


def check_output_file(parser: argparse.ArgumentParser, option: str, path: Path | None) -> None:
    """Exit with status 2 unless ``path`` (an option's output file) can be written; creates
    nothing. None (the option not given) passes."""
    if path is None:
        return
    if Path(path).is_dir():
        parser.error(f"{option} {path} is a folder; give the file to write")
    problem = creatable_problem(path)
    if problem is not None:
        parser.error(f"{option} {path}: {problem}")


def check_choice(parser: argparse.ArgumentParser, name: str, value: str, valid) -> None:
    """Exit with status 2 and the list of valid choices if ``value`` is not one of them."""
    if value not in valid:
        parser.error(f"unknown {name} {value!r}; valid choices: {', '.join(valid)}")


def add_episode_options(parser: argparse.ArgumentParser) -> None:
    """``--episodes`` (>= 1, default 100) and ``--seed`` of the first episode (default the
    held-out episodes of the bars, ``BENCHMARK_SEED``)."""
    parser.add_argument(
        "--episodes", type=positive_int, default=100, help="episodes per task (>= 1)"
    )
    parser.add_argument(
        "--seed",
        type=seed,
        default=BENCHMARK_SEED,
        help=f"seed of the first episode, in [0, {MAX_SEED}] (default {BENCHMARK_SEED})",
    )
