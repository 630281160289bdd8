"""What a training command will do (:class:`RunPlan`), decided and checked before any write."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from agents.paths import (
    COMMAND_FILE,
    CONFIG_FILE,
    HYPERPARAMS_PATH,
    MODEL_FILE,
    STATS_FILE,
    TRAINING_FILE,
    creatable_problem,
    env_name,
    latest_checkpoint,
    runs_dir,
)
from agents.ppo import check_model_zip
from agents.rollouts import has_native_vector_env
from agents.training.files import read_json
from agents.training.hyperparams import (
    MAX_EVAL_EPISODES,
    MAX_SEED,
    check_hyperparams,
    load_hyperparams,
    step_count,
    whole_number,
)
from agents.zoo_format import parse_normalize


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


def env_ids() -> tuple[str, ...]:
    """The suite's env ids."""
    import envs

    return tuple(envs.ENV_IDS)


def import_tasks(gym_packages: Sequence[str]) -> list[str]:
    """The registered ids once ``gym_packages`` are imported (ValueError if one cannot be)."""
    from agents.benchmark import import_packages

    try:
        added = import_packages(list(gym_packages))
    except ImportError as error:
        raise ValueError(f"--gym-packages: cannot import a module: {error}") from None
    return sorted(set(env_ids()) | set(added))


def is_run_folder(folder: Path) -> bool:
    """Whether ``folder`` was written by a training run (its config and command line)."""
    return (folder / CONFIG_FILE).is_file() and (folder / COMMAND_FILE).is_file()


def _describe_folder(folder: Path) -> str:
    try:
        info = read_json(folder / TRAINING_FILE)
    except ValueError:
        info = {}
    if info.get("steps") is not None:
        state = "finished" if info.get("finished") else "not finished"
        return f"a run of {info['steps']} of {info.get('n_timesteps')} steps, {state}"
    if is_run_folder(folder):
        return "a run that saved no model"
    return "files that are not a run"


def _resume_source(run_dir: Path) -> tuple[Path, int, bool]:
    """(folder of the model to continue, its steps, whether it is the final model): the final
    ``model.zip`` or the latest checkpoint, whichever has more steps (the final one at a
    tie). Each is checked (:func:`agents.ppo.check_model_zip`)."""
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
        "eval_freq": step_count(
            "--eval-freq",
            pick(eval_freq, "eval_freq", 250_000 if native else 50_000),
        ),
        "eval_episodes": whole_number(
            "--eval-episodes",
            pick(eval_episodes, "eval_episodes", 100 if native else 20),
            1,
            MAX_EVAL_EPISODES,
        ),
        "checkpoint_freq": step_count(
            "--checkpoint-freq",
            pick(
                checkpoint_freq,
                "checkpoint_freq",
                1_000_000 if native else 100_000,
            ),
        ),
    }


# ---- a resumed run ----------------------------------------------------------------------------


def _resumed_config(run_dir: Path, env_id: str | None) -> dict[str, Any]:
    """The run folder's config.yml, checked to hold what a resume needs."""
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
    return config


def _resumed_source(
    run_dir: Path, hyperparams: Mapping[str, Any], total: int
) -> tuple[Path, int, bool]:
    """:func:`_resume_source`, with its statistics when the run normalises; ``finished``
    (the third value) when its final model has ``total`` steps."""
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
    return source, steps_done, finished


def _plan_resume(
    resume: str | os.PathLike,
    env_id: str | None,
    timesteps: int | None,
    gym_packages: Sequence[str],
    options: tuple[Any, Any, Any],
) -> RunPlan:
    run_dir = Path(resume).absolute()
    config = _resumed_config(run_dir, env_id)
    saved = config.get("run") or {}
    gym_packages = list(dict.fromkeys([*saved.get("gym_packages", []), *gym_packages]))
    env_id = config["env_id"]
    if env_id not in import_tasks(gym_packages):
        raise ValueError(
            f"--resume {run_dir}: its task {env_id!r} is not registered (--gym-packages names "
            "the module that registers it)"
        )
    hyperparams = dict(config["hyperparams"] or {})
    try:
        check_hyperparams(hyperparams, env_id, new_run=False)
        seed = whole_number("seed", config["seed"], 0, MAX_SEED)
        recorded = step_count("n_timesteps", config["n_timesteps"])
    except ValueError as error:
        raise ValueError(f"--resume {run_dir}: {CONFIG_FILE}: {error}") from None
    total = recorded if timesteps is None else timesteps
    source, steps_done, finished = _resumed_source(run_dir, hyperparams, total)
    run_options = _run_options(saved, has_native_vector_env(env_id), *options)
    if gym_packages:
        run_options["gym_packages"] = gym_packages
    previous = read_json(run_dir / TRAINING_FILE)
    return RunPlan(
        out=run_dir,
        env_id=env_id,
        preset=config["preset"],
        seed=seed,
        hyperparams=hyperparams,
        total_timesteps=total,
        run_options=run_options,
        gym_packages=gym_packages,
        resume_from=source,
        steps_done=steps_done,
        finished=finished,
        wall_before=float(previous.get("wall_time_s") or 0.0),
    )


