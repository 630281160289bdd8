"""The ``ppo`` agent: a trained PPO policy from a run folder, acting deterministically.

``agents.make("ppo", env)`` loads the task's shipped reference policy
(``models/<id without namespace>/``); ``agents.make("ppo", env, model=DIR)`` any run folder
written by ``scripts/train.py`` (or one of its ``checkpoints/step_N/`` folders). The agent
takes RAW observations of the environment and applies the saved VecNormalize observation
statistics itself when the run normalised observations, so it goes through the same
evaluation path as every baseline.

Loading checks the folder before it unpickles anything (:func:`check_model_folder`): a path to
a ``model.zip`` stands for its folder; the folder must hold ``model.zip`` (or a checkpoint), a
``config.yml`` that names the task (``env_id``), a complete SB3 archive, and
``vecnormalize.pkl`` when that config normalised observations (``normalize`` with
``norm_obs``), whose statistics must fit the policy's observations. Each refusal is a
``FileNotFoundError`` (a missing file) or a ``ValueError`` (a corrupt one) naming the file.

Model files (``model.zip``, ``vecnormalize.pkl``) are pickles: load them only from trusted
sources.
"""

from __future__ import annotations

import json
import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.paths import (
    CONFIG_FILE,
    MODEL_FILE,
    MODELS_DIR,
    STATS_FILE,
    env_name,
    latest_checkpoint,
)
from agents.zoo_format import parse_normalize, resolve_wrapper
from envs.arm_memory import ArmEventFeatures, ArmEventMemory
from envs.memory import EventFeatures, PointEventMemory

#: The event-memory wrappers the agent applies itself, and the memory each keeps.
MEMORY_WRAPPERS = {EventFeatures: PointEventMemory, ArmEventFeatures: ArmEventMemory}


def default_model_dir(env_id: str) -> Path:
    """The shipped reference policy of a task: ``models/PointReach1D-v0/`` for its id."""
    return MODELS_DIR / env_name(env_id)


def _find_config(folder: Path) -> Path | None:
    for candidate in (folder, folder.parent.parent):  # run folder, or run/checkpoints/step_N
        if (candidate / CONFIG_FILE).exists():
            return candidate / CONFIG_FILE
    return None


#: The members of an SB3 ``model.zip`` that loading needs.
MODEL_MEMBERS = ("data", "policy.pth")


