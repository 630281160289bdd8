"""Warm starts (``init_from``): a new run's policy and statistics from another run's folder."""

from __future__ import annotations

import copy
import os
import pickle
from collections.abc import Mapping
from pathlib import Path

import yaml

from agents.paths import CONFIG_FILE, DATA_ROOT, INSTALLED, MODEL_FILE, STATS_FILE


def source_folder(source: str | os.PathLike) -> Path:
    """A run folder named by ``init_from``: absolute, or relative to ``DATA_ROOT`` (a shipped
    policy such as ``models/PointReach1D-v0``); in an installed copy, a relative folder that
    is not shipped is relative to the current folder."""
    folder = Path(source)
    if folder.is_absolute() or (INSTALLED and not (DATA_ROOT / folder).exists()):
        return folder
    return DATA_ROOT / folder


def warm_start_statistics(venv, source: str | os.PathLike) -> bool:
    """Start ``venv`` (a VecNormalize) from the source run's reward scale (and its observation
    moments when they have the same shape, or on the entries of the source's observation when
    this one appends entries to it: the new ones start at mean 0 and variance 1, and with the
    source's sample count behind them they stay near that, so they reach the policy about
    raw, clipped to ``clip_obs``); False if the source has no statistics."""
    path = source_folder(source) / STATS_FILE
    if not path.is_file():
        return False
    with open(path, "rb") as handle:
        theirs = pickle.load(handle)
    venv.ret_rms = copy.deepcopy(theirs.ret_rms)
    if getattr(venv, "norm_obs", False) and getattr(theirs, "norm_obs", False):
        if theirs.obs_rms.mean.shape == venv.obs_rms.mean.shape:
            venv.obs_rms = copy.deepcopy(theirs.obs_rms)
        elif appended_entries(venv.observation_space, theirs.observation_space):
            n = theirs.obs_rms.mean.shape[0]
            venv.obs_rms.mean[:n] = theirs.obs_rms.mean
            venv.obs_rms.var[:n] = theirs.obs_rms.var
            venv.obs_rms.count = theirs.obs_rms.count
    return True


def action_scale_of(env_id: str, env_kwargs: Mapping | None = None) -> float | None:
    """The ``action_scale`` a task is made with (registered kwargs, then ``env_kwargs``)."""
    import gymnasium as gym

    import envs  # noqa: F401

    kwargs = {**gym.spec(env_id).kwargs, **dict(env_kwargs or {})}
    if "action_scale" in kwargs:
        return float(kwargs["action_scale"])
    import inspect

    from gymnasium.envs.registration import load_env_creator

    creator = load_env_creator(gym.spec(env_id).entry_point)
    default = inspect.signature(creator).parameters.get("action_scale")
    return None if default is None else float(default.default)


def warm_start(policy, source: str | os.PathLike, action_scale: float | None = None) -> list[str]:
    """Copy the parameters of another run's policy (``init_from``) that fit ``policy``.

    ``source`` is a run or model folder (relative paths from the repository root). Tensors with
    the same name and shape are copied; ``log_std`` of another action size gets the source's
    mean value (an axis-shared policy moves from 2-D to 3-D this way); a gain actor with event
    memory takes a memoryless one's law with gains of 0 on the memory; the rest keeps its fresh
    initialisation. When this task's ``action_scale`` differs from the source task's (the
    point-mass variants use 4 and 8, the nominal tasks 2), the policy's mean action and noise
    are rescaled so that it starts with the same physical commands (``scale_actions``).
    Returns the names copied; ValueError if nothing fits.
    """
    from stable_baselines3 import PPO

    folder = source_folder(source)
    if not (folder / MODEL_FILE).is_file():
        raise FileNotFoundError(f"init_from {source}: no {MODEL_FILE} in {folder}")
    source_policy = PPO.load(folder / MODEL_FILE, device="cpu").policy
    # the same weights make another law under another time-to-go factor: refuse, do not copy
    theirs_scaling = getattr(source_policy, "time_scaling", None)
    ours_scaling = getattr(policy, "time_scaling", None)
    if theirs_scaling != ours_scaling:
        raise ValueError(
            f"init_from {source}: its policy has time_scaling={theirs_scaling}, this one "
            f"{ours_scaling}; set the same time_scaling in policy_kwargs"
        )
    copied = _copy_parameters(policy, source_policy, source)
    if action_scale is not None and (folder / CONFIG_FILE).is_file():
        config = yaml.safe_load((folder / CONFIG_FILE).read_text())
        theirs_scale = action_scale_of(config["env_id"], config.get("env_kwargs"))
        if theirs_scale is not None and theirs_scale != action_scale:
            if not hasattr(policy, "scale_actions"):
                raise ValueError(
                    f"init_from {source}: its action_scale {theirs_scale} differs from "
                    f"{action_scale} and {type(policy).__name__} cannot rescale its actions"
                )
            policy.scale_actions(theirs_scale / action_scale)
            copied.append(f"actions scaled by {theirs_scale / action_scale:g}")
    return copied


