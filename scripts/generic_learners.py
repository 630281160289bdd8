"""Generic learners on a task, with and without ``envs.wrappers.GenericLearnerWrapper``.

Trains stable-baselines3's ``PPO("MlpPolicy")`` and ``SAC("MlpPolicy")`` with the library's
defaults (plus what the wrapper and a reward normaliser need) for a fixed budget of wall time
or steps, each with the wrapper on and off, then runs each deterministic policy on the held-out
episodes (seeds 1_000_000 + j) through ``agents.rollouts.run_episodes`` and prints a table:
algorithm, wrapper, steps, wall time, success rate, median jerk ratio, median endpoint error
(fraction of A), mean return (the env's own return, ``info["metrics"]["return"]``, which the
wrapper leaves as it is). One training runs at a time, on one torch thread.

    python scripts/generic_learners.py                       # PPO, SAC x on, off; 5 min each
    python scripts/generic_learners.py --algos ppo --wrapper on --minutes 2 --no-potential
    python scripts/generic_learners.py --algos ppo --wrapper on --minutes 15 \\
        --hyperparams '{n_envs: 16, n_steps: 256, batch_size: 1024, gamma: 1.0}'

``--hyperparams`` takes a PPO block of rl-baselines3-zoo keys (YAML; ``n_envs``,
``normalize``, ``policy_kwargs`` as a ``dict(...)`` string, ``lin_`` schedules, the PPO
constructor's keys); it replaces the defaults of PPO runs. The wrapper's ``gamma`` is the
learner's discount. docs/generic_learners.md reports the results.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import torch
import yaml
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import envs  # noqa: E402, F401  (registers the suite)
from agents.rollouts import run_episodes  # noqa: E402
from agents.training.bars import summarise  # noqa: E402
from agents.training.hyperparams import ppo_arguments  # noqa: E402
from agents.vec_env import InfoDummyVecEnv  # noqa: E402
from agents.zoo_format import parse_normalize  # noqa: E402
from envs.wrappers import GenericLearnerWrapper  # noqa: E402

#: The held-out episodes of trained policies (docs/tasks.md#evaluation-files).
HELD_OUT_SEED = 1_000_000
#: The wrapper's settings of the "on" runs (docs/generic_learners.md#results): the action
#: fraction that helps SB3's defaults; the reward scale stays 1, as a reward normaliser
#: (``--norm-reward``, the default) rescales the reward anyway.
WRAPPER_DEFAULTS = {
    "terminal_as_potential": False,
    "reward_scale": 1.0,
    "action_fraction": 0.5,
    "clip_obs": None,
}


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="MinJerk/PointReach1D-v0")
    parser.add_argument("--algos", nargs="+", default=["ppo", "sac"], choices=["ppo", "sac"])
    parser.add_argument("--wrapper", nargs="+", default=["on", "off"], choices=["on", "off"])
    parser.add_argument("--minutes", type=float, default=5.0, help="wall time per training")
    parser.add_argument("--timesteps", type=int, default=10**9, help="steps per training (cap)")
    parser.add_argument("--episodes", type=int, default=100, help="held-out episodes")
    parser.add_argument("--seed", type=int, default=0)
    potential = parser.add_mutually_exclusive_group()
    potential.add_argument("--potential", dest="potential", action="store_true", default=None)
    potential.add_argument("--no-potential", dest="potential", action="store_false")
    parser.add_argument("--reward-scale", type=float, default=None)
    parser.add_argument("--action-fraction", type=float, default=None)
    parser.add_argument("--clip-obs", type=float, default=None)
    norm = parser.add_mutually_exclusive_group()
    norm.add_argument("--norm-reward", dest="norm_reward", action="store_true", default=True)
    norm.add_argument("--no-norm-reward", dest="norm_reward", action="store_false")
    parser.add_argument("--hyperparams", default=None, help="a PPO block of zoo keys (YAML)")
    parser.add_argument("--json", default=None, help="append the rows to this JSON-lines file")
    args = parser.parse_args(argv)
    if args.minutes <= 0 or args.timesteps < 1 or args.episodes < 1:
        parser.error("--minutes must be > 0, --timesteps and --episodes >= 1")
    return args


def wrapper_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The wrapper's settings of the "on" runs: the defaults, with the options given."""
    chosen = {
        "terminal_as_potential": args.potential,
        "reward_scale": args.reward_scale,
        "action_fraction": args.action_fraction,
        "clip_obs": args.clip_obs,
    }
    out = dict(WRAPPER_DEFAULTS)
    out.update({key: value for key, value in chosen.items() if value is not None})
    return out


