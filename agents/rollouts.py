"""Batched seeded episodes in SB3 VecEnvs: the training env and the bars' evaluation path.

:func:`make_vec_env` builds a task's SB3 VecEnv (its native batched env when it has one);
:func:`run_episodes` runs an agent on seeded episodes in one, many copies at a time, and keeps
each episode's ``info["metrics"]``. Episode j is the episode of
``gym.make(env_id).reset(seed=seed + j)``, as in :func:`agents.evaluation.evaluate`, which
runs the same episodes one at a time (and keeps their trajectories): the policy then sees one
observation per call instead of a batch, and batched physics and inference round
differently, so the two paths give close numbers, not the same bits.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np


def has_native_vector_env(env_id: str) -> bool:
    """Whether the task registers a batched (vector) env of its own."""
    import gymnasium as gym

    import envs  # noqa: F401

    return gym.spec(env_id).vector_entry_point is not None


def make_vec_env(
    env_id: str,
    num_envs: int,
    seed: int | None = None,
    env_kwargs: Mapping | None = None,
    env_wrapper: Any = None,
):
    """An SB3 VecEnv of the task: the native batched env if it has one, else a DummyVecEnv
    (``agents.vec_env.InfoDummyVecEnv``: SB3's, without the deep copy of every step's infos).

    Copy i is seeded with ``seed + i`` either way (the same episodes as ``gym.make(env_id)``
    reset with that seed). Episodes carry ``info["episode"]`` (return, length).
    ``env_wrapper`` (:func:`resolve_wrapper`) wraps every copy; on a native batched env by
    its VecEnv twin (``agents.vec_env.VEC_WRAPPERS``) when it has one, else the copies run in
    a DummyVecEnv.
    """
    import envs  # noqa: F401
    from agents.zoo_format import resolve_wrapper

    wrapper = resolve_wrapper(env_wrapper)
    from agents.vec_env import VEC_WRAPPERS

    if has_native_vector_env(env_id) and (wrapper is None or wrapper in VEC_WRAPPERS):
        from agents.vec_env import make_sb3_vec_env

        venv = make_sb3_vec_env(env_id, num_envs, seed=seed, env_kwargs=dict(env_kwargs or {}))
        return venv if wrapper is None else VEC_WRAPPERS[wrapper](venv)
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

    from agents.vec_env import InfoDummyVecEnv

    # SB3 asks for render_mode="rgb_array" unless told otherwise; training never renders, and
    # an env without rendering (the point mass) refuses that mode.
    kwargs = {"render_mode": None, **dict(env_kwargs or {})}
    return sb3_make_vec_env(
        env_id,
        n_envs=num_envs,
        seed=seed,
        env_kwargs=kwargs,
        vec_env_cls=InfoDummyVecEnv,
        wrapper_class=wrapper,
    )


def run_episodes(
    agent: Any,
    env_id: str,
    episodes: int,
    seed: int,
    env_kwargs: Mapping | None = None,
    copies: int | None = None,
    venv: Any = None,
) -> list[dict[str, float]]:
    """``info["metrics"]`` of ``episodes`` seeded episodes (episode j uses seed ``seed + j``).

    The agent acts on raw observations through SB3's ``predict`` (deterministic). Runs batches
    of ``copies`` episodes in a VecEnv (built here unless ``venv`` is given) and keeps the first
    episode of each copy. Episode j is the episode of ``gym.make(env_id).reset(seed=seed + j)``.
    """
    if copies is None:
        copies = episodes if has_native_vector_env(env_id) else min(episodes, 16)
    if venv is None:
        venv = make_vec_env(env_id, copies, env_kwargs=env_kwargs)
        owned = True
    else:
        owned = False
        copies = venv.num_envs
    records: list[dict[str, float]] = []
    try:
        for offset in range(0, episodes, copies):
            want = min(copies, episodes - offset)
            records.extend(_first_episodes(agent, venv, seed + offset, want))
    finally:
        if owned:
            venv.close()
    return records


def _first_episodes(agent: Any, venv: Any, seed: int, want: int) -> list[dict[str, float]]:
    """The metrics of the first episode of copies 0..want-1 of ``venv`` seeded from ``seed``."""
    venv.seed(seed)
    obs = venv.reset()
    got: dict[int, dict[str, float]] = {}
    starts = np.ones(venv.num_envs, dtype=bool)
    while len(got) < want:
        action, _ = agent.predict(obs, episode_start=starts, deterministic=True)
        obs, _, dones, infos = venv.step(action)
        starts = np.asarray(dones, dtype=bool)
        for i in np.flatnonzero(dones):
            if i < want and i not in got:
                metrics = infos[i]["metrics"]
                got[i] = {key: float(metrics[key]) for key in metrics}
    return [got[i] for i in range(want)]


def baseline_records(
    name: str, env_id: str, episodes: int, seed: int, env_kwargs: Mapping | None = None
) -> list[dict[str, float]]:
    """:func:`run_episodes` of baseline agent ``name`` on ``env_id`` made with ``env_kwargs``."""
    import gymnasium as gym

    from agents.registry import make

    probe = gym.make(env_id, **(env_kwargs or {}))
    try:
        agent = make(name, probe)
    finally:
        probe.close()
    return run_episodes(agent, env_id, episodes, seed, env_kwargs)
