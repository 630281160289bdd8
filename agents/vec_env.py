"""Stable-baselines3 adapters: the native vector environment, and a lighter DummyVecEnv.

SB3 does not accept Gymnasium vector environments; :class:`SB3VecEnv` presents a
:class:`envs.point_reach_vector.PointReachVectorEnv` as an SB3 ``VecEnv`` (auto-reset in the
same step, the last observation in ``infos[i]["terminal_observation"]``), so PPO can train
on thousands of copies in one process::

    venv = make_sb3_vec_env("MinJerk/PointReach1D-v0", num_envs=16, seed=0)

Tasks without a native vector env (the arm) run in :class:`InfoDummyVecEnv`, SB3's
``DummyVecEnv`` without its deep copy of every step's infos.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from envs.memory import EventFeatures, PointEventMemory
from envs.reaching import LazyDict


class _CopyRow(Mapping):
    """Copy ``i``'s read-only view of a mapping of per-copy arrays, read on access.

    ``keys`` limits the view to those keys (default: every key of ``arrays``); ``scalar`` turns
    an element into a Python scalar. Used for a step's reward terms (SB3 reads only
    ``episode``/``is_success`` of a running copy's info, so a dict of every term for every
    copy at every step, a third of the adapter's time, is not built) and for a copy's row of
    the batch's episode metrics (floats). ``dict(row)`` gives the plain dict.
    """

    __slots__ = ("_arrays", "_keys", "_i", "_scalar")

    def __init__(
        self,
        arrays: Mapping,
        i: int,
        keys: Sequence[str] | None = None,
        scalar: Callable[[Any], Any] = float,
    ):
        self._arrays, self._i, self._keys, self._scalar = arrays, i, keys, scalar

    def __getitem__(self, key: str) -> Any:
        if self._keys is not None and key not in self._keys:
            raise KeyError(key)
        return self._scalar(self._arrays[key][self._i])

    def __iter__(self):
        return iter(self._arrays if self._keys is None else self._keys)

    def __len__(self) -> int:
        return len(self._arrays if self._keys is None else self._keys)

    def __repr__(self) -> str:
        return repr(dict(self))


class SB3VecEnv(VecEnv):
    """An SB3 ``VecEnv`` over a Gymnasium vector env with ``AutoresetMode.SAME_STEP``.

    ``infos[i]`` holds the step's reward terms of copy i (a read-only mapping whose values
    are read from the step's arrays on access); at an episode end it is a dict with also
    ``terminal_observation``, ``TimeLimit.truncated``, ``metrics`` (the episode metrics, a
    dict of floats evaluated when read) and ``episode`` (``r``: return, ``l``: length), as
    SB3's Monitor would write it, so ``ep_rew_mean`` is logged without a VecMonitor.
    """

    def __init__(self, vector_env: Any):
        if getattr(vector_env, "autoreset_mode", None) is not AutoresetMode.SAME_STEP:
            raise ValueError("vector_env must use autoreset_mode=AutoresetMode.SAME_STEP")
        self.vector_env = vector_env
        super().__init__(
            vector_env.num_envs, vector_env.single_observation_space, vector_env.single_action_space
        )
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=np.int64)

    def reset(self):
        seeds = self._seeds
        seed = None if seeds[0] is None else [int(s) for s in seeds]
        options = self._options[0] or None
        obs, _ = self.vector_env.reset(seed=seed, options=options)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminations, truncations, infos = self.vector_env.step(self._actions)
        dones = terminations | truncations
        self._returns += rewards
        self._lengths += 1
        per_copy_keys = [
            key
            for key, value in infos.items()
            if isinstance(value, np.ndarray)
            and not key.startswith("_")
            and key != "final_obs"
            and value.shape[:1] == (self.num_envs,)
        ]
        out: list[Mapping[str, Any]] = [
            _CopyRow(infos, i, per_copy_keys, np.generic.item) for i in range(self.num_envs)
        ]
        for i in np.flatnonzero(dones):
            info = out[i] = dict(out[i])
            info["terminal_observation"] = infos["final_obs"][i]
            info["TimeLimit.truncated"] = bool(truncations[i] and not terminations[i])
            if "metrics" in infos:  # per-copy arrays, each with its mask "_<key>"
                metrics = infos["metrics"]
                keys = [key for key in metrics if not key.startswith("_")]
                info["metrics"] = LazyDict(keys, partial(dict, _CopyRow(metrics, int(i), keys)))
            info["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i])}
            self._returns[i] = 0.0
            self._lengths[i] = 0
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.vector_env.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.vector_env, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.vector_env, attr_name, value)

    def env_method(self, method_name: str, *args, indices: VecEnvIndices = None, **kwargs) -> list:
        method = getattr(self.vector_env, method_name)
        return [method(*args, **kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def make_sb3_vec_env(
    env_id: str, num_envs: int, seed: int | None = None, env_kwargs: dict | None = None
) -> SB3VecEnv:
    """The task's native vector env as an SB3 ``VecEnv`` (copy i seeded with ``seed + i``)."""
    import envs  # noqa: F401  (registers the suite)

    vector_env = gym.make_vec(
        env_id,
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        **(env_kwargs or {}),
    )
    venv = SB3VecEnv(vector_env)
    if seed is not None:
        venv.seed(seed)
    return venv