def check_model_zip(path: str | os.PathLike) -> int:
    """The steps an SB3 ``model.zip`` was trained for, after checking the archive is complete.

    Raises ``FileNotFoundError`` if it is missing and ``ValueError`` naming it when it is not
    a zip (a truncated copy), misses a member SB3 needs or fails its checksums.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"PPO model {path} does not exist")
    try:
        with zipfile.ZipFile(path) as archive:
            missing = [name for name in MODEL_MEMBERS if name not in archive.namelist()]
            if missing:
                raise ValueError(
                    f"corrupt PPO model {path}: no {', '.join(missing)} in the archive "
                    "(not an SB3 model, or cut short)"
                )
            bad = archive.testzip()
            if bad is not None:
                raise ValueError(f"corrupt PPO model {path}: member {bad} fails its checksum")
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, OSError) as error:
        raise ValueError(
            f"corrupt PPO model {path}: {error} (a truncated or partly copied file?)"
        ) from error
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"corrupt PPO model {path}: its data member: {error}") from error
    try:
        return int(data["num_timesteps"])
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"corrupt PPO model {path}: no step count in its data") from error


def normalises_observations(hyperparams: dict) -> bool:
    """Whether a run with these hyperparameters normalised its observations (VecNormalize's
    ``norm_obs``, True unless the ``normalize`` entry turns it off)."""
    normalize = parse_normalize(hyperparams.get("normalize"))
    return normalize is not None and bool(normalize.get("norm_obs", True))


def check_model_folder(
    model_dir: str | os.PathLike, env_id: str | None = None
) -> tuple[Path, dict[str, Any]]:
    """The folder holding the ``model.zip`` to load and the run's config, checked, unloaded.

    ``model_dir`` is a run folder, a ``checkpoints/step_N/`` folder or a ``model.zip`` in one
    (its folder is used); a run folder without ``model.zip`` gives its latest checkpoint.
    ``FileNotFoundError`` for a missing folder, model, config or statistics; ``ValueError``
    for a corrupt one, another file given, or a policy trained on a task other than
    ``env_id``.
    """
    folder = Path(model_dir)
    if folder.is_file():
        if folder.name != MODEL_FILE:
            raise ValueError(
                f"PPO model {folder} is a file, not a run folder: pass the folder that holds "
                f"{MODEL_FILE}"
            )
        folder = folder.parent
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
        if not isinstance(trained_on, str):
            raise TypeError(f"env_id is {trained_on!r}, not a task id")
        config["env_kwargs"] = dict(config.get("env_kwargs") or {})
        hyperparams = config.get("hyperparams") or {}
        norm_obs = normalises_observations(hyperparams)
    except (yaml.YAMLError, KeyError, TypeError, ValueError, SyntaxError, NameError) as error:
        raise ValueError(f"corrupt PPO config {config_path}: {error}") from error
    if env_id is not None and env_id != trained_on:
        raise ValueError(f"PPO model {folder} was trained on {trained_on!r}, not {env_id!r}")
    check_model_zip(folder / MODEL_FILE)
    if norm_obs and not (folder / STATS_FILE).is_file():
        raise FileNotFoundError(
            f"PPO model folder {folder} has no {STATS_FILE}, but its run normalised "
            f"observations ({config_path} has normalize: {hyperparams.get('normalize')}); "
            "without the statistics the policy would see raw observations"
        )
    return folder, config


class PPOAgent:
    """A PPO policy with SB3's ``predict`` on raw observations (evaluation mode).

    Args:
        model: an SB3 ``PPO`` model.
        normalizer: the run's ``VecNormalize`` (only its observation statistics are used) or
            None when observations were not normalised.
        env_id, env_kwargs: the task the policy was trained on (from the run's config).
        env_wrapper: the run's ``env_wrapper`` (from its config): with
            ``envs.memory.EventFeatures`` or ``envs.arm_memory.ArmEventFeatures`` the agent
            keeps the event memory itself, one row per row of the batches it is given, fed by
            its own actions (so it acts on the raw env, one call per step, as every agent); any
            other wrapper is refused (ValueError).
    """

    name = "ppo"

    def __init__(
        self,
        model: Any,
        normalizer: Any = None,
        env_id: str | None = None,
        env_kwargs: dict | None = None,
        model_dir: Path | None = None,
        env_wrapper: Any = None,
    ):
        wrapper = resolve_wrapper(env_wrapper)
        if wrapper is not None and wrapper not in MEMORY_WRAPPERS:
            raise ValueError(
                "agent 'ppo' applies env_wrapper envs.memory.EventFeatures and "
                f"envs.arm_memory.ArmEventFeatures itself, not "
                f"{env_wrapper!r}: evaluate that policy on the wrapped env with its own "
                "model.predict"
            )
        self.memory_config = None
        self.memory_class = MEMORY_WRAPPERS.get(wrapper)
        if wrapper is not None:
            import gymnasium as gym

            probe = gym.make(env_id, **dict(env_kwargs or {}))
            self.memory_config = probe.unwrapped.config
            probe.close()
        self.memory = None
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

        ``model_dir`` as for :func:`check_model_folder`, which checks it first. Raises
        ``FileNotFoundError`` for a missing folder or file and ``ValueError`` for a corrupt one
        or a policy trained on another task, naming the path.
        """
        if kwargs:
            raise ValueError(f"agent 'ppo' takes model=DIR and device=..., got {sorted(kwargs)}")
        if model_dir is None:
            if env_id is None:
                raise ValueError(
                    "agent 'ppo' needs model=DIR when the environment has no registered id"
                )
            model_dir = default_model_dir(env_id)
            if not model_dir.exists():
                raise FileNotFoundError(
                    f"no shipped PPO policy for {env_id!r}: {model_dir} does not exist "
                    "(train one with scripts/train.py and pass model=DIR)"
                )
        folder, config = check_model_folder(model_dir, env_id)
        import torch
        from stable_baselines3 import PPO

        torch.set_num_threads(1)
        try:
            model = PPO.load(folder / MODEL_FILE, device=device)
        except (
            zipfile.BadZipFile,
            ValueError,
            KeyError,
            EOFError,
            RuntimeError,
            AssertionError,
            OSError,
        ) as error:
            raise ValueError(f"corrupt PPO model {folder / MODEL_FILE}: {error}") from error
        normalizer = None
        stats = folder / STATS_FILE
        if stats.exists():
            try:
                with open(stats, "rb") as handle:
                    normalizer = pickle.load(handle)
                normalizer.training = False
                expected = model.observation_space.shape
                if getattr(normalizer, "norm_obs", False):
                    shape = tuple(normalizer.obs_rms.mean.shape)
                    if shape != tuple(expected):
                        raise ValueError(
                            f"its observation moments have shape {shape}, the policy's "
                            f"observations {tuple(expected)}"
                        )
            except (
                pickle.UnpicklingError,
                EOFError,
                AttributeError,
                ValueError,
                TypeError,
                IndexError,
                ImportError,
            ) as error:
                raise ValueError(f"corrupt VecNormalize statistics {stats}: {error}") from error
        wrapper = (config.get("hyperparams") or {}).get("env_wrapper")
        return cls(model, normalizer, config["env_id"], config["env_kwargs"], folder, wrapper)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's interface on raw observations (obs_dim,) or (B, obs_dim); actions in [-1, 1]."""
        observation = np.asarray(observation, dtype=np.float32)
        single = observation.ndim == 1
        if self.memory_config is not None:
            observation = self._with_memory(observation[None] if single else observation)
            observation = observation[0] if single else observation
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
        if self.memory is not None:
            self.memory.act(np.atleast_2d(action))
        return action, state

    def _with_memory(self, observation: np.ndarray) -> np.ndarray:
        """The batch (B, obs) with the event features of its rows' episodes so far."""
        if self.memory is None or self.memory.rows != len(observation):
            self.memory = self.memory_class(self.memory_config, len(observation))
        return self.memory.augment(observation, self.memory.observe(observation))