def _copy_parameters(policy, source_policy, source: str | os.PathLike) -> list[str]:
    """Copy the tensors of ``source_policy`` that fit ``policy`` (and ``log_std``); their names."""
    import torch as th

    theirs = source_policy.state_dict()
    ours = policy.state_dict()
    copied = [
        name
        for name, value in theirs.items()
        if name != "log_std" and name in ours and ours[name].shape == value.shape
    ]
    mine = getattr(policy, "mlp_extractor", None)
    if hasattr(mine, "widen_from"):  # a gain actor with memory from a memoryless one
        source = getattr(source_policy, "mlp_extractor", None)
        copied += mine.widen_from(source, theirs, ours, "mlp_extractor.")
    copied += _appended_inputs(policy, source_policy, theirs, ours)
    copied = list(dict.fromkeys(copied))
    if not copied:
        raise ValueError(f"init_from {source}: no parameter of that policy fits this one")
    with th.no_grad():
        for name in copied:
            if ours[name].shape == theirs[name].shape:
                ours[name].copy_(theirs[name])
        if "log_std" in theirs and "log_std" in ours:
            ours["log_std"].fill_(float(theirs["log_std"].mean()))
            if ours["log_std"].shape == theirs["log_std"].shape:
                ours["log_std"].copy_(theirs["log_std"])
            copied.append("log_std")
    policy.load_state_dict(ours)
    return copied


def appended_entries(space, source_space) -> int:
    """How many entries ``space`` (a Box) appends to ``source_space``: its first entries have
    the source's shape of one axis and bounds; 0 when it does not extend it so."""
    import numpy as np

    shape, theirs = getattr(space, "shape", None), getattr(source_space, "shape", None)
    if not shape or not theirs or len(shape) != 1 or len(theirs) != 1 or shape[0] <= theirs[0]:
        return 0
    n = theirs[0]
    same = np.array_equal(space.low[:n], source_space.low)
    return shape[0] - n if same and np.array_equal(space.high[:n], source_space.high) else 0


def _appended_inputs(policy, source_policy, theirs: dict, ours: dict) -> list[str]:
    """Fill the first layers of an SB3 ``MlpPolicy`` (actor and critic) whose observation
    appends entries to the source's (an event memory's features): the source's weights on its
    entries, 0 on the new ones, so it starts as the source's policy. The names filled."""
    extra = appended_entries(policy.observation_space, source_policy.observation_space)
    if not extra:
        return []
    filled = []
    for net in ("policy_net", "value_net"):
        name = f"mlp_extractor.{net}.0.weight"
        if name not in ours or name not in theirs:
            continue
        mine, their = ours[name], theirs[name]
        if mine.shape != (their.shape[0], their.shape[1] + extra):
            continue
        mine.zero_()
        mine[:, : their.shape[1]] = their
        filled.append(name)
    return filled
