"""PPO training of the suite's tasks: hyperparameters, run folders, callbacks, evaluation.

A run folder (``scripts/train.py --out DIR``) holds::

    model.zip            the final PPO model (SB3 zip; a pickle: load only trusted files)
    vecnormalize.pkl     its VecNormalize statistics (obs and/or reward running moments)
    config.yml           env id, preset, seed, total steps and the hyperparameters as written
    command.txt          the command line; git_revision.txt: ``git describe``-like revision
    curve.csv            periodic deterministic evaluation: steps, jerk_ratio, endpoint_error,
                         success, return, ... (medians of the episodes; success, return: means)
    imitation.json       with ``imitate``: the behaviour cloning before PPO (teacher, samples,
                         final loss, the commands' variance, wall time)
    training.json        steps done, wall time, steps per second, finished or interrupted,
                         and the machine (CPU, cores, torch's kernel set and threads, versions)
    evaluation.json      the benchmark bars on held-out episodes (:func:`evaluate_bars`)
    checkpoints/step_N/  model.zip + vecnormalize.pkl every ``checkpoint_freq`` steps (and on
                         Ctrl-C / SIGTERM), each a loadable run folder for ``agents.make``
    tb/                  TensorBoard logs (``eval/*`` holds the task's own metrics)

Every file is written atomically (temp file in the same folder + ``os.replace``), so a run
stopped at any moment leaves only complete files. :func:`train` checks everything first
(:func:`prepare_run`: nothing written on a refusal), never trains into a folder that holds
files unless it resumes that run or replaces it (``force``), creates a new run's folder when
training starts and removes it again if the run stops before it saves a model
(:func:`execute`). Hyperparameters come from
``hyperparams/ppo.yml`` in the rl-baselines3-zoo format (one block per env id, zoo keys only: a
``default`` block merged under each, YAML anchors, ``normalize``, ``policy_kwargs`` as a
``dict(...)`` string, schedules as ``lin_<value>``, ``env_kwargs``: arguments that define the
task, passed to the training env, the evaluations and recorded for the agent), with the
project's options from ``hyperparams/recipes.yml`` merged over them (:func:`load_hyperparams`):
warm starts, critic warm-up, behaviour cloning, presets, and ``train_env_kwargs`` (reward
weights and the like, passed to the training env only: the task and its metrics stay the
registered ones).
"""

from __future__ import annotations

import contextlib
import copy
import csv
import dataclasses
import functools
import io
import json
import math
import os
import pickle
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

#: Where the shipped files are read and outputs written. In a checkout (an editable install
#: included), the repository root ``agents/..`` holds ``hyperparams/`` and ``models/``, and the
#: benchmark's ``results/`` go there. An installed wheel carries ``hyperparams/`` and
#: ``models/`` as package data under ``agents/_data/`` and writes ``results/`` in the current
#: folder. Training runs go to ``runs/`` in the current folder (``runs_dir``), so a relative
#: ``--model runs/...`` names the run just written.
ROOT = Path(__file__).resolve().parent.parent
INSTALLED = (Path(__file__).resolve().parent / "_data").is_dir()
DATA_ROOT = Path(__file__).resolve().parent / "_data" if INSTALLED else ROOT
OUTPUT_ROOT = Path() if INSTALLED else ROOT
HYPERPARAMS_PATH = DATA_ROOT / "hyperparams" / "ppo.yml"
MODELS_DIR = DATA_ROOT / "models"


def runs_dir() -> Path:
    """The default parent of run folders: ``runs/`` in the current folder."""
    return Path.cwd() / "runs"


#: Seed of the periodic evaluation during training (its episodes are fixed across evaluations).
TRAINING_EVAL_SEED = 10_000
#: Seed of the held-out benchmark episodes of :func:`evaluate_bars` (never seen in training,
#: whose copies draw from seeds ``seed .. seed + n_envs - 1`` and their successors).
BENCHMARK_SEED = 1_000_000

#: Keys of a hyperparameter block that configure the run rather than the PPO constructor.
RUN_KEYS = (
    "policy",
    "n_timesteps",
    "n_envs",
    "normalize",
    "env_kwargs",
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

#: The largest step count a run takes (``n_timesteps``, ``--timesteps``, the frequencies).
MAX_STEPS = 10**12
STEPS_TEXT = "1e12"  # MAX_STEPS as messages write it
#: Seeds are integers in [0, MAX_SEED]: numpy's legacy seeding (SB3's ``set_random_seed``)
#: takes seeds below 2**32, and a run's copies use ``seed .. seed + n_envs - 1``.
MAX_SEED = 2**31 - 1
#: The most episodes of a periodic evaluation (the point-mass tasks run them as one batch).
MAX_EVAL_EPISODES = 10_000

MODEL_FILE = "model.zip"
STATS_FILE = "vecnormalize.pkl"
IMITATION_FILE = "imitation.json"
CONFIG_FILE = "config.yml"
CURVE_FILE = "curve.csv"
CURVE_COLUMNS = (
    "steps",
    "jerk_ratio",
    "endpoint_error",
    "success",
    "return",
    "endpoint_error_rel",
    "terminal_speed_rel",
    "peak_speed_ratio",
    "wall_time",
)


# ---- files ------------------------------------------------------------------------------------


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temp file in the same folder and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: str | os.PathLike, value: Any) -> None:
    atomic_write_text(path, json.dumps(value, indent=2, sort_keys=False, default=_jsonable) + "\n")


def creatable_problem(path: str | os.PathLike) -> str | None:
    """Why ``path`` (a file or folder to write) could not be created, or None; creates nothing.

    Its nearest existing ancestor (its parent, if it exists) must be a folder this process may
    write into.
    """
    path = Path(path).absolute()
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"{ancestor} is not a folder"
    if not os.access(ancestor, os.W_OK | os.X_OK):
        return f"cannot write to {ancestor} (permission denied)"
    return None


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def git_revision() -> str:
    """``<commit>`` of the repository, ``+dirty`` when the working tree has changes."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


def machine_info() -> dict[str, Any]:
    """What a run's timing and its bits depend on: the CPU, torch's kernels and the versions.

    The same seed gives the same policy on one machine; another CPU (another SIMD kernel set)
    gives other float rounding and, after enough updates, another, similar policy; and the
    wall time differs by the machine's speed (docs/training.md, "Results").
    """
    import platform

    import gymnasium
    import mujoco
    import stable_baselines3
    import torch

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as file:
            cpu = next(
                (line.split(":", 1)[1].strip() for line in file if line.startswith("model name")),
                cpu,
            )
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_threads": torch.get_num_threads(),
        "python": platform.python_version(),
        "torch": torch.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "gymnasium": gymnasium.__version__,
        "mujoco": mujoco.__version__,
        "numpy": np.__version__,
    }


# ---- hyperparameters --------------------------------------------------------------------------


def env_name(env_id: str) -> str:
    """``MinJerk/PointReach1D-v0`` -> ``PointReach1D-v0`` (the models/ folder name)."""
    return env_id.split("/")[-1]


#: The project's own training options (warm starts, stages, training-only reward weights,
#: behaviour cloning, presets), merged over the blocks of HYPERPARAMS_PATH by
#: :func:`load_hyperparams`. rl-baselines3-zoo reads HYPERPARAMS_PATH alone.
RECIPES_PATH = HYPERPARAMS_PATH.with_name("recipes.yml")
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
    if preset in table:
        if "base" in recipe:
            raise ValueError(
                f"base of {preset!r} in {recipes_path}: only a preset that is not a block of "
                f"{path} has a base"
            )
        merged.update(_block(table, preset, path))
    else:
        base = recipe.pop("base", recipe.get("env_id"))
        if base is None:
            raise ValueError(f"preset {preset!r} in {recipes_path} needs an env_id (or a base)")
        if base not in table:
            raise ValueError(
                f"base {base!r} of preset {preset!r} in {recipes_path} is not a block of {path}"
            )
        merged.update(_block(table, base, path))
    merged.update(recipe)
    return copy.deepcopy(merged)


def presets(
    path: str | os.PathLike = HYPERPARAMS_PATH, recipes_path: str | os.PathLike | None = None
) -> list[str]:
    """The names :func:`load_hyperparams` accepts: the blocks of ``path`` and of its recipes."""
    table = _read_blocks(path)
    _, recipes = _recipes_of(path, recipes_path)
    names = [key for key in table if key != "default"]
    return names + [key for key in recipes if key not in table and key != "default"]


def parse_schedule(value: Any) -> float | Callable[[float], float]:
    """``"lin_3e-4"`` -> a linear schedule 3e-4 * progress_remaining (zoo); numbers as is."""
    if isinstance(value, str):
        if value.startswith("lin_"):
            initial = float(value[4:])

            def schedule(progress_remaining: float) -> float:
                return progress_remaining * initial

            schedule.__qualname__ = f"linear_schedule({initial})"
            return schedule
        return float(value)
    return value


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


def _steps_option(hyperparams: Mapping[str, Any], key: str) -> int:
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


def _bool_option(hyperparams: Mapping[str, Any], key: str, default: bool) -> bool:
    """A true/false option of a block (``init_statistics``); ``default`` if unset."""
    value = hyperparams.get(key)
    if value is None:
        return default
    if not isinstance(value, bool):
        raise ValueError(f"{key} must be true or false, got {value!r}")
    return value


def parse_policy_kwargs(value: Any) -> dict[str, Any]:
    """Zoo's ``policy_kwargs``: a dict, or a ``"dict(...)"`` string evaluated with ``nn``.

    The string comes from the project's own YAML file (trusted), as in rl-baselines3-zoo.
    """
    if value is None:
        return {}
    if isinstance(value, str):
        import torch as th
        from torch import nn

        value = eval(value, {"__builtins__": {}}, {"dict": dict, "nn": nn, "th": th})
    if not isinstance(value, Mapping):
        raise ValueError(f"policy_kwargs must be a dict or a 'dict(...)' string, got {value!r}")
    value = dict(value)
    activation = value.get("activation_fn")
    if isinstance(activation, str):
        from torch import nn

        value["activation_fn"] = getattr(nn, activation.split(".")[-1])
    return value


def resolve_policy(value: Any) -> Any:
    """Zoo's ``policy``: an SB3 name (``MlpPolicy``) or a dotted path to a policy class
    (``agents.policies.AxisSharedPolicy``), imported here."""
    if not isinstance(value, str) or "." not in value:
        return value
    import importlib

    module_name, _, class_name = value.rpartition(".")
    try:
        return getattr(importlib.import_module(module_name), class_name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"policy {value!r} is not an importable class: {error}") from None


def parse_normalize(value: Any) -> dict[str, Any] | None:
    """Zoo's ``normalize``: False/None (off), True (obs and reward) or a dict / dict string."""
    if value in (None, False):
        return None
    if value is True:
        return {}
    if isinstance(value, str):
        value = eval(value, {"__builtins__": {}}, {"dict": dict})
    if not isinstance(value, Mapping):
        raise ValueError(f"normalize must be a bool or a dict, got {value!r}")
    return dict(value)