def ppo_block(text: str | None) -> dict[str, Any]:
    """The PPO block of ``--hyperparams``: run keys (n_envs, normalize) and PPO's arguments."""
    if text is None:
        return {}
    block = yaml.safe_load(text)
    if not isinstance(block, dict):
        raise SystemExit(f"--hyperparams must be a YAML mapping, got {text!r}")
    return block


class WallClock(BaseCallback):
    """Stops ``learn`` after ``seconds`` of wall time."""

    def __init__(self, seconds: float):
        super().__init__()
        self.seconds = seconds
        self.deadline = 0.0

    def _on_training_start(self) -> None:
        self.deadline = time.perf_counter() + self.seconds

    def _on_step(self) -> bool:
        return time.perf_counter() < self.deadline


def make_venv(env_id: str, n_envs: int, seed: int, wrapped: dict[str, Any] | None):
    """An SB3 VecEnv of ``n_envs`` copies (seeds seed + i), each wrapped when ``wrapped``."""
    return make_vec_env(
        env_id,
        n_envs=n_envs,
        seed=seed,
        env_kwargs={"render_mode": None},
        vec_env_cls=InfoDummyVecEnv,
        wrapper_class=GenericLearnerWrapper if wrapped is not None else None,
        wrapper_kwargs=wrapped,
    )


def train_and_evaluate(
    algo: str, wrapped: dict[str, Any] | None, args: argparse.Namespace
) -> dict[str, Any]:
    """One training of ``algo`` (wrapper settings ``wrapped``, or None: off) and its scores."""
    block = ppo_block(args.hyperparams) if algo == "ppo" else {}
    arguments = ppo_arguments(block) if block else {}
    cls = PPO if algo == "ppo" else SAC
    gamma = arguments.get("gamma", 0.99)  # both algorithms' default
    if wrapped is not None:
        wrapped = {**wrapped, "gamma": gamma}
    normalize = parse_normalize(block.get("normalize"))
    if "normalize" not in block and args.norm_reward:
        normalize = {"norm_obs": False, "norm_reward": True}
    n_envs = int(block.get("n_envs", 1))
    venv = make_venv(args.env, n_envs, args.seed, wrapped)
    if normalize is not None:
        venv = VecNormalize(venv, gamma=gamma, **normalize)
    model = cls("MlpPolicy", venv, seed=args.seed, device="cpu", verbose=0, **arguments)
    started = time.perf_counter()
    model.learn(args.timesteps, callback=WallClock(args.minutes * 60.0))
    wall = time.perf_counter() - started
    evaluation = make_venv(args.env, args.episodes, 0, wrapped)
    if normalize is not None:
        evaluation = VecNormalize(
            evaluation, training=False, norm_reward=False, norm_obs=venv.norm_obs
        )
        if venv.norm_obs:
            evaluation.obs_rms = venv.obs_rms
    records = run_episodes(model, args.env, args.episodes, HELD_OUT_SEED, venv=evaluation)
    evaluation.close()
    venv.close()
    summary = summarise(records)
    return {
        "env": args.env,
        "algorithm": algo.upper(),
        "wrapper": "on" if wrapped is not None else "off",
        "wrapper_kwargs": wrapped,
        "normalize": normalize,
        "hyperparams": block,
        "steps": int(model.num_timesteps),
        "wall_s": round(wall, 1),
        "success": summary["success"],
        "jerk_ratio": summary["jerk_ratio"],
        "endpoint_error_rel": summary["endpoint_error_rel"],
        "return": summary["return"],
    }


def table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| algorithm | wrapper | steps | wall (s) | success | median jerk_ratio "
        "| median endpoint_error_rel | mean return |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['algorithm']} | {r['wrapper']} | {r['steps']} | {r['wall_s']:.0f} "
            f"| {r['success']:.2f} | {r['jerk_ratio']:.3g} | {r['endpoint_error_rel']:.3g} "
            f"| {r['return']:.4g} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    torch.set_num_threads(1)
    rows = []
    for algo in args.algos:
        for switch in args.wrapper:
            wrapped = wrapper_kwargs(args) if switch == "on" else None
            row = train_and_evaluate(algo, wrapped, args)
            rows.append(row)
            print(json.dumps(row), flush=True)
            if args.json:
                with open(args.json, "a") as out:
                    out.write(json.dumps(row) + "\n")
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
