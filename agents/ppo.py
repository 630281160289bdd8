"""The ``ppo`` agent: a trained PPO policy from a run folder, acting deterministically.

``agents.make("ppo", env)`` loads the task's shipped reference policy
(``models/<id without namespace>/``); ``agents.make("ppo", env, model=DIR)`` any run folder
written by ``scripts/train.py`` (or one of its ``checkpoints/step_N/`` folders). The agent
takes RAW observations of the environment and applies the saved VecNormalize observation
statistics itself when the run normalised observations, so it goes through the same
evaluation path as every baseline.

Model files (``model.zip``, ``vecnormalize.pkl``) are pickles: load them only from trusted
sources.
"""

from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.training import (
    CONFIG_FILE,
    MODEL_FILE,
    MODELS_DIR,
    STATS_FILE,
    env_name,
    latest_checkpoint,
)


def default_model_dir(env_id: str) -> Path:
    """The shipped reference policy of a task: ``models/PointReach1D-v0/`` for its id."""
    return MODELS_DIR / env_name(env_id)


def _find_config(folder: Path) -> Path | None:
    for candidate in (folder, folder.parent.parent):  # run folder, or run/checkpoints/step_N
        if (candidate / CONFIG_FILE).exists():
            return candidate / CONFIG_FILE
    return None


class PPOAgent:
    """A PPO policy with SB3's ``predict`` on raw observations (evaluation mode).

    Args:
        model: an SB3 ``PPO`` model.
        normalizer: the run's ``VecNormalize`` (only its observation statistics are used) or
            None when observations were not normalised.
        env_id, env_kwargs: the task the policy was trained on (from the run's config).
    """

    name = "ppo"

    def __init__(
        self,
        model: Any,
        normalizer: Any = None,
        env_id: str | None = None,
        env_kwargs: dict | None = None,
        model_dir: Path | None = None,
    ):
        self.model = model
        self.normalizer = normalizer if getattr(normalizer, "norm_obs", False) else None
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})
        self.model_dir = model_dir
        self.observation_space = model.observation_space
        self.action_space = model.action_space

    @classmethod
    def load(
        cls,
        model_dir: str | os.PathLike | None = None,
        env_id: str | None = None,
        device: str = "cpu",
        **kwargs: Any,
    ) -> PPOAgent:
        """Load a run folder (by default the shipped reference policy of ``env_id``).

        Raises ``FileNotFoundError`` for a missing folder or model file and ``ValueError`` for
        a corrupt one or a policy trained on another task, naming the path.
        """
        if kwargs:
            raise ValueError(f"agent 'ppo' takes model=DIR and device=..., got {sorted(kwargs)}")
        if model_dir is None:
            if env_id is None:
                raise ValueError(
                    "agent 'ppo' needs model=DIR when the environment has no registered id"
                )
            folder = default_model_dir(env_id)
            if not folder.exists():
                raise FileNotFoundError(
                    f"no shipped PPO policy for {env_id!r}: {folder} does not exist "
                    "(train one with scripts/train.py and pass model=DIR)"
                )
        else:
            folder = Path(model_dir)
        if not folder.is_dir():
            raise FileNotFoundError(f"PPO model folder {folder} does not exist")
        if not (folder / MODEL_FILE).exists():
            checkpoint = latest_checkpoint(folder)
            if checkpoint is None:
                raise FileNotFoundError(
                    f"PPO model folder {folder} has no {MODEL_FILE} and no checkpoints/"
                )
            folder = checkpoint
        config_path = _find_config(folder)
        if config_path is None:
            raise FileNotFoundError(f"PPO model folder {folder} has no {CONFIG_FILE}")
        try:
            config = yaml.safe_load(config_path.read_text())
            trained_on = config["env_id"]
            env_kwargs = dict(config.get("env_kwargs") or {})
        except (yaml.YAMLError, KeyError, TypeError) as error:
            raise ValueError(f"corrupt PPO config {config_path}: {error}") from error
        if env_id is not None and env_id != trained_on:
            raise ValueError(f"PPO model {folder} was trained on {trained_on!r}, not {env_id!r}")
        import torch
        from stable_baselines3 import PPO

        torch.set_num_threads(1)
        try:
            model = PPO.load(folder / MODEL_FILE, device=device)
        except (zipfile.BadZipFile, ValueError, KeyError, EOFError, RuntimeError) as error:
            raise ValueError(f"corrupt PPO model {folder / MODEL_FILE}: {error}") from error
        normalizer = None
        stats = folder / STATS_FILE
        if stats.exists():
            try:
                with open(stats, "rb") as handle:
                    normalizer = pickle.load(handle)
            except (pickle.UnpicklingError, EOFError, AttributeError, ValueError) as error:
                raise ValueError(f"corrupt VecNormalize statistics {stats}: {error}") from error
            normalizer.training = False
        return cls(model, normalizer, trained_on, env_kwargs, folder)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's interface on raw observations (obs_dim,) or (B, obs_dim); actions in [-1, 1]."""
        observation = np.asarray(observation, dtype=np.float32)
        expected = self.observation_space.shape
        if observation.shape[-len(expected) :] != expected:
            raise ValueError(
                f"observation shape {observation.shape} does not fit the policy "
                f"(trained on {self.env_id!r} {self.env_kwargs or ''} with {expected})"
            )
        if self.normalizer is not None:
            observation = self.normalizer.normalize_obs(observation)
        action, state = self.model.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        return action, state