def ppo_arguments(hyperparams: Mapping[str, Any]) -> dict[str, Any]:
    """Constructor arguments of ``PPO`` from a merged block (schedules and kwargs parsed)."""
    out = {key: value for key, value in hyperparams.items() if key not in RUN_KEYS + ("env_id",)}
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in out:
            out[key] = parse_schedule(out[key])
    if "policy_kwargs" in out:
        out["policy_kwargs"] = parse_policy_kwargs(out["policy_kwargs"])
    return out


# ---- environments -----------------------------------------------------------------------------


def env_ids() -> tuple[str, ...]:
    import envs

    return tuple(envs.ENV_IDS)


def has_native_vector_env(env_id: str) -> bool:
    import gymnasium as gym

    import envs  # noqa: F401

    return gym.spec(env_id).vector_entry_point is not None


def make_vec_env(
    env_id: str, num_envs: int, seed: int | None = None, env_kwargs: Mapping | None = None
):
    """An SB3 VecEnv of the task: the native batched env if it has one, else a DummyVecEnv
    (``agents.vec_env.InfoDummyVecEnv``: SB3's, without the deep copy of every step's infos).

    Copy i is seeded with ``seed + i`` either way (the same episodes as ``gym.make(env_id)``
    reset with that seed). Episodes carry ``info["episode"]`` (return, length).
    """
    import envs  # noqa: F401

    if has_native_vector_env(env_id):
        from agents.vec_env import make_sb3_vec_env

        return make_sb3_vec_env(env_id, num_envs, seed=seed, env_kwargs=dict(env_kwargs or {}))
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env

    from agents.vec_env import InfoDummyVecEnv

    # SB3 asks for render_mode="rgb_array" unless told otherwise; training never renders, and
    # an env without rendering (the point mass) refuses that mode.
    kwargs = {"render_mode": None, **dict(env_kwargs or {})}
    return sb3_make_vec_env(
        env_id, n_envs=num_envs, seed=seed, env_kwargs=kwargs, vec_env_cls=InfoDummyVecEnv
    )


# ---- evaluation -------------------------------------------------------------------------------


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
            venv.seed(seed + offset)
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
            records.extend(got[i] for i in range(want))
    finally:
        if owned:
            venv.close()
    return records


def baseline_records(
    name: str, env_id: str, episodes: int, seed: int, env_kwargs: Mapping | None = None
) -> list[dict[str, float]]:
    """:func:`run_episodes` of baseline agent ``name`` on ``env_id`` made with ``env_kwargs``."""
    import gymnasium as gym

    import agents

    probe = gym.make(env_id, **(env_kwargs or {}))
    try:
        agent = agents.make(name, probe)
    finally:
        probe.close()
    return run_episodes(agent, env_id, episodes, seed, env_kwargs)


def cost_ratio_name(records: Sequence[Mapping[str, float]]) -> str:
    """The episode's cost ratio metric: ``jerk_ratio`` (order 3), ``snap_ratio``, ..."""
    for name in ("jerk_ratio", "acceleration_ratio", "snap_ratio", "crackle_ratio", "pop_ratio"):
        if name in records[0]:
            return name
    raise KeyError(f"no *_ratio cost metric in {sorted(records[0])}")


