"""Shared command-line helpers of the scripts (argument checks that exit with status 2)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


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
