"""A natively vectorised point-mass reaching environment (batched numpy, one process).

``gym.make_vec("MinJerk/PointReach2D-v0", num_envs=1024)`` builds it (registered as the ids'
``vector_entry_point``). Copy i reset with ``seed=s`` draws its episodes from its own generator
seeded with ``s + i``, exactly as a :class:`envs.point_reach.PointReachEnv` reset with seed
``s + i`` would, so both give the same episodes step by step.
"""

from __future__ import annotations

from numbers import Integral
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from envs import checks
from envs.point_reach import PointReachBatch, PointReachEnv
from envs.reaching import HorizonSpec


class PointReachVectorEnv(HorizonSpec, VectorEnv):
    """``num_envs`` copies of :class:`envs.point_reach.PointReachEnv` stepped as one batch.

    Args:
        num_envs: number of copies (>= 1).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default: the step after an
            episode ends resets that copy and ignores its action) or ``AutoresetMode.SAME_STEP``
            (the copy resets within the step that ends it; the last observation of the episode
            is in ``infos["final_obs"]`` and its info in ``infos["final_info"]``).
        metrics: compute ``infos["metrics"]`` at episode ends (costs a little time; the raw
            per-step terms are always there).
        max_episode_steps: accepted for ``gym.make_vec`` (which passes a registered limit);
            episodes end at their duration, and ``spec.max_episode_steps`` is the horizon.
        **kwargs: the arguments of :class:`envs.point_reach.PointReachEnv` but
            ``render_mode``, which must be None: the vector environment does not render
            (``gym.make_vec(..., vectorization_mode="sync", render_mode="rgb_array")`` gives
            copies that do).

    At the step where episodes end, ``infos["metrics"]`` is a dict (computed when first read,
    :class:`envs.reaching.LazyDict`) of arrays over the copies, each key ``k`` with its mask
    ``_k``, and ``infos["_metrics"]`` the mask of the copies whose episode ended: what
    ``gym.make_vec(..., vectorization_mode="sync")`` gives for the single environments' dicts.
    The environment pickles and deep-copies; the copy continues every copy's episode.
    """

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        metrics: bool = True,
        max_episode_steps: int | None = None,
        **kwargs: Any,
    ):
        self.num_envs = checks.integer("num_envs", num_envs, 1)
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {mode}")
        self.autoreset_mode = mode
        render_mode = kwargs.pop("render_mode", None)
        if render_mode is not None:
            raise ValueError(
                f"render_mode must be None (the native vector environment does not render; "
                f"use vectorization_mode='sync' for copies that do), got {render_mode!r}"
            )
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.render_mode = None
        single = PointReachEnv(**kwargs)
        self.config = single.config
        self.spec_kwargs = kwargs
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.compute_metrics = bool(metrics)
        self._batch = PointReachBatch(self.config, self.num_envs, record=self.compute_metrics)
        self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._all = np.arange(self.num_envs)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._has_reset = False

    @property
    def cost_order(self) -> int:
        return self.config.cost_order

    @property
    def control_step(self) -> float:
        return self.config.control_step

    @property
    def max_episode_steps(self) -> int:
        """Control steps of the longest episode (``duration_range`` max): the horizon."""
        return self.config.max_steps

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        if seed is not None:
            if isinstance(seed, Integral):
                seeds = [int(seed) + i for i in range(self.num_envs)]
            else:
                try:
                    seeds = [int(s) for s in seed]
                except (TypeError, ValueError) as error:
                    raise ValueError(
                        f"seed must be an int or {self.num_envs} ints, got {seed!r}"
                    ) from error
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} ints, got {len(seeds)}")
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._reset_copies(self._all, options)
        self._ended[:] = False
        self._has_reset = True
        return self._batch.observation(), {}

    def _reset_copies(self, index: np.ndarray, options: dict[str, Any] | None = None) -> None:
        uniforms, noise, kick = self._draws(index)
        self._batch.reset(index, uniforms, options, noise, kick)

    def _draws(self, index: np.ndarray) -> tuple:
        """Each copy's draws of a new episode (:meth:`PointReachBatch.episode_draws`), from its
        own generator (as the single env draws them)."""
        return self._batch.episode_draws([self._rngs[i] for i in index])

    def step(self, actions):
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        batch = self._batch
        actions = np.asarray(actions, dtype=np.float64)
        restarting = None
        if self.autoreset_mode is AutoresetMode.NEXT_STEP and self._ended.any():
            # These copies' episodes ended on the previous step: they start new ones now and
            # their actions are ignored. A reset is a pure function of its draws, so reset
            # before the batched step (which moves them one harmless step) and again after.
            restarting = np.flatnonzero(self._ended)
            uniforms, noise, kick = self._draws(restarting)
            batch.reset(restarting, uniforms, None, noise, kick)
            actions = actions.copy()
            actions[restarting] = 0.0
        obs, reward, done, terms = batch.step(actions)
        if restarting is not None:
            batch.reset(restarting, uniforms, None, noise, kick)
            obs[restarting] = batch.observation(restarting)
            reward[restarting] = 0.0
            done[restarting] = False
            for value in terms.values():
                value[restarting] = 0
        infos: dict[str, Any] = dict(terms)
        ended = np.flatnonzero(done)
        if ended.size and self.compute_metrics:
            infos["metrics"] = batch.metrics(ended)
            infos["_metrics"] = done.copy()
        terminations = done.copy()
        truncations = np.zeros(self.num_envs, dtype=bool)
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            if ended.size:
                final_obs = np.full(self.num_envs, None, dtype=object)
                for i in ended:
                    final_obs[i] = obs[i].copy()
                infos["final_obs"] = final_obs
                infos["_final_obs"] = done.copy()
                # The ended episodes' last info, as Gymnasium's SyncVectorEnv gives it.
                infos["final_info"] = {
                    k: v for k, v in infos.items() if not k.startswith(("final", "_final"))
                }
                infos["_final_info"] = done.copy()
                self._reset_copies(ended)
                obs[ended] = batch.observation(ended)
        else:
            self._ended = done
        return obs, reward, terminations, truncations, infos

    def close_extras(self, **kwargs: Any) -> None:
        pass


__all__ = ["PointReachVectorEnv"]
