"""The hyperparameter blocks: the YAML files, presets, PPO's arguments and their checks.

``hyperparams/ppo.yml`` (``HYPERPARAMS_PATH``) holds the rl-baselines3-zoo blocks, one per env
id, zoo keys only: a ``default`` block merged under each, YAML anchors, ``normalize``,
``policy_kwargs`` as a ``dict(...)`` string, schedules as ``lin_<value>`` (parsed by
``agents.zoo_format``), ``env_kwargs``: arguments that define the task, passed to the training
env, the evaluations and recorded for the agent. ``hyperparams/recipes.yml``
(``RECIPES_PATH``) holds the project's options, merged over them (:func:`load_hyperparams`):
warm starts, critic warm-up, behaviour cloning, presets, and ``train_env_kwargs`` (reward
weights and the like, passed to the training env only: the task and its metrics stay the
registered ones).
"""

from __future__ import annotations

import copy
import inspect
import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import yaml

from agents.paths import HYPERPARAMS_PATH, MODEL_FILE, RECIPES_PATH
from agents.training.imitation import imitation_options
from agents.training.init_from import source_folder
from agents.zoo_format import (
    parse_normalize,
    parse_policy_kwargs,
    parse_schedule,
    resolve_policy,
    resolve_wrapper,
)

#: Keys of a block that rl-baselines3-zoo does not accept (RECIPES_PATH holds them).
PROJECT_KEYS = (
    "env_id",
    "train_env_kwargs",
    "init_from",
    "init_statistics",
    "critic_warmup",
    "lr_warmup",
    "imitate",
    "imitate_episodes",
    "imitate_iterations",
    "imitate_noise",
)
#: Keys of a hyperparameter block that configure the run rather than the PPO constructor:
#: zoo's run keys and the project's (``env_id`` names the task and is neither).
RUN_KEYS = ("policy", "n_timesteps", "n_envs", "normalize", "env_kwargs", "env_wrapper") + tuple(
    key for key in PROJECT_KEYS if key != "env_id"
)

#: The largest step count a run takes (``n_timesteps``, ``--timesteps``, the frequencies).
MAX_STEPS = 10**12
STEPS_TEXT = "1e12"  # MAX_STEPS as messages write it
#: Seeds are integers in [0, MAX_SEED]: numpy's legacy seeding (SB3's ``set_random_seed``)
#: takes seeds below 2**32, and a run's copies use ``seed .. seed + n_envs - 1``.
MAX_SEED = 2**31 - 1
#: The most episodes of a periodic evaluation (the point-mass tasks run them as one batch).
MAX_EVAL_EPISODES = 10_000


# ---- the files --------------------------------------------------------------------------------


def _read_blocks(path: str | os.PathLike) -> dict[str, Any]:
    with open(path) as handle:
        table = yaml.safe_load(handle) or {}
    if not isinstance(table, Mapping):
        raise ValueError(f"hyperparams file {path} must map names to blocks")
    return dict(table)


def _block(table: Mapping[str, Any], key: str, path: str | os.PathLike) -> dict[str, Any]:
    block = table.get(key) or {}
    if not isinstance(block, Mapping):
        raise ValueError(f"block {key!r} of {path} must be a mapping, got {block!r}")
    return dict(block)


def _is_project_file(path: str | os.PathLike) -> bool:
    return Path(path).resolve() == Path(HYPERPARAMS_PATH).resolve()


def _recipes_of(path: str | os.PathLike, recipes_path: str | os.PathLike | None):
    if recipes_path is None and _is_project_file(path):
        recipes_path = RECIPES_PATH
    return recipes_path, ({} if recipes_path is None else _read_blocks(recipes_path))


