"""A run's PPO model on its training VecEnv: a new one (with its warm start) or a resumed one."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from agents.paths import MODEL_FILE, STATS_FILE
from agents.training.init_from import warm_start, warm_start_statistics
from agents.zoo_format import resolve_policy


def load_model(resume_from: Path, venv, arguments: Mapping[str, Any], tensorboard_log: str):
    """``(venv, model)``: the model of ``resume_from`` (a folder with ``model.zip``) on
    ``venv``, wrapped in its saved VecNormalize statistics (which go on updating) when it has
    them; the block's schedules (``learning_rate``, ``clip_range``) replace the saved ones."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    stats = resume_from / STATS_FILE
    if stats.exists():
        venv = VecNormalize.load(str(stats), venv)
        venv.training = True
    model = PPO.load(
        resume_from / MODEL_FILE,
        env=venv,
        device="cpu",
        tensorboard_log=tensorboard_log,
        custom_objects={k: arguments[k] for k in ("learning_rate", "clip_range") if k in arguments},
    )
    return venv, model


def new_model(
    hyperparams: Mapping[str, Any],
    venv,
    arguments: Mapping[str, Any],
    normalize: dict[str, Any] | None,
    copy_statistics: bool,
    seed: int,
    tensorboard_log: str,
    action_scale: float | None,
):
    """``(venv, model)``: a new PPO model on ``venv`` (wrapped in VecNormalize when the block
    normalises), warm started from the block's ``init_from`` when it names one (its
    statistics too with ``copy_statistics``; ``action_scale``: the training env's, None
    without ``init_from``)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    source = hyperparams.get("init_from")
    if normalize is not None:
        normalize.setdefault("gamma", arguments.get("gamma", 0.99))
        venv = VecNormalize(venv, **normalize)
        if source and copy_statistics:
            warm_start_statistics(venv, source)
    model = PPO(
        resolve_policy(hyperparams.get("policy", "MlpPolicy")),
        venv,
        seed=seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tensorboard_log,
        **arguments,
    )
    if source:
        copied = warm_start(model.policy, source, action_scale)
        print(f"initialised {len(copied)} tensors from {source}", flush=True)
    return venv, model
