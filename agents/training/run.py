"""One PPO run in its folder: build or resume the model, learn, checkpoint, save."""

from __future__ import annotations

import functools
import io
import os
import pickle
import shlex
import shutil
import signal
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from agents.paths import (
    CHECKPOINTS_DIR,
    COMMAND_FILE,
    CONFIG_FILE,
    CURVE_FILE,
    IMITATION_FILE,
    MODEL_FILE,
    REVISION_FILE,
    STATS_FILE,
    TRAINING_FILE,
)
from agents.rollouts import make_vec_env
from agents.training.files import append_curve, write_bytes, write_json, write_text
from agents.training.hyperparams import (
    WarmupSchedule,
    bool_option,
    ppo_arguments,
    steps_option,
)
from agents.training.imitation import imitate, imitation_data, imitation_options
from agents.training.init_from import action_scale_of
from agents.training.model import load_model, new_model
from agents.training.provenance import git_revision, machine_info
from agents.zoo_format import parse_normalize


class TrainingRun:
    """One PPO run in a folder: build or resume, learn, checkpoint, save.

    ``wall_before`` is the wall time of the earlier processes of a resumed run (added to this
    process's in ``training.json`` and the curve).
    """

    def __init__(
        self,
        out: Path,
        env_id: str,
        preset: str,
        seed: int,
        hyperparams: dict[str, Any],
        total_timesteps: int,
        wall_before: float = 0.0,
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
        self.wall_before = float(wall_before)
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
        """config.yml, the command line appended to command.txt, and git_revision.txt."""
        self.out.mkdir(parents=True, exist_ok=True)
        write_text(self.out / CONFIG_FILE, yaml.safe_dump(self.config(), sort_keys=False))
        line = shlex.join([sys.executable, *argv])
        history = self.out / COMMAND_FILE
        previous = history.read_text() if history.exists() else ""
        write_text(history, previous + line + "\n")
        write_text(self.out / REVISION_FILE, git_revision() + "\n")

    def wall_time(self) -> float:
        return self.wall_before + time.time() - self._t0

    def normalizer(self):
        from stable_baselines3.common.vec_env import VecNormalize

        return self.venv if isinstance(self.venv, VecNormalize) else None

    def append_curve(self, row: Mapping[str, Any]) -> None:
        append_curve(self.out / CURVE_FILE, row)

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
            write_bytes(folder / STATS_FILE, stats)
        write_bytes(folder / MODEL_FILE, self._model_bytes())

    def save_checkpoint(self, keep: int = 2) -> Path:
        """checkpoints/step_N/ (model, statistics, config) created in one rename."""
        steps = self.model.num_timesteps
        root = self.out / CHECKPOINTS_DIR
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
        self.mark_saved()
        return final

    def mark_saved(self) -> None:
        """Record that the folder holds a model (calls ``on_first_save`` the first time)."""
        if not self.saved:
            self.saved = True
            if self.on_first_save is not None:
                self.on_first_save()

    def write_training_json(self, finished: bool, interrupted: bool = False) -> None:
        steps = int(self.model.num_timesteps)
        wall = self.wall_time()
        write_json(
            self.out / TRAINING_FILE,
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
        """The training VecEnv and the PPO model: loaded from ``resume_from`` (a folder with
        ``model.zip``), else new (with the block's warm start or behaviour cloning)."""
        import torch

        torch.set_num_threads(1)
        hp = self.hyperparams
        # the run's own options, checked before anything is built
        self.critic_warmup = steps_option(hp, "critic_warmup")
        copy_statistics = bool_option(hp, "init_statistics", True)
        ramp = steps_option(hp, "lr_warmup")
        imitation = imitation_options(hp, self.env_id) if resume_from is None else None
        normalize = parse_normalize(hp.get("normalize"))
        if imitation is not None and normalize is not None and normalize.get("norm_obs", True):
            # the clone is fitted on raw observations; running moments would move its inputs
            raise ValueError("imitate needs normalize with norm_obs False (or no normalize)")
        n_envs = int(hp.get("n_envs", 16))
        venv = make_vec_env(
            self.env_id,
            n_envs,
            seed=self.seed,
            env_kwargs=self.train_env_kwargs,
            env_wrapper=hp.get("env_wrapper"),
        )
        arguments = ppo_arguments(hp)
        if ramp:
            arguments["learning_rate"] = WarmupSchedule(
                arguments.get("learning_rate", 3e-4), self.critic_warmup, ramp, self.total_timesteps
            )
        tensorboard_log = str(self.out / "tb")
        if resume_from is not None:
            self.venv, self.model = load_model(resume_from, venv, arguments, tensorboard_log)
            return
        # the training env's action scale, to which a warm start rescales the source's actions
        scale = action_scale_of(self.env_id, self.train_env_kwargs) if hp.get("init_from") else None
        self.venv, self.model = new_model(
            hp, venv, arguments, normalize, copy_statistics, self.seed, tensorboard_log, scale
        )
        if imitation is not None:
            self.imitate(imitation)

    def imitate(self, options: Mapping[str, Any]) -> dict[str, Any]:
        """Behaviour cloning of the ``imitate`` agent before PPO
        (:func:`agents.training.imitation.imitate`); the result goes to ``imitation.json``."""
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
        write_json(self.out / IMITATION_FILE, result)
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
        """Train to ``total_timesteps``; True if finished, False if interrupted (Ctrl-C/TERM).

        Ctrl-C (SIGINT) or SIGTERM (kill, a scheduler's time limit) asks training to stop at
        the next environment step, between updates, so the checkpoint never holds a half-done
        update and no library is interrupted mid-call; a second signal stops at once
        (KeyboardInterrupt wherever the program is).
        """
        from stable_baselines3.common.callbacks import CallbackList

        from agents.training.callbacks import (
            CheckpointCallback,
            CriticWarmupCallback,
            MetricsEvalCallback,
            StopOnRequestCallback,
            StopRequest,
        )

        eval_cb = MetricsEvalCallback(self, eval_freq, eval_episodes)
        callback_list = [eval_cb, CheckpointCallback(self, checkpoint_freq)]
        if self.critic_warmup:  # parsed and checked in build()
            callback_list.append(CriticWarmupCallback(self.critic_warmup))
        stop = StopRequest()
        callback_list.append(StopOnRequestCallback(stop))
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
                    callback=CallbackList(callback_list),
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
            self._save_interrupted()
            return False
        self._finish(eval_cb)
        return True

    def _save_interrupted(self) -> None:
        path = self.save_checkpoint()
        self.write_training_json(finished=False, interrupted=True)
        print(
            f"interrupted at {self.model.num_timesteps} steps; wrote the checkpoint "
            f"{path.absolute()} (--resume {self.out.absolute()} continues the run)",
            flush=True,
        )

    def _finish(self, eval_cb) -> None:
        """Evaluate the final model (the last periodic evaluation ran before the last update)
        and save it."""
        eval_cb.init_callback(self.model)
        eval_cb.evaluate()
        eval_cb.close()
        self.save_model(self.out)
        self.write_training_json(finished=True)
        self.mark_saved()