class InfoDummyVecEnv(DummyVecEnv):
    """SB3's ``DummyVecEnv`` returning a shallow copy of each copy's info instead of a deep one.

    ``DummyVecEnv.step_wait`` deep-copies the list of infos at every step, because an env may
    hand out the same dict twice. The suite's envs build a new info dict at every step, and
    their episode records (``info["trajectory"]``, ``info["metrics"]``) are new dicts at
    every episode end, computed when first read, so the deep copy (about a tenth of an arm
    training's wall time, mostly the recorded rows of every finished episode, and it would
    compute every episode's metrics) protects nothing. An env added to
    the suite that reuses a nested object of its info across steps would need SB3's class.
    Each dict is still copied, so a caller that edits a returned info does not edit the buffer.
    Everything else, the auto-reset and ``terminal_observation`` included, is ``DummyVecEnv``'s.
    """

    def step_wait(self) -> VecEnvStepReturn:
        for i, env in enumerate(self.envs):
            obs, self.buf_rews[i], terminated, truncated, self.buf_infos[i] = env.step(
                self.actions[i]
            )
            self.buf_dones[i] = terminated or truncated
            self.buf_infos[i]["TimeLimit.truncated"] = truncated and not terminated
            if self.buf_dones[i]:
                self.buf_infos[i]["terminal_observation"] = obs
                obs, self.reset_infos[i] = env.reset()
            self._save_obs(i, obs)
        infos = [dict(info) for info in self.buf_infos]
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), infos


class VecEventFeatures(VecEnvWrapper):
    """:class:`envs.memory.EventFeatures` for a whole VecEnv of a point-mass task: one
    :class:`envs.memory.PointEventMemory` with a row per copy, so the native batched env keeps
    its speed. The same observations as wrapping every copy, ``terminal_observation`` included.
    """

    def __init__(self, venv: VecEnv, config: Any = None):
        if config is None:
            config = venv.get_attr("config", [0])[0]
        self.memory = PointEventMemory(config, venv.num_envs)
        super().__init__(
            venv, observation_space=self.memory.observation_space(venv.observation_space)
        )

    def reset(self):
        obs = self.venv.reset()
        return self.memory.augment(obs, self.memory.observe(obs))

    def step_async(self, actions: np.ndarray) -> None:
        self.memory.act(actions)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        ended = [i for i in np.flatnonzero(dones) if "terminal_observation" in infos[i]]
        if ended:
            last = np.stack([infos[i]["terminal_observation"] for i in ended])
            augmented = self.memory.augment(last, self.memory.observe(last, np.array(ended)))
            for row, i in enumerate(ended):
                infos[i] = {**infos[i], "terminal_observation": augmented[row]}
        return self.memory.augment(obs, self.memory.observe(obs)), rewards, dones, infos


#: The VecEnv twin of a Gymnasium wrapper class, applied to a native batched env at once.
VEC_WRAPPERS: dict[type, Callable[[VecEnv], VecEnv]] = {EventFeatures: VecEventFeatures}
