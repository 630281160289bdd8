"""Steps per second of every registered task, beside Gymnasium's Reacher-v5 in the same run.

    python scripts/bench_envs.py [--json FILE] [--seconds S]
    minjerk-bench-envs [...]                                (the same, installed)

Each single environment is built with ``gym.make`` (all default wrappers: the passive env
checker, order enforcing, the time limit) and stepped with uniformly random actions, resetting
at episode ends. The point-mass vector environment (``gym.make_vec`` with its
``vector_entry_point``) is timed at 1, 64, 1024 and 4096 copies. Each measurement alternates
short blocks of the task and of Reacher-v5 (``--rounds`` of each within ``--seconds``), so that
other load on the machine slows both alike; the ratio is the median of the per-round ratios.
``--json`` writes ``{"rows": [{"env", "copies",
"steps_per_second", "ratio_to_reacher", ...}]}`` atomically and prints its absolute path. A bad
option (``--seconds`` not in (0, 3600], ``--rounds`` below 1, a ``--json`` that is a folder or
cannot be written) exits with status 2 before any measurement.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import envs
from agents import cli as _cli
from agents.io import atomic_write_json

REFERENCE = "Reacher-v5"
VECTOR_ID = "MinJerk/PointReach2D-v0"
VECTOR_COPIES = (1, 64, 1024, 4096)
#: The longest ``--seconds`` accepted (an hour per measurement).
MAX_SECONDS = 3600.0


class SingleRunner:
    """Steps one ``gym.make`` environment with pre-drawn uniformly random actions."""

    def __init__(self, env_id: str):
        self.env = gym.make(env_id)
        self.env.reset(seed=0)
        self.env.action_space.seed(0)
        self.actions = [self.env.action_space.sample() for _ in range(1000)]

    def run(self, seconds: float) -> float:
        env, steps, start = self.env, 0, time.perf_counter()
        deadline = start + seconds
        while True:
            for action in self.actions:
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset()
            steps += len(self.actions)
            now = time.perf_counter()
            if now >= deadline:
                return steps / (now - start)


class VectorRunner:
    """Steps the native vector environment with ``copies`` copies."""

    def __init__(self, env_id: str, copies: int):
        self.copies = copies
        self.env = gym.make_vec(env_id, num_envs=copies, vectorization_mode="vector_entry_point")
        self.env.reset(seed=0)
        rng = np.random.default_rng(0)
        self.actions = [rng.uniform(-1, 1, self.env.action_space.shape) for _ in range(50)]

    def run(self, seconds: float) -> float:
        steps, start = 0, time.perf_counter()
        deadline = start + seconds
        while True:
            for action in self.actions:
                self.env.step(action)
            steps += len(self.actions) * self.copies
            now = time.perf_counter()
            if now >= deadline:
                return steps / (now - start)


def interleaved(
    runner, reference: SingleRunner, seconds: float, rounds: int
) -> tuple[float, float, float]:
    """Alternate short blocks of ``runner`` and Reacher so that load on the machine hits both.

    Returns (median steps/s, median Reacher steps/s over the same rounds, median of the
    per-round ratios).
    """
    block = seconds / rounds
    ours, theirs = [], []
    for _ in range(rounds):
        theirs.append(reference.run(block))
        ours.append(runner.run(block))
    ratios = [a / b for a, b in zip(ours, theirs)]
    return float(np.median(ours)), float(np.median(theirs)), float(np.median(ratios))


def physics_steps_per_control_step(env_id: str) -> int | None:
    env = gym.make(env_id).unwrapped
    config = getattr(env, "config", None)
    frame_skip = getattr(env, "frame_skip", None)
    env.close()
    if config is not None and hasattr(config, "physics_step"):
        return round(config.control_step / config.physics_step)
    return frame_skip


def main(argv: list[str] | None = None) -> int:
    parser = _cli.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", type=Path, help="write the table as JSON to this file")
    parser.add_argument(
        "--seconds",
        type=_cli.positive_float,
        default=3.0,
        help=f"time per measurement, in (0, {MAX_SECONDS:g}] s (default 3)",
    )
    parser.add_argument(
        "--rounds",
        type=_cli.positive_int,
        default=6,
        help="alternating blocks per measurement (>= 1, default 6)",
    )
    args = parser.parse_args(argv)
    if args.seconds > MAX_SECONDS:
        parser.error(
            f"argument --seconds: must be a number in (0, {MAX_SECONDS:g}], got {args.seconds:g}"
        )
    _cli.check_output_file(parser, "--json", args.json)

    reference = SingleRunner(REFERENCE)
    reference.run(0.2)  # warm up
    measured = []  # (env label, copies, ours, reacher, ratio, physics steps per control step)
    for env_id in envs.ENV_IDS:
        runner = SingleRunner(env_id)
        runner.run(0.2)
        ours, theirs, ratio = interleaved(runner, reference, args.seconds, args.rounds)
        measured.append((env_id, 1, ours, theirs, ratio, physics_steps_per_control_step(env_id)))
    for copies in VECTOR_COPIES:
        runner = VectorRunner(VECTOR_ID, copies)
        runner.run(0.2)
        ours, theirs, ratio = interleaved(runner, reference, args.seconds, args.rounds)
        measured.append((VECTOR_ID, copies, ours, theirs, ratio, None))
    reacher = float(np.median([row[3] for row in measured]))
    rows = [
        {
            "env": REFERENCE,
            "copies": 1,
            "vector": False,
            "steps_per_second": reacher,
            "ratio_to_reacher": 1.0,
            "physics_steps_per_control_step": physics_steps_per_control_step(REFERENCE),
        }
    ]
    for position, (env_id, copies, ours, theirs, ratio, physics) in enumerate(measured):
        rows.append(
            {
                "env": env_id,
                "copies": copies,
                "vector": position >= len(envs.ENV_IDS),
                "steps_per_second": ours,
                "ratio_to_reacher": ratio,
                "reacher_steps_per_second": theirs,
                "physics_steps_per_control_step": physics,
            }
        )

    print(f"{'env':<42} {'copies':>6} {'steps/s':>12} {'x Reacher':>10} {'physics/ctrl':>12}")
    for row in rows:
        physics = row["physics_steps_per_control_step"]
        print(
            f"{row['env'] + (' (vector)' if row['vector'] else ''):<42} {row['copies']:>6} "
            f"{row['steps_per_second']:>12,.0f} "
            f"{row['ratio_to_reacher']:>10.2f} {physics if physics is not None else '-':>12}"
        )
    if args.json:
        data = {"rows": rows, "seconds_per_measurement": args.seconds}
        print(f"wrote {atomic_write_json(args.json, data).resolve()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