def load_hyperparams(
    preset: str,
    path: str | os.PathLike = HYPERPARAMS_PATH,
    recipes_path: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """The training configuration of ``preset`` (raw YAML values, parsed later).

    ``hyperparams/ppo.yml`` holds the rl-baselines3-zoo blocks, one per env id, zoo keys only;
    ``hyperparams/recipes.yml`` (``recipes_path``, read with the project's file) holds the
    project's options. Its block for an env id is merged over that id's block; its other keys
    are presets (``PointReach1D-v0-stage1``): each names its ``env_id`` and is merged over
    ``base``, a block of ``path`` (``default`` or an env id; default: the preset's
    ``env_id``). Every block is merged over the file's ``default`` block.

    Another file (``scripts/train.py --hyperparams my.yml``) is read alone unless
    ``recipes_path`` is given, and may hold the project's keys too: its blocks inherit the
    project's ``default`` block, then the file's own ``default``, so a block needs only the
    keys it changes. KeyError for an unknown preset; ValueError for a malformed block.
    """
    path = Path(path)
    table = _read_blocks(path)
    recipes_path, recipes = _recipes_of(path, recipes_path)
    if preset not in table and preset not in recipes:
        valid = presets(path, recipes_path)
        raise KeyError(f"no hyperparameters for {preset!r} in {path}; presets: {valid}")
    merged: dict[str, Any] = {}
    if not _is_project_file(path):  # another file inherits the project's default block
        merged = _block(_read_blocks(HYPERPARAMS_PATH), "default", HYPERPARAMS_PATH)
    merged.update(_block(table, "default", path))
    recipe = _block(recipes, preset, recipes_path)
    merged.update(_base_block(table, recipe, preset, path, recipes_path))
    merged.update(recipe)
    return copy.deepcopy(merged)


def _base_block(
    table: Mapping[str, Any],
    recipe: dict[str, Any],
    preset: str,
    path: Path,
    recipes_path: str | os.PathLike | None,
) -> dict[str, Any]:
    """The block of ``path`` that ``preset``'s recipe goes over (its own, or its ``base``);
    takes ``base`` out of ``recipe``."""
    if preset in table:
        if "base" in recipe:
            raise ValueError(
                f"base of {preset!r} in {recipes_path}: only a preset that is not a block of "
                f"{path} has a base"
            )
        return _block(table, preset, path)
    base = recipe.pop("base", recipe.get("env_id"))
    if base is None:
        raise ValueError(f"preset {preset!r} in {recipes_path} needs an env_id (or a base)")
    if base not in table:
        raise ValueError(
            f"base {base!r} of preset {preset!r} in {recipes_path} is not a block of {path}"
        )
    return _block(table, base, path)


def presets(
    path: str | os.PathLike = HYPERPARAMS_PATH, recipes_path: str | os.PathLike | None = None
) -> list[str]:
    """The names :func:`load_hyperparams` accepts: the blocks of ``path`` and of its recipes."""
    table = _read_blocks(path)
    _, recipes = _recipes_of(path, recipes_path)
    names = [key for key in table if key != "default"]
    return names + [key for key in recipes if key not in table and key != "default"]


# ---- values -----------------------------------------------------------------------------------


class WarmupSchedule:
    """A learning rate that rises linearly from 0 over ``ramp`` steps once the actor trains.

    ``rate(progress_remaining)`` is ``base``'s rate times ``min(1, (step - start) / ramp)``,
    where step = (1 - progress_remaining) * ``total`` is the number of steps done (SB3's
    progress of a run of ``total`` steps) and ``start`` is where the actor starts to learn
    (``critic_warmup``, or 0); before ``start`` the rate is ``base``'s, so a critic warm-up
    runs at the full rate. Adam's first steps move every parameter by about the learning rate
    whatever the gradient's noise (its second-moment estimate holds a few gradients): on a
    warm-started actor that is a large change (the point-mass target-jump stage 2 took an
    update of approximate KL 7-9 at its first actor update without it). The ramp lets Adam's
    moments settle before the steps are full size (the warm-up of Adam's learning rate).
    """

    def __init__(self, base: float | Callable[[float], float], start: int, ramp: int, total: int):
        self.base, self.start, self.ramp, self.total = base, int(start), int(ramp), int(total)

    def __call__(self, progress_remaining: float) -> float:
        rate = self.base(progress_remaining) if callable(self.base) else float(self.base)
        step = round((1.0 - progress_remaining) * self.total)  # SB3's step count, an integer
        if step < self.start:
            return rate
        return rate * min(1.0, (step - self.start) / self.ramp)


def steps_option(hyperparams: Mapping[str, Any], key: str) -> int:
    """A non-negative step count of a block (``critic_warmup``, ``lr_warmup``); 0 if unset."""
    value = hyperparams.get(key)
    if value is None:
        return 0
    try:
        steps = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{key} must be a number of steps >= 0, got {value!r}") from None
    if not (math.isfinite(steps) and steps >= 0):
        raise ValueError(f"{key} must be a number of steps >= 0, got {value!r}")
    return int(steps)


def bool_option(hyperparams: Mapping[str, Any], key: str, default: bool) -> bool:
    """A true/false option of a block (``init_statistics``); ``default`` if unset."""
    value = hyperparams.get(key)
    if value is None:
        return default
    if not isinstance(value, bool):
        raise ValueError(f"{key} must be true or false, got {value!r}")
    return value


def whole_number(name: str, value: Any, low: int, high: int, unit: str = "") -> int:
    """``value`` as an int in [low, high]; 2e5 and "2e5" (YAML reads 2e5 as text) pass, True,
    2.5, NaN and inf do not. ValueError naming ``name`` otherwise."""
    number = float("nan")
    if not isinstance(value, bool):
        try:
            number = float(value)
        except (TypeError, ValueError, OverflowError):
            pass
    if not (math.isfinite(number) and number.is_integer() and low <= number <= high):
        span = f"[{low}, {STEPS_TEXT if high == MAX_STEPS else high}]"
        raise ValueError(f"{name} must be a whole number{unit} in {span}, got {value!r}")
    return int(number)


def step_count(name: str, value: Any) -> int:
    """A number of steps in [1, MAX_STEPS] (:func:`whole_number`)."""
    return whole_number(name, value, 1, MAX_STEPS, " of steps")


def ppo_arguments(hyperparams: Mapping[str, Any]) -> dict[str, Any]:
    """Constructor arguments of ``PPO`` from a merged block (schedules and kwargs parsed)."""
    out = {key: value for key, value in hyperparams.items() if key not in RUN_KEYS + ("env_id",)}
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in out:
            out[key] = parse_schedule(out[key])
    if "policy_kwargs" in out:
        out["policy_kwargs"] = parse_policy_kwargs(out["policy_kwargs"])
    return out


# ---- checks -----------------------------------------------------------------------------------


def check_hyperparams(hyperparams: Mapping[str, Any], env_id: str, new_run: bool = True) -> None:
    """Check a merged block as far as it can be without training: ValueError naming the key.

    The step counts and options of the run (``n_timesteps``, ``n_envs``, ``critic_warmup``,
    ``lr_warmup``, ``init_statistics``), ``normalize``, the schedules and ``policy_kwargs``,
    that every other key is an argument of SB3's ``PPO``; for a new run also ``policy``, the
    ``imitate`` options, ``init_from`` (FileNotFoundError without its ``model.zip``) and
    ``env_kwargs`` / ``train_env_kwargs`` (the task is made with each).
    """
    hp = hyperparams
    if not isinstance(hp, Mapping):
        raise ValueError(f"a hyperparameter block must be a mapping, got {hp!r}")
    if hp.get("n_timesteps") is not None:
        step_count("n_timesteps", hp["n_timesteps"])
    whole_number("n_envs", hp.get("n_envs", 16), 1, 100_000)
    steps_option(hp, "critic_warmup")
    steps_option(hp, "lr_warmup")
    bool_option(hp, "init_statistics", True)
    normalize = _check_values(hp)
    _check_keys(hp)
    if new_run:
        _check_new_run(hp, env_id, normalize)


def _parsed(hp: Mapping[str, Any], key: str, parser: Callable[[Any], Any]) -> Any:
    """``parser`` of the block's ``key``; its error as a ValueError that names the key."""
    try:
        return parser(hp.get(key))
    except (SyntaxError, NameError, TypeError, AttributeError, ValueError) as error:
        text = str(error)
        raise ValueError(text if key in text else f"{key} {hp.get(key)!r}: {text}") from None


def _check_values(hp: Mapping[str, Any]) -> dict[str, Any] | None:
    """``normalize`` (its keys VecNormalize's), the schedules, ``policy_kwargs`` and the two
    env keyword mappings; returns the parsed ``normalize``."""
    from stable_baselines3.common.vec_env import VecNormalize

    normalize = _parsed(hp, "normalize", parse_normalize)
    if normalize is not None:
        accepted = set(inspect.signature(VecNormalize.__init__).parameters) - {"self", "venv"}
        unknown = sorted(set(normalize) - accepted)
        if unknown:
            raise ValueError(
                f"normalize: unknown keys {unknown}; VecNormalize takes {sorted(accepted)}"
            )
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if hp.get(key) is not None:
            _parsed(hp, key, parse_schedule)
    if "policy_kwargs" in hp:
        _parsed(hp, "policy_kwargs", parse_policy_kwargs)
    resolve_wrapper(hp.get("env_wrapper"))
    for key in ("env_kwargs", "train_env_kwargs"):
        if hp.get(key) is not None and not isinstance(hp[key], Mapping):
            raise ValueError(f"{key} must be a mapping of keyword arguments, got {hp[key]!r}")
    return normalize


def _check_keys(hp: Mapping[str, Any]) -> None:
    """Every key is a run key or an argument of SB3's ``PPO``."""
    from stable_baselines3 import PPO

    accepted = set(inspect.signature(PPO.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(hp) - set(RUN_KEYS) - {"env_id"} - accepted)
    if unknown:
        raise ValueError(
            f"unknown hyperparameters {unknown}: neither arguments of PPO nor run keys "
            f"({', '.join(RUN_KEYS)})"
        )


def _check_new_run(hp: Mapping[str, Any], env_id: str, normalize: dict[str, Any] | None) -> None:
    """What only a new run uses: ``policy``, ``imitate``, ``init_from`` and the env kwargs."""
    from stable_baselines3 import PPO

    policy = hp.get("policy", "MlpPolicy")
    resolved = resolve_policy(policy)
    if isinstance(resolved, str) and resolved not in PPO.policy_aliases:
        raise ValueError(
            f"policy {policy!r} is neither one of {sorted(PPO.policy_aliases)} nor a dotted "
            "path to a policy class"
        )
    imitation = imitation_options(hp, env_id)
    if imitation is not None and normalize is not None and normalize.get("norm_obs", True):
        raise ValueError("imitate needs normalize with norm_obs False (or no normalize)")
    if hp.get("init_from"):
        folder = source_folder(hp["init_from"])
        if not (folder / MODEL_FILE).is_file():
            raise FileNotFoundError(f"init_from {hp['init_from']}: no {MODEL_FILE} in {folder}")
    env_kwargs = dict(hp.get("env_kwargs") or {})
    _check_env_kwargs(env_id, env_kwargs, {**env_kwargs, **(hp.get("train_env_kwargs") or {})})


def _check_env_kwargs(env_id: str, env_kwargs: Mapping, train_env_kwargs: Mapping) -> None:
    """Make the task with each set of arguments once (a misspelt keyword, a bad value)."""
    import gymnasium as gym

    for key, kwargs in (("env_kwargs", env_kwargs), ("train_env_kwargs", train_env_kwargs)):
        try:
            gym.make(env_id, **kwargs).close()
        except (TypeError, ValueError) as error:
            raise ValueError(f"{key} {dict(kwargs)} do not make {env_id}: {error}") from None
