"""Where the project's files are, and the names of the files in a run folder.

In a checkout (an editable install included), the repository root ``agents/..`` holds
``hyperparams/`` and ``models/``, and the benchmark's ``results/`` go there. An installed wheel
carries ``hyperparams/`` and ``models/`` as package data under ``agents/_data/`` and writes
``results/`` in the current folder. Training runs go to ``runs/`` in the current folder
(:func:`runs_dir`), so a relative ``--model runs/...`` names the run just written.

This module imports nothing of the project: the loader of policies (``agents.ppo``), the
benchmark, the report and training all read their paths here.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
INSTALLED = (Path(__file__).resolve().parent / "_data").is_dir()
DATA_ROOT = Path(__file__).resolve().parent / "_data" if INSTALLED else ROOT
OUTPUT_ROOT = Path() if INSTALLED else ROOT
#: The rl-baselines3-zoo hyperparameter blocks, one per env id (rl-zoo3 reads this file).
HYPERPARAMS_PATH = DATA_ROOT / "hyperparams" / "ppo.yml"
#: The project's own training options (warm starts, stages, training-only reward weights,
#: behaviour cloning, presets), merged over the blocks of HYPERPARAMS_PATH by
#: ``agents.training.load_hyperparams``. rl-baselines3-zoo reads HYPERPARAMS_PATH alone.
RECIPES_PATH = HYPERPARAMS_PATH.with_name("recipes.yml")
#: The shipped reference policies, one run folder per task or preset.
MODELS_DIR = DATA_ROOT / "models"

#: The files of a run folder (``agents.training`` describes each).
MODEL_FILE = "model.zip"
STATS_FILE = "vecnormalize.pkl"
IMITATION_FILE = "imitation.json"
CONFIG_FILE = "config.yml"
CURVE_FILE = "curve.csv"
COMMAND_FILE = "command.txt"
REVISION_FILE = "git_revision.txt"
TRAINING_FILE = "training.json"
EVALUATION_FILE = "evaluation.json"
CHECKPOINTS_DIR = "checkpoints"


def runs_dir() -> Path:
    """The default parent of run folders: ``runs/`` in the current folder."""
    return Path.cwd() / "runs"


def env_name(env_id: str) -> str:
    """``MinJerk/PointReach1D-v0`` -> ``PointReach1D-v0`` (the models/ folder name)."""
    return env_id.split("/")[-1]


def latest_checkpoint(run_dir: Path) -> Path | None:
    """The run folder's newest ``checkpoints/step_N/`` folder, or None."""
    found = sorted((Path(run_dir) / CHECKPOINTS_DIR).glob("step_*"))
    return found[-1] if found else None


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
