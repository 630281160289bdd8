"""One evaluation path for every agent: seeded episodes -> per-episode metrics and trajectories.

Episode i of an evaluation with seed S is reset with seed S + i, so every agent of a task sees
the same episodes (the same starts, targets, jumps and pushes), whatever it does in them. The
metrics are the environment's own ``info["metrics"]`` at the episode end (see envs.metrics);
the trajectories are its ``info["trajectory"]``, stacked and NaN padded in the layout of
docs/tasks.md#evaluation-files: ``t`` (E, T), ``pos``, ``vel``, ``acc``, ``jerk``, ``target``
(E, T, dim).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from agents.registry import Agent
from envs import checks

TRAJECTORY_KEYS = ("t", "pos", "vel", "acc", "jerk", "target")
#: Normal quantile of a two-sided 95% interval (the summaries use mean +- 1.96 s / sqrt(n)).
Z95 = 1.959963984540054


@dataclass
class EvaluationResult:
    """Per-episode records and trajectories of one agent on one task."""

    env_id: str
    agent: str
    seed: int
    episodes: list[dict[str, float]]
    trajectories: dict[str, np.ndarray] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def summary(self) -> dict[str, dict[str, float]]:
        return summarise(self.episodes)

    def to_json(self) -> dict[str, Any]:
        """The results JSON of docs/tasks.md#evaluation-files: env, agent, seed, episodes,
        summary (and env_kwargs)."""
        return {
            "env": self.env_id,
            "env_kwargs": self.env_kwargs,
            "agent": self.agent,
            "seed": self.seed,
            "episodes": self.episodes,
            "summary": self.summary,
        }


def summarise(episodes: list[Mapping[str, float]]) -> dict[str, dict[str, float]]:
    """Mean and 95% interval half-width (normal approximation) of each metric over episodes.

    Non-finite values (e.g. SPARC of an agent that never moves) are left out of that metric's
    statistics; ``n`` says how many episodes counted.
    """
    keys = sorted({key for episode in episodes for key in episode})
    out = {}
    for key in keys:
        values = np.array([float(e.get(key, math.nan)) for e in episodes], dtype=np.float64)
        finite = values[np.isfinite(values)]
        n = finite.size
        mean = float(finite.mean()) if n else math.nan
        half = float(Z95 * finite.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
        median = float(np.median(finite)) if n else math.nan
        out[key] = {"mean": mean, "ci95": half, "median": median, "n": n}
    return out


def _stack_trajectories(trajectories: list[Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    if not trajectories:
        return {}
    length = max(len(tr["t"]) for tr in trajectories)
    out = {}
    for key in TRAJECTORY_KEYS:
        first = np.asarray(trajectories[0][key])
        stacked = np.full((len(trajectories), length) + first.shape[1:], np.nan)
        for i, tr in enumerate(trajectories):
            values = np.asarray(tr[key], dtype=np.float64)
            stacked[i, : len(values)] = values
        out[key] = stacked
    return out


def evaluate(
    agent: Agent,
    env_id: str,
    episodes: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    agent_name: str | None = None,
    trajectories: bool = True,
) -> EvaluationResult:
    """Run ``agent`` deterministically on ``episodes`` seeded episodes of ``env_id``.

    Args:
        agent: anything with SB3's ``predict`` (``agents.make(name, env_id)``).
        env_id: a registered id (``import envs`` registers the suite).
        episodes: number of episodes (>= 1); episode i is reset with ``seed + i``.
        seed: the evaluation seed (an integer >= 0).
        env_kwargs: passed to ``gym.make``.
        agent_name: the name recorded in the result (default: the agent's ``name``).
        trajectories: keep the episodes' trajectories (``info["trajectory"]``).
    """
    count = checks.integer("episodes", episodes, 1)
    seed = checks.integer("seed", seed, 0)
    env = gym.make(env_id, **(env_kwargs or {}))
    records: list[dict[str, float]] = []
    kept: list[Mapping[str, np.ndarray]] = []
    try:
        for i in range(count):
            obs, _ = env.reset(seed=seed + i)
            start, done, total, info = True, False, 0.0, {}
            while not done:
                action, _ = agent.predict(obs, episode_start=np.array([start]), deterministic=True)
                start = False
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                done = terminated or truncated
            metrics = {key: float(value) for key, value in dict(info.get("metrics", {})).items()}
            metrics.setdefault("return", total)
            if truncated and not terminated:
                metrics["truncated"] = 1.0
            records.append(metrics)
            if trajectories and "trajectory" in info:
                kept.append(info["trajectory"])
    finally:
        env.close()
    name = agent_name or getattr(agent, "name", type(agent).__name__)
    return EvaluationResult(
        env_id, name, seed, records, _stack_trajectories(kept), dict(env_kwargs or {})
    )
