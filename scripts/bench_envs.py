"""Steps per second of every registered task, beside Gymnasium's Reacher-v5 in the same run.

    python scripts/bench_envs.py [--json FILE] [--seconds S]

Each single environment is built with ``gym.make`` (all default wrappers: the passive env
checker, order enforcing, the time limit) and stepped with uniformly random actions, resetting
at episode ends. The point-mass vector environment (``gym.make_vec`` with its
``vector_entry_point``) is timed at 1, 64, 1024 and 4096 copies. Ratios are to Reacher-v5's
steps per second measured in this run. ``--json`` writes ``{"rows": [{"env", "copies",
"steps_per_second", "ratio_to_reacher", ...}]}`` atomically.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import envs  # noqa: E402
from agents.io import atomic_write_json  # noqa: E402

REFERENCE = "Reacher-v5"
VECTOR_ID = "MinJerk/PointReach2D-v0"
VECTOR_COPIES = (1, 64, 1024, 4096)


def time_single(env_id: str, seconds: float) -> float:
    env = gym.make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(1000)]
    steps, start = 0, time.perf_counter()
    deadline = start + seconds
    while True:
        for action in actions:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        steps += len(actions)
        now = time.perf_counter()
        if now >= deadline:
            env.close()
            return steps / (now - start)


def time_vector(env_id: str, copies: int, seconds: float) -> float:
    env = gym.make_vec(env_id, num_envs=copies, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, env.action_space.shape) for _ in range(50)]
    steps, start = 0, time.perf_counter()
    deadline = start + seconds
    while True:
        for action in actions:
            env.step(action)
        steps += len(actions) * copies
        now = time.perf_counter()
        if now >= deadline:
            env.close()
            return steps / (now - start)


def physics_steps_per_control_step(env_id: str) -> int | None:
    env = gym.make(env_id).unwrapped
    config = getattr(env, "config", None)
    frame_skip = getattr(env, "frame_skip", None)
    env.close()
    if config is not None and hasattr(config, "physics_step"):
        return round(config.control_step / config.physics_step)
    return frame_skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--json", type=Path, help="write the table as JSON to this file")
    parser.add_argument("--seconds", type=float, default=2.0, help="time per measurement (s)")
    args = parser.parse_args(argv)
    if not args.seconds > 0:
        parser.error("--seconds must be > 0")

    rows = []
    reference = time_single(REFERENCE, args.seconds)
    rows.append(
        {
            "env": REFERENCE,
            "copies": 1,
            "steps_per_second": reference,
            "physics_steps_per_control_step": physics_steps_per_control_step(REFERENCE),
        }
    )
    for env_id in envs.ENV_IDS:
        rows.append(
            {
                "env": env_id,
                "copies": 1,
                "steps_per_second": time_single(env_id, args.seconds),
                "physics_steps_per_control_step": physics_steps_per_control_step(env_id),
            }
        )
    for copies in VECTOR_COPIES:
        rows.append(
            {
                "env": f"{VECTOR_ID} (vector)",
                "copies": copies,
                "steps_per_second": time_vector(VECTOR_ID, copies, args.seconds),
                "physics_steps_per_control_step": None,
            }
        )
    for row in rows:
        row["ratio_to_reacher"] = row["steps_per_second"] / reference

    print(f"{'env':<42} {'copies':>6} {'steps/s':>12} {'x Reacher':>10} {'physics/ctrl':>12}")
    for row in rows:
        physics = row["physics_steps_per_control_step"]
        print(
            f"{row['env']:<42} {row['copies']:>6} {row['steps_per_second']:>12,.0f} "
            f"{row['ratio_to_reacher']:>10.2f} {physics if physics is not None else '-':>12}"
        )
    if args.json:
        atomic_write_json(args.json, {"rows": rows, "seconds_per_measurement": args.seconds})
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