def summarise(records: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Medians (and means) of the metrics the bars and curves use."""
    ratio = cost_ratio_name(records)
    column = lambda key: np.array([r[key] for r in records], dtype=np.float64)  # noqa: E731
    amplitude = column("amplitude")
    error = column("endpoint_error")
    terminal = column("terminal_speed")
    peak = column("peak_speed")
    out = {
        "episodes": len(records),
        "cost_ratio_name": ratio,
        ratio: float(np.median(column(ratio))),
        f"{ratio}_mean": float(np.mean(column(ratio))),
        "endpoint_error": float(np.median(error)),
        "endpoint_error_mean": float(np.mean(error)),
        "endpoint_error_rel": float(np.median(error / amplitude)),
        "terminal_speed": float(np.median(terminal)),
        "terminal_speed_rel": float(np.median(terminal / np.maximum(peak, 1e-12))),
        "success": float(np.mean(column("success"))),
        "return": float(np.mean(column("return"))),
        "peak_speed_ratio": float(np.median(column("peak_speed_ratio"))),
        "peak_speed_ratio_mean": float(np.mean(column("peak_speed_ratio"))),
    }
    if ratio != "jerk_ratio":
        out["jerk_ratio"] = out[ratio]  # the curve's generic cost column
    return out


#: Bars of the benchmark (issue "PPO training pipeline"), by task family.
POINT_NOMINAL = ("PointReach1D-v0", "PointReach2D-v0", "PointReach3D-v0")
POINT_VARIANTS = ("PointReach2D-TargetJump-v0", "PointReach2D-Perturbed-v0")


def bars_for(name: str, summary: Mapping[str, float]) -> dict[str, dict[str, Any]]:
    """Each bar of task ``name`` (folder name, variants like ``-order2`` use their base);
    ``{}`` for a name without bars (the point-mass stage-1 presets, a user's task)."""

    def bar(value: float, limit: float, above: bool = False) -> dict[str, Any]:
        ok = value >= limit if above else value <= limit
        return {
            "value": value,
            "limit": limit,
            "pass": bool(ok),
            "at_least" if above else "at_most": limit,
        }

    base = name
    if name.startswith("PointReach1D-v0-order"):
        return {"endpoint_error_rel": bar(summary["endpoint_error_rel"], 0.01)}
    if base in POINT_NOMINAL:
        return {
            "endpoint_error_rel": bar(summary["endpoint_error_rel"], 0.01),
            "terminal_speed_rel": bar(summary["terminal_speed_rel"], 0.05),
            "success": bar(summary["success"], 0.95, above=True),
            "jerk_ratio": bar(summary["jerk_ratio"], 1.10),
        }
    if base in POINT_VARIANTS:
        return {"success": bar(summary["success"], 0.90, above=True)}
    if base.startswith("ArmReach"):
        out = {
            "endpoint_error_m": bar(summary["endpoint_error"], 0.005),
            "success": bar(summary["success"], 0.90, above=True),
        }
        out["jerk_ratio"] = bar(summary["jerk_ratio"], 1.5)
        return out
    return {}


def evaluate_bars(
    model_dir: str | os.PathLike,
    episodes: int = 100,
    seed: int = BENCHMARK_SEED,
    write: bool = True,
    compare_feedback: bool | None = None,
) -> dict[str, Any]:
    """The benchmark numbers of a run folder on ``episodes`` held-out seeded episodes.

    Deterministic policy; episodes j = 0..episodes-1 use seed ``seed + j``. For the variants
    (target jump, perturbation) the ``feedback`` agent runs on the same episodes and the jerk
    cost is reported as the median per-episode ratio PPO / feedback. ``bars`` holds the bars
    of the run's task (:func:`bars_for`: the preset's name, else the env id), each with its
    value, limit and ``pass``; ``all_bars_pass`` is whether every one passes, and null when the
    task has no bar (``bars`` is then ``{}``: nothing was tested). Writes ``evaluation.json``
    in ``model_dir`` when ``write``.
    """
    from agents.ppo import PPOAgent

    model_dir = Path(model_dir)
    agent = PPOAgent.load(model_dir)
    env_id, env_kwargs = agent.env_id, agent.env_kwargs
    records = run_episodes(agent, env_id, episodes, seed, env_kwargs)
    summary = summarise(records)
    config_path = model_dir / CONFIG_FILE
    preset = yaml.safe_load(config_path.read_text()).get("preset") if config_path.exists() else None
    name = env_name(preset or env_id)
    result: dict[str, Any] = {
        "env": env_id,
        "env_kwargs": dict(env_kwargs),
        "agent": "ppo",
        "model": str(model_dir),
        "seed": seed,
        "episodes_count": episodes,
        "summary": summary,
    }
    if compare_feedback is None:
        compare_feedback = "TargetJump" in env_id or "Perturbed" in env_id
    if compare_feedback:
        reference = baseline_records("feedback", env_id, episodes, seed, env_kwargs)
        ratio = cost_ratio_name(records)
        cost = ratio.replace("_ratio", "_cost")
        per_episode = np.array([r[cost] / f[cost] for r, f in zip(records, reference)])
        fsum = summarise(reference)
        result["feedback"] = {
            "summary": fsum,
            "jerk_cost_ratio_to_feedback_median": float(np.median(per_episode)),
            "jerk_cost_ratio_to_feedback_of_means": float(
                np.mean([r[cost] for r in records]) / np.mean([f[cost] for f in reference])
            ),
        }
    result["bars"] = bars_for(name, summary)
    # no bar, no verdict: a task without bars (a stage, a user's task) claims no pass
    bars = result["bars"].values()
    result["all_bars_pass"] = all(b["pass"] for b in bars) if result["bars"] else None
    training = model_dir / "training.json"
    if training.exists():
        result["training"] = json.loads(training.read_text())
    if write:
        atomic_write_json(model_dir / "evaluation.json", result)
    return result


def summarise_seeds(model_dirs: Sequence[str | os.PathLike], episodes: int = 100) -> dict:
    """Mean and 95% interval (t, n-1 dof) of the bar metrics over several training seeds."""
    from statistics import mean, stdev

    t975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571}
    rows = []
    for model_dir in model_dirs:
        path = Path(model_dir) / "evaluation.json"
        result = (
            json.loads(path.read_text()) if path.exists() else evaluate_bars(model_dir, episodes)
        )
        row = dict(result["summary"])
        if "feedback" in result:
            row["jerk_cost_ratio_to_feedback_median"] = result["feedback"][
                "jerk_cost_ratio_to_feedback_median"
            ]
        row["steps"] = result.get("training", {}).get("steps")
        row["wall_time_s"] = result.get("training", {}).get("wall_time_s")
        rows.append(row)
    out: dict[str, Any] = {"runs": [str(d) for d in model_dirs], "metrics": {}}
    for key, value in rows[0].items():
        if not isinstance(value, (int, float)) or value is None:
            continue
        values = [float(r[key]) for r in rows if isinstance(r.get(key), (int, float))]
        m = mean(values)
        half = (
            t975.get(len(values) - 1, 1.96) * stdev(values) / math.sqrt(len(values))
            if len(values) > 1
            else float("nan")
        )
        out["metrics"][key] = {"mean": m, "ci95": half, "values": values}
    return out


# ---- callbacks --------------------------------------------------------------------------------


def _callbacks():
    from stable_baselines3.common.callbacks import BaseCallback

    class MetricsEvalCallback(BaseCallback):
        """Deterministic evaluation every ``eval_freq`` steps: TensorBoard ``eval/*`` + CSV."""

        def __init__(self, run: TrainingRun, eval_freq: int, episodes: int):
            super().__init__()
            self.run, self.eval_freq, self.episodes = run, eval_freq, episodes
            self.next_eval = 0
            self._venv = None

        def _on_training_start(self) -> None:
            done = self.model.num_timesteps
            self.next_eval = (done // self.eval_freq) * self.eval_freq
            if done > 0:
                self.next_eval += self.eval_freq

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_eval:
                self.next_eval += self.eval_freq
                self.evaluate()
            return True

        def evaluate(self) -> dict[str, float]:
            from agents.ppo import PPOAgent

            run = self.run
            if self._venv is None:
                copies = (
                    self.episodes if has_native_vector_env(run.env_id) else min(self.episodes, 8)
                )
                self._venv = make_vec_env(run.env_id, copies, env_kwargs=run.env_kwargs)
            agent = PPOAgent(self.model, run.normalizer(), run.env_id, run.env_kwargs)
            records = run_episodes(
                agent, run.env_id, self.episodes, TRAINING_EVAL_SEED, venv=self._venv
            )
            summary = summarise(records)
            for key in CURVE_COLUMNS[1:-1]:
                self.logger.record(f"eval/{key}", summary[key])
            ratio = summary["cost_ratio_name"]
            self.logger.record(f"eval/{ratio}", summary[ratio])
            self.logger.dump(self.num_timesteps)
            row = {"steps": self.num_timesteps, **summary, "wall_time": run.wall_time()}
            run.append_curve(row)
            return summary

        def _on_training_end(self) -> None:
            if self._venv is not None:
                self._venv.close()
                self._venv = None

    class CheckpointCallback(BaseCallback):
        """Model + VecNormalize statistics every ``freq`` steps (atomic), keeping the last few."""

        def __init__(self, run: TrainingRun, freq: int):
            super().__init__()
            self.run, self.freq = run, freq
            self.next_save = 0

        def _on_training_start(self) -> None:
            self.next_save = (self.model.num_timesteps // self.freq + 1) * self.freq

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_save:
                self.next_save += self.freq
                self.run.save_checkpoint()
            return True

    class CriticWarmupCallback(BaseCallback):
        """Only the value function learns until ``until`` steps (a warm-started actor is kept
        while the fresh critic catches up); SB3 skips parameters without gradients."""

        def __init__(self, until: int):
            super().__init__()
            self.until = int(until)

        def _set(self) -> None:
            train_actor = self.model.num_timesteps >= self.until
            for name, parameter in self.model.policy.named_parameters():
                if name == "log_std" or name.startswith(ACTOR_PARAMETER_PREFIXES):
                    parameter.requires_grad_(train_actor)

        def _on_training_start(self) -> None:
            self._set()

        def _on_rollout_end(self) -> None:
            self._set()

        def _on_step(self) -> bool:
            return True

    class StopOnRequestCallback(BaseCallback):
        """Ends training at the next step once ``stop`` (a ``_StopRequest``) is requested."""

        def __init__(self, stop: _StopRequest):
            super().__init__()
            self.stop = stop

        def _on_step(self) -> bool:
            return not self.stop.requested

    return MetricsEvalCallback, CheckpointCallback, CriticWarmupCallback, StopOnRequestCallback


class _StopRequest:
    """A stop asked for by a signal: the first sets ``requested`` (``StopOnRequestCallback`` then
    ends SB3's ``learn`` at the next step), a second raises ``KeyboardInterrupt``."""

    def __init__(self) -> None:
        self.requested = False

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        # os.write, not print: the signal may come while the program writes to stderr (the
        # progress bar), and a buffered stream refuses a reentrant write
        os.write(2, b"stopping at the next step (again to stop now)\n")

    @contextlib.contextmanager
    def handling(self, *signums: int):
        """Install the handler for ``signums`` (main thread only; elsewhere a no-op)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        previous = {signum: signal.getsignal(signum) for signum in signums}
        for signum in signums:
            signal.signal(signum, self._handle)
        try:
            yield
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)


#: Parameters of the actor (the mean action and its noise) in SB3's and this project's policies.
ACTOR_PARAMETER_PREFIXES = ("mlp_extractor.actor.", "mlp_extractor.policy_net.", "action_net.")


# ---- a training run ---------------------------------------------------------------------------


class TrainingRun:
    """One PPO run in a folder: build or resume, learn, checkpoint, save, evaluate."""

    def __init__(
        self,
        out: Path,
        env_id: str,
        preset: str,
        seed: int,
        hyperparams: dict[str, Any],
        total_timesteps: int,
    ):
        self.out = Path(out)
        self.env_id = env_id
        self.preset = preset
        self.seed = seed
        self.hyperparams = hyperparams
        self.total_timesteps = int(total_timesteps)
        self.env_kwargs = dict(hyperparams.get("env_kwargs") or {})
        self.train_env_kwargs = {**self.env_kwargs, **(hyperparams.get("train_env_kwargs") or {})}
        self.run_options: dict[str, int] = {}
        self.model = None
        self.venv = None
        self.critic_warmup = 0  # steps (build() reads the block's critic_warmup)
        self._wall_before = 0.0  # wall time of earlier sessions of a resumed run
        self._t0 = time.time()
        #: True once the folder holds a model (a checkpoint or the final one): from then on it
        #: is a run that ``--resume`` continues; ``on_first_save`` is called at that moment
        self.saved = False
        self.on_first_save: Callable[[], None] | None = None

    @functools.cached_property
    def machine(self) -> dict[str, Any]:
        """``machine_info()``, read once, after ``build`` has set torch's threads."""
        return machine_info()

    # -- folder ----------------------------------------------------------------------------------

    def config(self) -> dict[str, Any]:
        return {
            "env_id": self.env_id,
            "preset": self.preset,
            "seed": self.seed,
            "n_timesteps": self.total_timesteps,
            "env_kwargs": self.env_kwargs,
            "hyperparams": self.hyperparams,
            "run": self.run_options,
        }

    def write_metadata(self, argv: Sequence[str]) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.out / CONFIG_FILE, yaml.safe_dump(self.config(), sort_keys=False))
        line = shlex.join([sys.executable, *argv])
        history = self.out / "command.txt"
        previous = history.read_text() if history.exists() else ""
        atomic_write_text(history, previous + line + "\n")
        atomic_write_text(self.out / "git_revision.txt", git_revision() + "\n")

    def wall_time(self) -> float:
        return self._wall_before + time.time() - self._t0

    def normalizer(self):
        from stable_baselines3.common.vec_env import VecNormalize

        return self.venv if isinstance(self.venv, VecNormalize) else None

    def append_curve(self, row: Mapping[str, Any]) -> None:
        path = self.out / CURVE_FILE
        rows = read_curve(path)
        rows = [r for r in rows if int(float(r["steps"])) < int(row["steps"])]
        rows.append({key: row.get(key, "") for key in CURVE_COLUMNS})
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=CURVE_COLUMNS, lineterminator="\n")
        writer.writeheader()
        for r in rows:
            writer.writerow(
                {k: (f"{float(v):.6g}" if k != "steps" and v != "" else v) for k, v in r.items()}
            )
        atomic_write_text(path, buffer.getvalue())

    def _model_bytes(self) -> bytes:
        buffer = io.BytesIO()
        self.model.save(buffer)
        return buffer.getvalue()

    def _stats_bytes(self) -> bytes | None:
        normalizer = self.normalizer()
        return None if normalizer is None else pickle.dumps(normalizer)

    def save_model(self, folder: Path) -> None:
        """model.zip (+ vecnormalize.pkl) into ``folder`` atomically, each file."""
        stats = self._stats_bytes()
        if stats is not None:
            atomic_write_bytes(folder / STATS_FILE, stats)
        atomic_write_bytes(folder / MODEL_FILE, self._model_bytes())

    def save_checkpoint(self, keep: int = 2) -> Path:
        """checkpoints/step_N/ (model, statistics, config) created in one rename."""
        steps = self.model.num_timesteps
        root = self.out / "checkpoints"
        final = root / f"step_{steps:010d}"
        tmp = root / f".tmp_step_{steps:010d}_{os.getpid()}"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        self.save_model(tmp)
        shutil.copy2(self.out / CONFIG_FILE, tmp / CONFIG_FILE)
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
        for old in sorted(root.glob("step_*"))[:-keep]:
            shutil.rmtree(old, ignore_errors=True)
        self.write_training_json(finished=False)
        self._mark_saved()
        return final

    def _mark_saved(self) -> None:
        if not self.saved:
            self.saved = True
            if self.on_first_save is not None:
                self.on_first_save()

    def write_training_json(self, finished: bool, interrupted: bool = False) -> None:
        steps = int(self.model.num_timesteps)
        wall = self.wall_time()
        atomic_write_json(
            self.out / "training.json",
            {
                "env_id": self.env_id,
                "preset": self.preset,
                "seed": self.seed,
                "steps": steps,
                "n_timesteps": self.total_timesteps,
                "wall_time_s": round(wall, 1),
                "steps_per_second": round(steps / max(wall, 1e-9), 1),
                "finished": finished,
                "interrupted": interrupted,
                "git_revision": git_revision(),
                "machine": self.machine,
            },
        )

    # -- build -----------------------------------------------------------------------------------

    def build(self, resume_from: Path | None = None) -> None:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import VecNormalize

        torch.set_num_threads(1)
        hp = self.hyperparams
        # the run's own options, checked before anything is built
        self.critic_warmup = _steps_option(hp, "critic_warmup")
        copy_statistics = _bool_option(hp, "init_statistics", True)
        ramp = _steps_option(hp, "lr_warmup")
        imitation = imitation_options(hp, self.env_id) if resume_from is None else None
        normalize = parse_normalize(hp.get("normalize"))
        if imitation is not None and normalize is not None and normalize.get("norm_obs", True):
            # the clone is fitted on raw observations; running moments would move its inputs
            raise ValueError("imitate needs normalize with norm_obs False (or no normalize)")
        n_envs = int(hp.get("n_envs", 16))
        venv = make_vec_env(self.env_id, n_envs, seed=self.seed, env_kwargs=self.train_env_kwargs)
        arguments = ppo_arguments(hp)
        if ramp:
            arguments["learning_rate"] = WarmupSchedule(
                arguments.get("learning_rate", 3e-4), self.critic_warmup, ramp, self.total_timesteps
            )
        if resume_from is not None:
            stats = resume_from / STATS_FILE
            if stats.exists():
                venv = VecNormalize.load(str(stats), venv)
                venv.training = True
            self.venv = venv
            self.model = PPO.load(
                resume_from / MODEL_FILE,
                env=venv,
                device="cpu",
                tensorboard_log=str(self.out / "tb"),
                custom_objects={
                    k: arguments[k] for k in ("learning_rate", "clip_range") if k in arguments
                },
            )
            return
        if normalize is not None:
            normalize.setdefault("gamma", arguments.get("gamma", 0.99))
            venv = VecNormalize(venv, **normalize)
            if hp.get("init_from") and copy_statistics:
                warm_start_statistics(venv, hp["init_from"])
        self.venv = venv
        self.model = PPO(
            resolve_policy(hp.get("policy", "MlpPolicy")),
            venv,
            seed=self.seed,
            device="cpu",
            verbose=0,
            tensorboard_log=str(self.out / "tb"),
            **arguments,
        )
        if hp.get("init_from"):
            copied = warm_start(
                self.model.policy,
                hp["init_from"],
                action_scale_of(self.env_id, self.train_env_kwargs),
            )
            print(f"initialised {len(copied)} tensors from {hp['init_from']}", flush=True)
        if imitation is not None:
            self.imitate(imitation)

    def imitate(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """Behaviour cloning of the ``imitate`` agent before PPO (:func:`imitate`); the result
        goes to ``imitation.json``."""
        t0 = time.time()
        states, commands = imitation_data(
            self.env_id,
            self.train_env_kwargs,
            options["imitate"],
            options["imitate_episodes"],
            options["imitate_noise"],
            self.seed,
        )
        result = imitate(self.model.policy, states, commands, options["imitate_iterations"])
        result = {**options, **result, "wall_time_s": round(time.time() - t0, 1)}
        atomic_write_json(self.out / IMITATION_FILE, result)
        print(
            f"imitated {options['imitate']} on {result['samples']} samples: loss "
            f"{result['loss']:.3g} (command variance {result['command_variance']:.3g}) in "
            f"{result['wall_time_s']} s",
            flush=True,
        )
        return result

    # -- learn -----------------------------------------------------------------------------------

    def learn(
        self, eval_freq: int, eval_episodes: int, checkpoint_freq: int, progress_bar: bool
    ) -> bool:
        """Train to ``total_timesteps``; True if finished, False if interrupted (Ctrl-C/TERM)."""
        from stable_baselines3.common.callbacks import CallbackList

        eval_cb_cls, ckpt_cb_cls, warmup_cb_cls, stop_cb_cls = _callbacks()
        eval_cb = eval_cb_cls(self, eval_freq, eval_episodes)
        callback_list = [eval_cb, ckpt_cb_cls(self, checkpoint_freq)]
        if self.critic_warmup:  # parsed and checked in build()
            callback_list.append(warmup_cb_cls(self.critic_warmup))
        # Ctrl-C (SIGINT) or SIGTERM (kill, a scheduler's time limit) asks training to stop at
        # the next environment step, between updates, so the checkpoint never holds a
        # half-done update and no library is interrupted mid-call; a second signal stops at
        # once (KeyboardInterrupt wherever the program is).
        stop = _StopRequest()
        callback_list.append(stop_cb_cls(stop))
        callbacks = CallbackList(callback_list)
        remaining = self.total_timesteps - self.model.num_timesteps
        if remaining <= 0:  # train() refuses these: a run that has its steps is finished
            raise ValueError(
                f"nothing to learn: {self.model.num_timesteps} steps done of {self.total_timesteps}"
            )
        interrupted = False
        try:
            with stop.handling(signal.SIGINT, signal.SIGTERM):
                self.model.learn(
                    remaining,
                    callback=callbacks,
                    reset_num_timesteps=self.model.num_timesteps == 0,
                    tb_log_name="PPO",
                    progress_bar=progress_bar,
                )
        except KeyboardInterrupt:
            interrupted = True
        interrupted = interrupted or (
            stop.requested and self.model.num_timesteps < self.total_timesteps
        )
        if interrupted:
            path = self.save_checkpoint()
            self.write_training_json(finished=False, interrupted=True)
            print(
                f"interrupted at {self.model.num_timesteps} steps; wrote the checkpoint "
                f"{path.absolute()} (--resume {self.out.absolute()} continues the run)",
                flush=True,
            )
            return False
        # The last periodic evaluation ran before the last update: evaluate the final model.
        eval_cb.init_callback(self.model)
        eval_cb.evaluate()
        eval_cb._on_training_end()
        self.save_model(self.out)
        self.write_training_json(finished=True)
        self._mark_saved()
        return True


#: Seed of the first imitation episode (``imitate``): IMITATION_SEED + the training seed; the
#: later ones continue that env's generator. For training seeds in [0, 980000) neither the
#: periodic evaluation's episodes (TRAINING_EVAL_SEED) nor the held-out ones (BENCHMARK_SEED)
#: are among them.
IMITATION_SEED = 20_000
#: Defaults of the imitation options: episodes of the teacher, Adam iterations (full batch,
#: the rate decaying linearly to 0 from IMITATION_RATE) and the noise added to the teacher's
#: commands as they drive the env (so that the data holds states off its path).
IMITATION_DEFAULTS = {"imitate_episodes": 100, "imitate_iterations": 2000, "imitate_noise": 0.05}
IMITATION_RATE = 3e-3


def imitation_options(hyperparams: Mapping[str, Any], env_id: str) -> dict[str, Any] | None:
    """The block's ``imitate`` options, checked; None if the block does not imitate."""
    teacher = hyperparams.get("imitate")
    # None (YAML null) means unset, as for the other options
    extra = [k for k in IMITATION_DEFAULTS if hyperparams.get(k) is not None]
    if teacher is None:
        if extra:
            raise ValueError(f"{', '.join(extra)} need imitate (an agent name)")
        return None
    from agents.registry import agents_for
    from envs import _checks

    names = [n for n in agents_for(env_id) if n != "ppo"]
    if teacher not in names:
        raise ValueError(f"imitate must be one of {names} for {env_id}, got {teacher!r}")
    if hyperparams.get("init_from"):
        raise ValueError("imitate and init_from both initialise the policy: set one of them")
    options: dict[str, Any] = {"imitate": teacher}
    for key, most in (("imitate_episodes", 100_000), ("imitate_iterations", 1_000_000)):
        value = hyperparams.get(key)
        value = IMITATION_DEFAULTS[key] if value is None else value
        number = _number(value)
        if not (number.is_integer() and 1 <= number <= most):  # NaN and inf fail too
            raise ValueError(f"{key} must be a whole number in [1, {most}], got {value!r}")
        options[key] = int(number)
    noise = hyperparams.get("imitate_noise")
    noise = IMITATION_DEFAULTS["imitate_noise"] if noise is None else noise
    options["imitate_noise"] = _checks.probability("imitate_noise", noise)
    return options


def _number(value: Any) -> float:
    """A YAML count as a float (so that 2e3 and 2000 both pass); NaN for anything that is not a
    number (True, "3", None, [3])."""
    if isinstance(value, (bool, str)):
        return float("nan")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        return float("nan")


def imitation_data(
    env_id: str,
    env_kwargs: Mapping[str, Any] | None,
    teacher: str,
    episodes: int,
    noise: float,
    seed: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Drive the task with agent ``teacher`` (plus Gaussian ``noise`` on its commands) for
    ``episodes`` episodes; returns the observations it saw and its commands there (clipped to
    the action space), each (samples, size), float32. The observations are the env's own: a run
    that imitates does not normalise them (``norm_obs`` False)."""
    import gymnasium as gym

    from agents.registry import make

    env = gym.make(env_id, **dict(env_kwargs or {}))
    try:
        agent = make(teacher, env)
        space = env.action_space
        rng = np.random.default_rng(IMITATION_SEED + seed)
        states, commands = [], []
        obs, _ = env.reset(seed=IMITATION_SEED + seed)
        for _ in range(episodes):
            done = False
            while not done:
                command = np.clip(agent.predict(obs, deterministic=True)[0], space.low, space.high)
                states.append(obs)
                commands.append(command)
                action = np.clip(
                    command + noise * rng.normal(size=command.shape), space.low, space.high
                )
                obs, _, terminated, truncated, _ = env.step(action.astype(space.dtype))
                done = terminated or truncated
            obs, _ = env.reset()
    finally:
        env.close()
    return np.asarray(states, dtype=np.float32), np.asarray(commands, dtype=np.float32)


def imitate(policy, observations: np.ndarray, commands: np.ndarray, iterations: int) -> dict:
    """Regress the policy's mean action on ``commands`` (behaviour cloning, mean squared
    error, full-batch Adam at IMITATION_RATE decaying linearly to 0). Only the actor's
    parameters (ACTOR_PARAMETER_PREFIXES) move: the critic and ``log_std`` keep their
    initialisation (with state-dependent noise the std moves a little with the hidden layers it
    shares with the mean). ``observations`` are the env's own (a run that imitates does not
    normalise them). Returns the loss before and after and the commands' variance (per
    component, averaged). ValueError for a policy this cannot fit (no actor parameters under
    those names, SB3's gSDE or squashed actions); FloatingPointError if the fit diverges."""
    import torch as th

    if getattr(policy, "use_sde", False) or getattr(policy, "squash_output", False):
        raise ValueError("imitate needs a Gaussian policy without use_sde or squashed actions")
    params = [
        p for name, p in policy.named_parameters() if name.startswith(ACTOR_PARAMETER_PREFIXES)
    ]
    if not params:
        raise ValueError(
            f"imitate: {type(policy).__name__} has no actor parameters named "
            f"{', '.join(ACTOR_PARAMETER_PREFIXES)}*"
        )
    obs = th.as_tensor(observations, dtype=th.float32)
    target = th.as_tensor(commands, dtype=th.float32)
    optimizer = th.optim.Adam(params, lr=IMITATION_RATE)

    def squared_error() -> th.Tensor:
        return ((policy.get_distribution(obs).distribution.mean - target) ** 2).mean()

    with th.no_grad():
        initial = float(squared_error())
    for i in range(iterations):
        for group in optimizer.param_groups:
            group["lr"] = IMITATION_RATE * (1.0 - i / iterations)
        loss = squared_error()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    with th.no_grad():
        final = float(squared_error())
    if not math.isfinite(final):
        raise FloatingPointError(
            f"imitate: the fit diverged (loss {final} after {iterations} steps)"
        )
    return {
        "samples": int(obs.shape[0]),
        "initial_loss": initial,
        "loss": final,
        "command_variance": float(target.var(dim=0).mean()),
    }


def _source_folder(source: str | os.PathLike) -> Path:
    """A run folder named by ``init_from``: absolute, or relative to ``DATA_ROOT`` (a shipped
    policy such as ``models/PointReach1D-v0``); in an installed copy, a relative folder that
    is not shipped is relative to the current folder."""
    folder = Path(source)
    if folder.is_absolute() or (INSTALLED and not (DATA_ROOT / folder).exists()):
        return folder
    return DATA_ROOT / folder


def warm_start_statistics(venv, source: str | os.PathLike) -> bool:
    """Start ``venv`` (a VecNormalize) from the source run's reward scale (and its observation
    moments when they have the same shape); False if the source has no statistics."""
    path = _source_folder(source) / STATS_FILE
    if not path.is_file():
        return False
    with open(path, "rb") as handle:
        theirs = pickle.load(handle)
    venv.ret_rms = copy.deepcopy(theirs.ret_rms)
    if getattr(venv, "norm_obs", False) and getattr(theirs, "norm_obs", False):
        if theirs.obs_rms.mean.shape == venv.obs_rms.mean.shape:
            venv.obs_rms = copy.deepcopy(theirs.obs_rms)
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
    mean value (an axis-shared policy moves from 2-D to 3-D this way); the rest keeps its fresh
    initialisation. When this task's ``action_scale`` differs from the source task's (the
    point-mass variants use 4 and 8, the nominal tasks 2), the policy's mean action and noise
    are rescaled so that it starts with the same physical commands (``scale_actions``).
    Returns the names copied; ValueError if nothing fits.
    """
    import torch as th
    from stable_baselines3 import PPO

    folder = _source_folder(source)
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
    theirs = source_policy.state_dict()
    ours = policy.state_dict()
    copied = [
        name
        for name, value in theirs.items()
        if name != "log_std" and name in ours and ours[name].shape == value.shape
    ]
    if not copied:
        raise ValueError(f"init_from {source}: no parameter of that policy fits this one")
    with th.no_grad():
        for name in copied:
            ours[name].copy_(theirs[name])
        if "log_std" in theirs and "log_std" in ours:
            ours["log_std"].fill_(float(theirs["log_std"].mean()))
            if ours["log_std"].shape == theirs["log_std"].shape:
                ours["log_std"].copy_(theirs["log_std"])
            copied.append("log_std")
    policy.load_state_dict(ours)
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


def read_curve(path: str | os.PathLike) -> list[dict[str, str]]:
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def latest_checkpoint(run_dir: Path) -> Path | None:
    found = sorted((Path(run_dir) / "checkpoints").glob("step_*"))
    return found[-1] if found else None


# ---- run folders: the plan, its checks, training ----------------------------------------------


@dataclasses.dataclass
class RunPlan:
    """What a training command will do, decided and checked before anything is written.

    ``out`` is the absolute run folder. ``resume_from`` is the folder whose ``model.zip`` a
    resumed run continues (the run folder's final model or its latest checkpoint) and
    ``steps_done`` its steps; ``finished`` marks a resumed run whose final model already has
    ``total_timesteps`` (nothing to do); ``replace`` marks an existing run folder that a new
    run replaces (``force``).
    """

    out: Path
    env_id: str
    preset: str
    seed: int
    hyperparams: dict[str, Any]
    total_timesteps: int
    run_options: dict[str, Any]
    gym_packages: list[str]
    resume_from: Path | None = None
    steps_done: int = 0
    finished: bool = False
    replace: bool = False
    wall_before: float = 0.0


def _whole_number(name: str, value: Any, low: int, high: int, unit: str = "") -> int:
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


def _steps(name: str, value: Any) -> int:
    return _whole_number(name, value, 1, MAX_STEPS, " of steps")


def _check_env_kwargs(env_id: str, env_kwargs: Mapping, train_env_kwargs: Mapping) -> None:
    """Make the task with each set of arguments once (a misspelt keyword, a bad value)."""
    import gymnasium as gym

    for key, kwargs in (("env_kwargs", env_kwargs), ("train_env_kwargs", train_env_kwargs)):
        try:
            gym.make(env_id, **kwargs).close()
        except (TypeError, ValueError) as error:
            raise ValueError(f"{key} {dict(kwargs)} do not make {env_id}: {error}") from None


def check_hyperparams(hyperparams: Mapping[str, Any], env_id: str, new_run: bool = True) -> None:
    """Check a merged block as far as it can be without training: ValueError naming the key.

    The step counts and options of the run (``n_timesteps``, ``n_envs``, ``critic_warmup``,
    ``lr_warmup``, ``init_statistics``), ``normalize``, the schedules and ``policy_kwargs``,
    that every other key is an argument of SB3's ``PPO``; for a new run also ``policy``, the
    ``imitate`` options, ``init_from`` (FileNotFoundError without its ``model.zip``) and
    ``env_kwargs`` / ``train_env_kwargs`` (the task is made with each).
    """
    import inspect

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    hp = hyperparams
    if not isinstance(hp, Mapping):
        raise ValueError(f"a hyperparameter block must be a mapping, got {hp!r}")
    if hp.get("n_timesteps") is not None:
        _steps("n_timesteps", hp["n_timesteps"])
    _whole_number("n_envs", hp.get("n_envs", 16), 1, 100_000)
    _steps_option(hp, "critic_warmup")
    _steps_option(hp, "lr_warmup")
    _bool_option(hp, "init_statistics", True)

    def parse(key: str, parser: Callable[[Any], Any]) -> Any:
        try:
            return parser(hp.get(key))
        except (SyntaxError, NameError, TypeError, AttributeError, ValueError) as error:
            text = str(error)
            raise ValueError(text if key in text else f"{key} {hp.get(key)!r}: {text}") from None

    normalize = parse("normalize", parse_normalize)
    if normalize is not None:
        accepted = set(inspect.signature(VecNormalize.__init__).parameters) - {"self", "venv"}
        unknown = sorted(set(normalize) - accepted)
        if unknown:
            raise ValueError(
                f"normalize: unknown keys {unknown}; VecNormalize takes {sorted(accepted)}"
            )
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if hp.get(key) is not None:
            parse(key, parse_schedule)
    if "policy_kwargs" in hp:
        parse("policy_kwargs", parse_policy_kwargs)
    for key in ("env_kwargs", "train_env_kwargs"):
        if hp.get(key) is not None and not isinstance(hp[key], Mapping):
            raise ValueError(f"{key} must be a mapping of keyword arguments, got {hp[key]!r}")
    accepted = set(inspect.signature(PPO.__init__).parameters) - {"self", "policy", "env"}
    unknown = sorted(set(hp) - set(RUN_KEYS) - {"env_id"} - accepted)
    if unknown:
        raise ValueError(
            f"unknown hyperparameters {unknown}: neither arguments of PPO nor run keys "
            f"({', '.join(RUN_KEYS)})"
        )
    if not new_run:
        return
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
        folder = _source_folder(hp["init_from"])
        if not (folder / MODEL_FILE).is_file():
            raise FileNotFoundError(f"init_from {hp['init_from']}: no {MODEL_FILE} in {folder}")
    env_kwargs = dict(hp.get("env_kwargs") or {})
    _check_env_kwargs(env_id, env_kwargs, {**env_kwargs, **(hp.get("train_env_kwargs") or {})})


def _import_tasks(gym_packages: Sequence[str]) -> list[str]:
    """The registered ids once ``gym_packages`` are imported (ValueError if one cannot be)."""
    from agents.benchmark import import_packages

    try:
        added = import_packages(list(gym_packages))
    except ImportError as error:
        raise ValueError(f"--gym-packages: cannot import a module: {error}") from None
    return sorted(set(env_ids()) | set(added))


def _read_json(path: Path) -> dict[str, Any]:
    if not path.exists():
        return {}
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise ValueError(f"corrupt {path}: {error}") from None
    if not isinstance(value, dict):
        raise ValueError(f"corrupt {path}: not a JSON object")
    return value


def _is_run_folder(folder: Path) -> bool:
    """Whether ``folder`` was written by a training run (its config and command line)."""
    return (folder / CONFIG_FILE).is_file() and (folder / "command.txt").is_file()


def _describe_folder(folder: Path) -> str:
    try:
        info = _read_json(folder / "training.json")
    except ValueError:
        info = {}
    if info.get("steps") is not None:
        state = "finished" if info.get("finished") else "not finished"
        return f"a run of {info['steps']} of {info.get('n_timesteps')} steps, {state}"
    if _is_run_folder(folder):
        return "a run that saved no model"
    return "files that are not a run"


def _resume_source(run_dir: Path) -> tuple[Path, int, bool]:
    """(folder of the model to continue, its steps, whether it is the final model): the final
    ``model.zip`` or the latest checkpoint, whichever has more steps (the final one at a
    tie). Each is checked (:func:`agents.ppo.check_model_zip`)."""
    from agents.ppo import check_model_zip

    candidates = []
    if (run_dir / MODEL_FILE).exists():
        candidates.append((check_model_zip(run_dir / MODEL_FILE), 1, run_dir))
    checkpoint = latest_checkpoint(run_dir)
    if checkpoint is not None:
        candidates.append((check_model_zip(checkpoint / MODEL_FILE), 0, checkpoint))
    if not candidates:
        raise FileNotFoundError(
            f"--resume {run_dir}: no {MODEL_FILE} and no checkpoint (the run saved no model; "
            "--force replaces the folder with a new run)"
        )
    steps, final, folder = max(candidates)
    return folder, steps, bool(final)


def _run_options(
    saved: Mapping[str, Any],
    native: bool,
    eval_freq: Any,
    eval_episodes: Any,
    checkpoint_freq: Any,
) -> dict[str, int]:
    def pick(given: Any, key: str, default: int) -> Any:
        return given if given is not None else (saved.get(key) or default)

    return {
        "eval_freq": _steps(
            "--eval-freq",
            pick(eval_freq, "eval_freq", 250_000 if native else 50_000),
        ),
        "eval_episodes": _whole_number(
            "--eval-episodes",
            pick(eval_episodes, "eval_episodes", 100 if native else 20),
            1,
            MAX_EVAL_EPISODES,
        ),
        "checkpoint_freq": _steps(
            "--checkpoint-freq",
            pick(
                checkpoint_freq,
                "checkpoint_freq",
                1_000_000 if native else 100_000,
            ),
        ),
    }


def _plan_resume(
    resume: str | os.PathLike,
    env_id: str | None,
    timesteps: int | None,
    gym_packages: Sequence[str],
    options: tuple[Any, Any, Any],
) -> RunPlan:
    run_dir = Path(resume).absolute()
    if not run_dir.is_dir():
        raise FileNotFoundError(f"--resume {run_dir}: no such folder")
    config_path = run_dir / CONFIG_FILE
    if not config_path.is_file():
        raise FileNotFoundError(f"--resume {run_dir}: no {CONFIG_FILE} (not a run folder)")
    try:
        config = yaml.safe_load(config_path.read_text())
    except yaml.YAMLError as error:
        raise ValueError(f"--resume {run_dir}: corrupt {CONFIG_FILE}: {error}") from None
    needed = ("env_id", "preset", "seed", "n_timesteps", "hyperparams")
    if not isinstance(config, Mapping) or any(key not in config for key in needed):
        raise ValueError(f"--resume {run_dir}: {CONFIG_FILE} lacks one of {', '.join(needed)}")
    if env_id is not None and env_id != config["env_id"]:
        raise ValueError(f"--env {env_id}: the run in {run_dir} trains {config['env_id']}")
    saved = config.get("run") or {}
    gym_packages = list(dict.fromkeys([*saved.get("gym_packages", []), *gym_packages]))
    env_id = config["env_id"]
    if env_id not in _import_tasks(gym_packages):
        raise ValueError(
            f"--resume {run_dir}: its task {env_id!r} is not registered (--gym-packages names "
            "the module that registers it)"
        )
    hyperparams = dict(config["hyperparams"] or {})
    try:
        check_hyperparams(hyperparams, env_id, new_run=False)
        seed = _whole_number("seed", config["seed"], 0, MAX_SEED)
        recorded = _steps("n_timesteps", config["n_timesteps"])
    except ValueError as error:
        raise ValueError(f"--resume {run_dir}: {config_path.name}: {error}") from None
    total = recorded if timesteps is None else timesteps
    source, steps_done, final = _resume_source(run_dir)
    if parse_normalize(hyperparams.get("normalize")) is not None:
        if not (source / STATS_FILE).is_file():
            raise FileNotFoundError(
                f"--resume {run_dir}: no {STATS_FILE} in {source}, but the run normalises "
                f"(normalize: {hyperparams.get('normalize')})"
            )
    finished = steps_done >= total
    if finished and not final:
        raise ValueError(
            f"--timesteps {total}: the run in {run_dir} has {steps_done} steps in its latest "
            f"checkpoint and no final model of them; give --timesteps above {steps_done} to "
            "finish it"
        )
    options = _run_options(saved, has_native_vector_env(env_id), *options)
    if gym_packages:
        options["gym_packages"] = gym_packages
    previous = _read_json(run_dir / "training.json")
    return RunPlan(
        out=run_dir,
        env_id=env_id,
        preset=config["preset"],
        seed=seed,
        hyperparams=hyperparams,
        total_timesteps=total,
        run_options=options,
        gym_packages=gym_packages,
        resume_from=source,
        steps_done=steps_done,
        finished=finished,
        wall_before=float(previous.get("wall_time_s") or 0.0),
    )


def prepare_run(
    env_id: str | None = None,
    timesteps: Any = None,
    seed: int | None = None,
    out: str | os.PathLike | None = None,
    resume: str | os.PathLike | None = None,
    preset: str | None = None,
    hyperparams_path: str | os.PathLike | None = None,
    overrides: Mapping[str, Any] | None = None,
    eval_freq: Any = None,
    eval_episodes: Any = None,
    checkpoint_freq: Any = None,
    gym_packages: Sequence[str] = (),
    force: bool = False,
) -> RunPlan:
    """Decide and check what :func:`train` will do; reads files, writes nothing.

    Every argument is checked here, with the hyperparameter block (:func:`load_hyperparams`,
    :func:`check_hyperparams`), the run folder and, on resume, the run's config and model
    files. ``ValueError`` (``FileNotFoundError`` for a missing file), whose message names the
    command-line option, for anything that would stop the run.

    A new run goes to ``out`` (default ``runs/<preset>__seed<S>``); an existing folder that is
    not empty is refused unless ``force`` and it is a run folder (``config.yml`` and
    ``command.txt``), which the new run then replaces. ``resume`` continues that folder's run
    with its own configuration (``preset``, ``seed``, ``out``, ``hyperparams_path``,
    ``overrides`` and ``force`` are refused with it; ``env_id`` must be the run's);
    ``timesteps`` then sets a new total, and a run whose final model has the total is
    ``finished``.
    """
    timesteps = None if timesteps is None else _steps("--timesteps", timesteps)
    options = (eval_freq, eval_episodes, checkpoint_freq)
    if resume is not None:
        given = {
            "--out": out,
            "--preset": preset,
            "--hyperparams": hyperparams_path,
            "--seed": seed,
            "--force": force or None,
            "overrides": overrides or None,
        }
        conflicts = [name for name, value in given.items() if value is not None]
        if conflicts:
            verb = "applies" if len(conflicts) == 1 else "apply"
            raise ValueError(
                f"--resume continues a run with its own {CONFIG_FILE}: {', '.join(conflicts)} "
                f"{verb} only to a new run"
            )
        return _plan_resume(resume, env_id, timesteps, gym_packages, options)
    seed = 0 if seed is None else _whole_number("--seed", seed, 0, MAX_SEED)
    path = Path(HYPERPARAMS_PATH if hyperparams_path is None else hyperparams_path)
    if not path.is_file():
        raise FileNotFoundError(f"--hyperparams {path}: no such file")
    ids = _import_tasks(gym_packages)
    if env_id is None:
        raise ValueError("--env is required (or --resume DIR); valid ids: " + ", ".join(ids))
    if env_id not in ids:
        raise ValueError(f"--env {env_id}: unknown env id; valid ids: " + ", ".join(ids))
    preset = preset or env_id
    option = "--preset" if preset != env_id else "--env"
    try:
        hyperparams = load_hyperparams(preset, path)
    except KeyError as error:
        raise ValueError(f"{option} {preset}: {error.args[0]}") from None
    except yaml.YAMLError as error:
        raise ValueError(f"--hyperparams {path}: not valid YAML: {error}") from None
    except ValueError as error:
        raise ValueError(f"--hyperparams {path}: {error}") from None
    hyperparams.setdefault("env_id", env_id)
    if hyperparams["env_id"] != env_id:
        raise ValueError(f"--preset {preset} is for {hyperparams['env_id']}, not --env {env_id}")
    hyperparams.update(overrides or {})
    try:
        check_hyperparams(hyperparams, env_id)
        if timesteps is None:
            if hyperparams.get("n_timesteps") is None:
                raise ValueError("no n_timesteps in the block: give --timesteps")
            timesteps = _steps("n_timesteps", hyperparams["n_timesteps"])
    except ValueError as error:
        raise ValueError(f"{option} {preset} ({path}): {error}") from None
    folder = Path(out) if out is not None else runs_dir() / f"{env_name(preset)}__seed{seed}"
    folder = folder.absolute()
    replace = False
    if folder.exists():
        if not folder.is_dir():
            raise ValueError(f"--out {folder} is a file; give a folder for the run")
        if any(folder.iterdir()):
            what = _describe_folder(folder)
            if not force:
                raise ValueError(
                    f"run folder {folder} exists ({what}): --resume {folder} continues it, "
                    "--force replaces it, --out DIR trains into another folder"
                )
            if not _is_run_folder(folder):
                raise ValueError(
                    f"--force replaces a run folder only; {folder} holds {what} (no "
                    f"{CONFIG_FILE} and command.txt): choose another --out"
                )
            replace = True
    problem = creatable_problem(folder)
    if problem is not None:
        raise ValueError(f"--out {folder}: {problem}")
    return RunPlan(
        out=folder,
        env_id=env_id,
        preset=preset,
        seed=seed,
        hyperparams=hyperparams,
        total_timesteps=timesteps,
        run_options=_run_options({}, has_native_vector_env(env_id), *options)
        | ({"gym_packages": list(gym_packages)} if gym_packages else {}),
        gym_packages=list(gym_packages),
        replace=replace,
    )


@contextlib.contextmanager
def _sigterm_interrupts():
    """SIGTERM raises KeyboardInterrupt here (main thread only), so that the cleanup of a new
    run folder runs when a scheduler stops the process before training starts."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _new_run_folder(run: TrainingRun, replace: bool):
    """Create a new run's folder; remove it if the run stops before it saves a model.

    With ``replace`` the existing folder is first renamed to ``.<name>.replaced-<pid>`` beside
    it; it is deleted when the new run saves its first model (a checkpoint or the final one)
    and renamed back if the new run stops before.
    """
    out = run.out
    aside = None
    if replace:
        aside = out.with_name(f".{out.name}.replaced-{os.getpid()}")
        shutil.rmtree(aside, ignore_errors=True)
        os.rename(out, aside)
        print(
            f"--force: the run in {out} is moved aside to {aside}, deleted when the new run "
            "saves its first checkpoint and put back if it stops before",
            flush=True,
        )
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)

    def drop_replaced() -> None:
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)

    run.on_first_save = drop_replaced
    try:
        yield
    except BaseException:
        if run.saved:
            print(
                f"the run stopped; {out} keeps its checkpoints (--resume {out} continues it)",
                file=sys.stderr,
                flush=True,
            )
        else:
            shutil.rmtree(out, ignore_errors=True)
            if not created:
                out.mkdir()
            note = f"{'removed' if created else 'emptied'} {out}"
            if aside is not None:
                os.rename(aside, out)
                note += ", and put the run it replaced back"
            print(f"the run stopped before it saved a model: {note}", file=sys.stderr, flush=True)
        raise


def execute(
    plan: RunPlan,
    progress_bar: bool = True,
    evaluate: bool = True,
    argv: Sequence[str] | None = None,
) -> Path:
    """Carry out a :func:`prepare_run` plan; returns the run folder (absolute).

    A finished run is left as it is (a message says so). A new run's folder is created when
    training starts and removed again if the run fails or is interrupted before it saves its
    first model, so a folder that is left always holds a model that ``--resume`` continues and
    ``agents.make("ppo", env, model=DIR)`` loads. A resumed run writes its ``config.yml`` (the
    new total) and the command line only once its model is loaded. Interrupted (Ctrl-C,
    SIGTERM): the checkpoint is saved and KeyboardInterrupt raised. Prints the folder.
    """
    out = plan.out
    if plan.finished:
        print(
            f"the run in {out} is finished: {plan.steps_done} steps done of "
            f"{plan.total_timesteps} requested; nothing to do, nothing written (--timesteps "
            f"above {plan.steps_done} extends it)",
            flush=True,
        )
        return out
    from agents.benchmark import import_packages

    argv = list(sys.argv if argv is None else argv)
    import_packages(plan.gym_packages)
    run = TrainingRun(
        out, plan.env_id, plan.preset, plan.seed, plan.hyperparams, plan.total_timesteps
    )
    run.run_options = dict(plan.run_options)
    run._wall_before = plan.wall_before
    options = plan.run_options
    with _sigterm_interrupts():
        if plan.resume_from is not None:
            run.saved = True  # an existing run: never removed
            run.build(plan.resume_from)
            run.write_metadata(argv)
            guard = contextlib.nullcontext()
        else:
            guard = _new_run_folder(run, plan.replace)
        with guard:
            if plan.resume_from is None:
                run.write_metadata(argv)
                run.build(None)
            print(
                f"{'resuming' if plan.resume_from else 'training'} {plan.env_id} (preset "
                f"{plan.preset}, seed {plan.seed}) from {run.model.num_timesteps} to "
                f"{plan.total_timesteps} steps -> {out}",
                flush=True,
            )
            finished = run.learn(
                options["eval_freq"],
                options["eval_episodes"],
                options["checkpoint_freq"],
                progress_bar,
            )
            run.venv.close()
        if not finished:
            raise KeyboardInterrupt
        print(f"wrote {out}", flush=True)
        if evaluate:
            result = evaluate_bars(out)
            shown = {key: result[key] for key in ("summary", "bars", "all_bars_pass")}
            print(json.dumps(shown, indent=1))
            print(f"wrote {out / 'evaluation.json'}", flush=True)
    return out


def train(
    env_id: str | None = None,
    timesteps: Any = None,
    seed: int | None = None,
    out: str | os.PathLike | None = None,
    resume: str | os.PathLike | None = None,
    preset: str | None = None,
    hyperparams_path: str | os.PathLike | None = None,
    overrides: Mapping[str, Any] | None = None,
    eval_freq: int | None = None,
    eval_episodes: int | None = None,
    checkpoint_freq: int | None = None,
    progress_bar: bool = True,
    evaluate: bool = True,
    argv: Sequence[str] | None = None,
    gym_packages: Sequence[str] = (),
    force: bool = False,
) -> Path:
    """Train (or resume) one PPO run; returns its folder. See ``scripts/train.py --help``.

    :func:`prepare_run` checks everything first (ValueError or FileNotFoundError, nothing
    written), then :func:`execute` trains. ``overrides`` replace hyperparameters of the preset
    (tests use a tiny network); ``seed`` defaults to 0 and ``hyperparams_path`` to
    hyperparams/ppo.yml. On resume the run's own ``config.yml`` is authoritative;
    ``timesteps`` then sets a new total. ``gym_packages`` are modules imported first that
    register further tasks (a task added outside the project); they are recorded in
    ``config.yml`` and imported again on resume.
    """
    plan = prepare_run(
        env_id=env_id,
        timesteps=timesteps,
        seed=seed,
        out=out,
        resume=resume,
        preset=preset,
        hyperparams_path=hyperparams_path,
        overrides=overrides,
        eval_freq=eval_freq,
        eval_episodes=eval_episodes,
        checkpoint_freq=checkpoint_freq,
        gym_packages=gym_packages,
        force=force,
    )
    return execute(plan, progress_bar=progress_bar, evaluate=evaluate, argv=argv)


def export_reference(run_dir: str | os.PathLike, name: str | None = None) -> Path:
    """Copy a finished run's shippable files to ``models/<name>/`` (no checkpoints, no tb)."""
    run_dir = Path(run_dir)
    config = yaml.safe_load((run_dir / CONFIG_FILE).read_text())
    name = name or env_name(config["preset"])
    target = MODELS_DIR / name
    target.mkdir(parents=True, exist_ok=True)
    for file in (
        MODEL_FILE,
        STATS_FILE,
        CONFIG_FILE,
        "command.txt",
        "git_revision.txt",
        CURVE_FILE,
        "training.json",
        "evaluation.json",
        IMITATION_FILE,
    ):
        if (run_dir / file).exists():
            atomic_write_bytes(target / file, (run_dir / file).read_bytes())
    return target


#: Peak/mean speed ratio of the rest-to-rest optimum of order n (SCIENCE.md section 2) and the
#: human value the seed cites (Flash & Hogan 1985).
ANALYTIC_PEAK_SPEED_RATIO = {2: 1.5, 3: 1.875, 4: 2.1875}
HUMAN_PEAK_SPEED_RATIO = 1.75


def bars_table(model_dirs: Sequence[str | os.PathLike]) -> str:
    """A markdown table of every bar of each folder's ``evaluation.json`` (value, pass)."""
    lines = [
        "| task | bar | value | limit | pass | steps | wall (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for model_dir in model_dirs:
        result = json.loads((Path(model_dir) / "evaluation.json").read_text())
        training_info = result.get("training", {})
        for key, bar in result["bars"].items():
            lines.append(
                f"| {Path(model_dir).name} | {key} | {bar['value']:.4g} | {bar['limit']} | "
                f"{'yes' if bar['pass'] else 'NO'} | {training_info.get('steps', '')} | "
                f"{training_info.get('wall_time_s', '')} |"
            )
        if "feedback" in result:
            ratio = result["feedback"]["jerk_cost_ratio_to_feedback_median"]
            lines.append(
                f"| {Path(model_dir).name} | jerk cost / feedback (median) | {ratio:.4g} "
                "| - | - | | |"
            )
    return "\n".join(lines)


def cost_order_table(model_dirs: Mapping[int, str | os.PathLike]) -> str:
    """Peak/mean speed ratio of PPO per cost order beside the analytic optimum and humans."""
    lines = [
        "| cost order n | PPO peak/mean speed (median) | analytic optimum | human (seed) | "
        "cost ratio to optimum (median) | endpoint error / A (median) |",
        "|---|---|---|---|---|---|",
    ]
    for order, model_dir in sorted(model_dirs.items()):
        summary = json.loads((Path(model_dir) / "evaluation.json").read_text())["summary"]
        ratio = summary["cost_ratio_name"]
        lines.append(
            f"| {order} | {summary['peak_speed_ratio']:.4f} | {ANALYTIC_PEAK_SPEED_RATIO[order]} | "
            f"{HUMAN_PEAK_SPEED_RATIO} | {summary[ratio]:.3f} ({ratio}) | "
            f"{summary['endpoint_error_rel']:.4f} |"
        )
    return "\n".join(lines)
