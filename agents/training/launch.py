"""Carry out a run plan (:func:`execute`), plan and carry it out (:func:`train`), and copy a
finished run into ``models/`` (:func:`export_reference`)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import sys
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from agents.paths import (
    COMMAND_FILE,
    CONFIG_FILE,
    CURVE_FILE,
    EVALUATION_FILE,
    IMITATION_FILE,
    MODEL_FILE,
    MODELS_DIR,
    REVISION_FILE,
    STATS_FILE,
    TRAINING_FILE,
    env_name,
)
from agents.training.bars import evaluate_bars
from agents.training.files import write_bytes
from agents.training.plan import RunPlan, prepare_run
from agents.training.run import TrainingRun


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
        _clean_up_stopped(run, created, aside)
        raise


def _clean_up_stopped(run: TrainingRun, created: bool, aside: Path | None) -> None:
    """A new run stopped: keep its folder if it saved a model, else remove (or empty) it and
    put back the run it replaced."""
    out = run.out
    if run.saved:
        print(
            f"the run stopped; {out} keeps its checkpoints (--resume {out} continues it)",
            file=sys.stderr,
            flush=True,
        )
        return
    shutil.rmtree(out, ignore_errors=True)
    if not created:
        out.mkdir()
    note = f"{'removed' if created else 'emptied'} {out}"
    if aside is not None:
        os.rename(aside, out)
        note += ", and put the run it replaced back"
    print(f"the run stopped before it saved a model: {note}", file=sys.stderr, flush=True)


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
        out,
        plan.env_id,
        plan.preset,
        plan.seed,
        plan.hyperparams,
        plan.total_timesteps,
        wall_before=plan.wall_before,
    )
    run.run_options = dict(plan.run_options)
    with _sigterm_interrupts():
        if not _build_and_learn(run, plan, argv, progress_bar):
            raise KeyboardInterrupt
        print(f"wrote {out}", flush=True)
        if evaluate:
            result = evaluate_bars(out)
            shown = {key: result[key] for key in ("summary", "bars", "all_bars_pass")}
            print(json.dumps(shown, indent=1))
            print(f"wrote {out / EVALUATION_FILE}", flush=True)
    return out


def _build_and_learn(run: TrainingRun, plan: RunPlan, argv: list[str], progress_bar: bool) -> bool:
    """Build the run's model and train it; whether it finished. A resumed run's metadata is
    written once its model is loaded, a new run's into its new folder before it builds."""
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
            f"{plan.total_timesteps} steps -> {run.out}",
            flush=True,
        )
        options = plan.run_options
        finished = run.learn(
            options["eval_freq"],
            options["eval_episodes"],
            options["checkpoint_freq"],
            progress_bar,
        )
        run.venv.close()
    return finished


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


#: The files of a run folder that :func:`export_reference` ships (no checkpoints, no tb/).
SHIPPED_FILES = (
    MODEL_FILE,
    STATS_FILE,
    CONFIG_FILE,
    COMMAND_FILE,
    REVISION_FILE,
    CURVE_FILE,
    TRAINING_FILE,
    EVALUATION_FILE,
    IMITATION_FILE,
)


def export_reference(run_dir: str | os.PathLike, name: str | None = None) -> Path:
    """Copy a finished run's shippable files to ``models/<name>/`` (no checkpoints, no tb)."""
    run_dir = Path(run_dir)
    config = yaml.safe_load((run_dir / CONFIG_FILE).read_text())
    name = name or env_name(config["preset"])
    target = MODELS_DIR / name
    target.mkdir(parents=True, exist_ok=True)
    for file in SHIPPED_FILES:
        if (run_dir / file).exists():
            write_bytes(target / file, (run_dir / file).read_bytes())
    return target