# ---- a new run --------------------------------------------------------------------------------


def _new_run_block(
    env_id: str, preset: str, path: Path, overrides: Mapping[str, Any] | None
) -> dict[str, Any]:
    """The merged, checked block of ``preset`` in ``path`` with ``overrides``."""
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
    return hyperparams


def _new_run_steps(
    hyperparams: Mapping[str, Any], env_id: str, preset: str, path: Path, timesteps: int | None
) -> int:
    """Check the block for a new run; its total steps (``timesteps``, else ``n_timesteps``)."""
    option = "--preset" if preset != env_id else "--env"
    try:
        check_hyperparams(hyperparams, env_id)
        if timesteps is None:
            if hyperparams.get("n_timesteps") is None:
                raise ValueError("no n_timesteps in the block: give --timesteps")
            timesteps = step_count("n_timesteps", hyperparams["n_timesteps"])
    except ValueError as error:
        raise ValueError(f"{option} {preset} ({path}): {error}") from None
    return timesteps


def _check_run_folder(folder: Path, force: bool) -> bool:
    """Check the new run's folder; whether it replaces a run there (``force``)."""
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
            if not is_run_folder(folder):
                raise ValueError(
                    f"--force replaces a run folder only; {folder} holds {what} (no "
                    f"{CONFIG_FILE} and command.txt): choose another --out"
                )
            replace = True
    problem = creatable_problem(folder)
    if problem is not None:
        raise ValueError(f"--out {folder}: {problem}")
    return replace


def _check_resume_alone(given: Mapping[str, Any]) -> None:
    """``--resume`` takes the run's own configuration: refuse the options of a new run."""
    conflicts = [name for name, value in given.items() if value is not None]
    if conflicts:
        verb = "applies" if len(conflicts) == 1 else "apply"
        raise ValueError(
            f"--resume continues a run with its own {CONFIG_FILE}: {', '.join(conflicts)} "
            f"{verb} only to a new run"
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
    """Decide and check what ``train`` will do; reads files, writes nothing.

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
    timesteps = None if timesteps is None else step_count("--timesteps", timesteps)
    options = (eval_freq, eval_episodes, checkpoint_freq)
    if resume is not None:
        _check_resume_alone(
            {
                "--out": out,
                "--preset": preset,
                "--hyperparams": hyperparams_path,
                "--seed": seed,
                "--force": force or None,
                "overrides": overrides or None,
            }
        )
        return _plan_resume(resume, env_id, timesteps, gym_packages, options)
    seed = 0 if seed is None else whole_number("--seed", seed, 0, MAX_SEED)
    path = Path(HYPERPARAMS_PATH if hyperparams_path is None else hyperparams_path)
    if not path.is_file():
        raise FileNotFoundError(f"--hyperparams {path}: no such file")
    ids = import_tasks(gym_packages)
    if env_id is None:
        raise ValueError("--env is required (or --resume DIR); valid ids: " + ", ".join(ids))
    if env_id not in ids:
        raise ValueError(f"--env {env_id}: unknown env id; valid ids: " + ", ".join(ids))
    preset = preset or env_id
    hyperparams = _new_run_block(env_id, preset, path, overrides)
    timesteps = _new_run_steps(hyperparams, env_id, preset, path, timesteps)
    folder = Path(out) if out is not None else runs_dir() / f"{env_name(preset)}__seed{seed}"
    folder = folder.absolute()
    replace = _check_run_folder(folder, force)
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
